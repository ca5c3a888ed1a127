//! The searches' common types, entry point and memoized evaluator (parent module docs).

use super::*;

// ---------------------------------------------------------------------------------------------
// Search
// ---------------------------------------------------------------------------------------------

/// The outcome of evaluating one design (what the evaluation closure returns).
#[derive(Debug, Clone, PartialEq)]
pub enum Evaluation {
    /// Simulated and compared with the target.
    Ok(WakeMatch),
    /// Rejected before or during the simulation as an invalid design (tip chord ≤ 0, linkage
    /// that does not close), with the reason.
    Infeasible(String),
    /// The simulation failed numerically, with the reason.
    Failed(String),
}

impl Evaluation {
    /// J \[m²\] for ranking; +∞ for infeasible and failed designs (and a non-finite J).
    pub fn cost(&self) -> f64 {
        match self {
            Self::Ok(m) if m.cost_m2.is_finite() => m.cost_m2,
            _ => f64::INFINITY,
        }
    }

    /// `"ok"`, `"infeasible"` or `"failed"`.
    pub fn status(&self) -> &'static str {
        match self {
            Self::Ok(_) => "ok",
            Self::Infeasible(_) => "infeasible",
            Self::Failed(_) => "failed",
        }
    }
}

/// One evaluated design.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Position in the search's request order (0-based), the same in a resumed search.
    pub index: usize,
    /// Design vector in interface units, len = dim.
    pub x: Vec<f64>,
    /// Outcome of the evaluation.
    pub evaluation: Evaluation,
    /// Wall time of the evaluation \[s\] (not used by the search).
    pub wall_time_s: f64,
}

/// Receives every evaluation as it finishes (called from worker threads).
pub trait Observer: Sync {
    /// A new evaluation finished.
    fn evaluated(&self, record: &Record);
    /// A known evaluation was reused instead of evaluated.
    fn reused(&self, _record: &Record) {}
}

impl<F: Fn(&Record) + Sync> Observer for F {
    fn evaluated(&self, record: &Record) {
        self(record)
    }
}

/// Grid sweep options.
#[derive(Debug, Clone, PartialEq)]
pub struct GridOptions {
    /// Values per variable (≥ 2, both bounds included), len = dim.
    pub points: Vec<usize>,
}

/// Bounded Nelder–Mead options.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadOptions {
    /// Start point (interface units); default the centre of the box.
    pub start: Option<Vec<f64>>,
    /// Initial simplex edge as a fraction of each range (default 0.25).
    pub initial_step: f64,
    /// Simplex size at convergence, fraction of each range (default 1e-4).
    pub x_tolerance: f64,
    /// Cost spread of the simplex at convergence \[m²\] (default 1e-12 = (1 µm)²).
    pub cost_tolerance_m2: f64,
    /// Restarts from the best point after convergence (default 2).
    pub restarts: usize,
}

impl Default for NelderMeadOptions {
    fn default() -> Self {
        Self {
            start: None,
            initial_step: 0.25,
            x_tolerance: 1e-4,
            cost_tolerance_m2: 1e-12,
            restarts: 2,
        }
    }
}

/// CMA-ES options.
#[derive(Debug, Clone, PartialEq)]
pub struct CmaEsOptions {
    /// Initial mean (interface units); default the centre of the box.
    pub start: Option<Vec<f64>>,
    /// Initial step size σ_0 as a fraction of each range (default 0.3).
    pub initial_sigma: f64,
    /// Population λ (default 4 + ⌊3 ln n⌋).
    pub population: Option<usize>,
    /// RNG seed (default 1).
    pub seed: u64,
    /// σ · max √eig(C) at convergence, fraction of each range (default 1e-4).
    pub x_tolerance: f64,
}

impl Default for CmaEsOptions {
    fn default() -> Self {
        Self {
            start: None,
            initial_sigma: 0.3,
            population: None,
            seed: 1,
            x_tolerance: 1e-4,
        }
    }
}

/// The search algorithm.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Grid sweep over the box.
    Grid(GridOptions),
    /// Bounded Nelder–Mead simplex search.
    NelderMead(NelderMeadOptions),
    /// CMA-ES (covariance matrix adaptation evolution strategy).
    CmaEs(CmaEsOptions),
}

impl Method {
    /// `"grid"`, `"nelder-mead"` or `"cma-es"` (the case-file names).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Grid(_) => "grid",
            Self::NelderMead(_) => "nelder-mead",
            Self::CmaEs(_) => "cma-es",
        }
    }
}

/// What to search with and for how long.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchOptions {
    /// The algorithm and its options.
    pub method: Method,
    /// Most distinct designs evaluated (known ones included).
    pub max_evaluations: usize,
}

/// Why a search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Every grid point evaluated.
    GridComplete,
    /// The optimizer's convergence test passed.
    Converged,
    /// `max_evaluations` reached.
    Budget,
}

