//! wakegait-cli as a library: the pipelines behind the `wakegait` command (DESIGN.md §11) —
//! `run` (simulate, write the case folders and `summary.json`), `design` (the gait search of
//! §9 and its objective), `post` and `figures` (post-processing), `viewer` (the browser
//! viewer), `bench`. The binary (`main.rs`) only parses arguments and maps [`Failure`] to exit
//! codes; the Python package (`crates/wakegait-py`) calls the same functions, so both give the
//! same numbers.

pub mod bench;
pub mod design;
mod failure;
pub mod figures;
pub mod monte_carlo;
pub mod post;
pub mod run;
pub mod trim;
pub mod viewer;

pub use failure::{BoxedError, Failure};
use wakegait_io::config;

/// `wakegait check`: validate every case, and the `[design]` section where there is one.
pub fn check(path: &std::path::Path) -> Result<(), Failure> {
    let cases = config::load_cases(path)?;
    let base_dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    for line in check_lines(&cases, base_dir)? {
        println!("{line}");
    }
    // The gait's kinematics alone tell whether the two wings cross (uvlm::wing_crossing) and
    // whether the UVLM's rings fold (uvlm::folded_rings): the warnings a run prints, before
    // the run.
    for c in &cases {
        let geometry = wakegait_io::results::geometry_report(&c.name, &c.params)
            .map_err(Failure::simulation(format!("case \"{}\"", c.name)))?;
        for w in geometry.warnings {
            eprintln!("{w}");
        }
    }
    Ok(())
}

/// One line per case as `wakegait check` prints it, after checking its `[design]` section
/// (paths in it relative to `base_dir`) where there is one.
pub fn check_lines(
    cases: &[config::Case],
    base_dir: &std::path::Path,
) -> Result<Vec<String>, config::ConfigError> {
    cases
        .iter()
        .map(|c| {
            let design = if c.design.is_some() {
                wakegait_io::design_config::parse_design(c, base_dir)?;
                ", [design] ok"
            } else {
                ""
            };
            Ok(format!(
                "{}: ok ({} morphing, {} elements, {} steps, {:.2} cycles{design})",
                c.name,
                c.morphing_name,
                c.params.solver.elements,
                c.params.solver.steps,
                c.cycles()
            ))
        })
        .collect()
}
