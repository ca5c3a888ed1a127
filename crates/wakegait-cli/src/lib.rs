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
    for c in &cases {
        let design = if c.design.is_some() {
            wakegait_io::design_config::parse_design(c, base_dir)?;
            ", [design] ok"
        } else {
            ""
        };
        println!(
            "{}: ok ({} morphing, {} elements, {} steps, {:.2} cycles{design})",
            c.name,
            c.morphing_name,
            c.params.solver.elements,
            c.params.solver.steps,
            c.cycles()
        );
    }
    Ok(())
}