impl StopReason {
    /// A short description for logs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::GridComplete => "grid complete",
            Self::Converged => "converged",
            Self::Budget => "max_evaluations reached",
        }
    }
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// The lowest-cost feasible evaluation (earliest on ties); None if none was feasible.
    pub best: Option<Record>,
    /// Every distinct design of this search in request order (reused ones included).
    pub records: Vec<Record>,
    /// Designs evaluated by this search.
    pub new_evaluations: usize,
    /// Designs taken from `known` instead of evaluated.
    pub reused_evaluations: usize,
    /// Why the search stopped.
    pub stop: StopReason,
    /// Optimizer iterations (NM iterations, CMA-ES generations, 1 for a grid).
    pub iterations: usize,
}

/// Design-space, option, layout and target errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// An invalid design space (`design.variables`), with the reason.
    #[error("design.variables: {0}")]
    Space(String),
    /// An invalid search option.
    #[error("design.{field}: {message}")]
    Option {
        /// The option's key under `design.`.
        field: String,
        /// What is wrong or allowed.
        message: String,
    },
    /// Simulated and target wake structures with different layouts.
    #[error(
        "wake layouts differ: {rows} x {columns} simulated, {target_rows} x {target_columns} target (resample the target first)"
    )]
    Layout {
        /// Rows of the simulated wake structure.
        rows: usize,
        /// Columns of the simulated wake structure.
        columns: usize,
        /// Rows of the target.
        target_rows: usize,
        /// Columns of the target.
        target_columns: usize,
    },
    /// An unusable design target (too small, or a layout it cannot be resampled onto).
    #[error("design target: {0}")]
    Target(String),
    /// The bat reference gait could not be built, with the reason.
    #[error("bat reference: {0}")]
    BatReference(String),
}

fn option_error(field: &str, message: String) -> DesignError {
    DesignError::Option {
        field: field.into(),
        message,
    }
}

/// Runs the search. `evaluate` maps a design vector (interface units) to its [`Evaluation`];
/// `known` are evaluations from an earlier run (matched by the exact design vector, never
/// repeated); `observer` sees every new evaluation as it finishes.
pub fn search(
    space: &DesignSpace,
    options: &SearchOptions,
    evaluate: &(dyn Fn(&[f64]) -> Evaluation + Sync),
    known: &[Record],
    observer: &dyn Observer,
) -> Result<SearchResult, DesignError> {
    check_options(space, options)?;
    let mut ev = Evaluator {
        space,
        evaluate,
        observer,
        known: known.iter().map(|r| (key(&r.x), r)).collect(),
        done: HashMap::new(),
        records: Vec::new(),
        max: options.max_evaluations,
        new: 0,
        reused: 0,
    };
    let (stop, iterations) = match &options.method {
        Method::Grid(g) => grid(&mut ev, g),
        Method::NelderMead(o) => nelder_mead(&mut ev, o),
        Method::CmaEs(o) => cma_es(&mut ev, o),
    };
    let best = ev
        .records
        .iter()
        .filter(|r| r.evaluation.cost().is_finite())
        .min_by(|a, b| {
            a.evaluation
                .cost()
                .total_cmp(&b.evaluation.cost())
                .then(a.index.cmp(&b.index))
        })
        .cloned();
    Ok(SearchResult {
        best,
        new_evaluations: ev.new,
        reused_evaluations: ev.reused,
        records: ev.records,
        stop,
        iterations,
    })
}

/// Checks the options against the space (the CLI validates the same earlier, with its keys).
pub fn check_options(space: &DesignSpace, options: &SearchOptions) -> Result<(), DesignError> {
    if options.max_evaluations == 0 {
        return Err(option_error("max_evaluations", "must be at least 1".into()));
    }
    let check_start = |start: &Option<Vec<f64>>| -> Result<(), DesignError> {
        if let Some(s) = start
            && !space.contains(s)
        {
            return Err(option_error(
                "start",
                format!("{s:?} must have one value per variable inside the bounds"),
            ));
        }
        Ok(())
    };
    let check_fraction = |field: &str, v: f64, hi: f64| -> Result<(), DesignError> {
        if v.is_finite() && v > 0.0 && v <= hi {
            Ok(())
        } else {
            Err(option_error(
                field,
                format!("{v}: allowed 0 < {field} <= {hi}"),
            ))
        }
    };
    match &options.method {
        Method::Grid(g) => {
            if g.points.len() != space.dim() || g.points.iter().any(|&p| p < 2) {
                return Err(option_error(
                    "grid_points",
                    format!(
                        "{:?}: allowed one count >= 2 per variable ({} variables)",
                        g.points,
                        space.dim()
                    ),
                ));
            }
            let total = g
                .points
                .iter()
                .try_fold(1usize, |a, &p| a.checked_mul(p))
                .unwrap_or(usize::MAX);
            if total > options.max_evaluations {
                return Err(option_error(
                    "grid_points",
                    format!(
                        "{:?} = {total} points: more than max_evaluations = {}",
                        g.points, options.max_evaluations
                    ),
                ));
            }
        }
        Method::NelderMead(o) => {
            check_start(&o.start)?;
            check_fraction("initial_step", o.initial_step, 1.0)?;
            check_fraction("x_tolerance", o.x_tolerance, 1.0)?;
            if !(o.cost_tolerance_m2.is_finite() && o.cost_tolerance_m2 >= 0.0) {
                return Err(option_error(
                    "cost_tolerance_m2",
                    format!("{}: allowed a finite value >= 0", o.cost_tolerance_m2),
                ));
            }
        }
        Method::CmaEs(o) => {
            check_start(&o.start)?;
            check_fraction("initial_step", o.initial_sigma, 1.0)?;
            check_fraction("x_tolerance", o.x_tolerance, 1.0)?;
            if let Some(p) = o.population
                && p < 2
            {
                return Err(option_error(
                    "population",
                    format!("{p}: allowed population >= 2"),
                ));
            }
        }
    }
    Ok(())
}

pub(super) fn key(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The memo, budget and parallel batches shared by all methods.
pub(super) struct Evaluator<'a> {
    pub(super) space: &'a DesignSpace,
    pub(super) evaluate: &'a (dyn Fn(&[f64]) -> Evaluation + Sync),
    pub(super) observer: &'a dyn Observer,
    pub(super) known: HashMap<Vec<u64>, &'a Record>,
    /// Key → position in `records`.
    pub(super) done: HashMap<Vec<u64>, usize>,
    pub(super) records: Vec<Record>,
    pub(super) max: usize,
    pub(super) new: usize,
    pub(super) reused: usize,
}

impl Evaluator<'_> {
    /// Costs of unit-cube points `units` (+∞ for infeasible), None where the budget ran out.
    pub(super) fn batch(&mut self, units: &[Vec<f64>]) -> Vec<Option<f64>> {
        let xs: Vec<Vec<f64>> = units.iter().map(|u| self.space.from_unit(u)).collect();
        let keys: Vec<Vec<u64>> = xs.iter().map(|x| key(x)).collect();
        // Distinct new points in batch order, within the budget.
        let mut slots: Vec<usize> = Vec::new();
        let mut pending: HashSet<&[u64]> = HashSet::new();
        for (k, kk) in keys.iter().enumerate() {
            if self.done.contains_key(kk) || pending.contains(kk.as_slice()) {
                continue;
            }
            if self.records.len() + slots.len() < self.max {
                pending.insert(kk);
                slots.push(k);
            }
        }
        let first = self.records.len();
        let (evaluate, observer) = (self.evaluate, self.observer);
        let mut fresh: Vec<(usize, usize)> = Vec::new(); // (slot number, batch position)
        let mut out_records: Vec<Option<Record>> = vec![None; slots.len()];
        for (n, &k) in slots.iter().enumerate() {
            if let Some(r) = self.known.get(&keys[k]) {
                let rec = Record {
                    index: first + n,
                    x: xs[k].clone(),
                    evaluation: r.evaluation.clone(),
                    wall_time_s: r.wall_time_s,
                };
                observer.reused(&rec);
                out_records[n] = Some(rec);
                self.reused += 1;
            } else {
                fresh.push((n, k));
            }
        }
        let evaluated: Vec<(usize, Record)> = fresh
            .par_iter()
            .map(|&(n, k)| {
                let started = Instant::now();
                let evaluation = evaluate(&xs[k]);
                let rec = Record {
                    index: first + n,
                    x: xs[k].clone(),
                    evaluation,
                    wall_time_s: started.elapsed().as_secs_f64(),
                };
                observer.evaluated(&rec);
                (n, rec)
            })
            .collect();
        self.new += evaluated.len();
        for (n, rec) in evaluated {
            out_records[n] = Some(rec);
        }
        for (n, rec) in out_records.into_iter().enumerate() {
            if let Some(rec) = rec {
                self.done.insert(keys[slots[n]].clone(), self.records.len());
                self.records.push(rec);
            }
        }
        keys.iter()
            .map(|k| self.done.get(k).map(|&i| self.records[i].evaluation.cost()))
            .collect()
    }

    pub(super) fn exhausted(&self) -> bool {
        self.records.len() >= self.max
    }
}

pub(super) fn grid(ev: &mut Evaluator, g: &GridOptions) -> (StopReason, usize) {
    let total: usize = g.points.iter().product();
    let units: Vec<Vec<f64>> = (0..total)
        .map(|mut flat| {
            g.points
                .iter()
                .map(|&p| {
                    let k = flat % p;
                    flat /= p;
                    k as f64 / (p - 1) as f64
                })
                .collect()
        })
        .collect();
    let costs = ev.batch(&units);
    let stop = if costs.iter().all(Option::is_some) {
        StopReason::GridComplete
    } else {
        StopReason::Budget
    };
    (stop, 1)
}

pub(super) fn clamp_unit(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.clamp(0.0, 1.0)).collect()
}
