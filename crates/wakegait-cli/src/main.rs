//! `wakegait`: the command line (DESIGN.md §11). A thin layer: it reads case files, calls the
//! core, and writes files and figures. Exit codes: 0 success, 2 invalid input (nothing
//! written), 1 numerical or I/O failure.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use wakegait_cli::{Failure, bench, check, design, monte_carlo, run, trim, viewer};
use wakegait_io::config;
#[derive(Parser)]
#[command(
    name = "wakegait",
    version,
    about = "Wake-based gait design of bat-inspired flapping robots with morphing wings"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a case file (default: the built-in paper comparison of three wings).
    Run {
        /// Case file (TOML); without it the built-in default case runs.
        case: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Also write the browser viewer OUT/viewer/index.html.
        #[arg(long)]
        view: bool,
    },
    /// Write the browser viewer DIR/viewer/index.html for the run folder DIR (needs the VTK
    /// files: output.vtk = true).
    View {
        /// A folder written by `wakegait run`.
        dir: PathBuf,
    },
    /// Print the built-in case file, commented, ready to edit.
    Config {
        /// Print the default case file.
        #[arg(long)]
        print_default: bool,
    },
    /// Validate a case file without running it.
    Check { case: PathBuf },
    /// Gait design: search wing shape and gait for the wake that best matches a target.
    Design {
        /// Case file with a [design] section.
        case: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out-design")]
        out: PathBuf,
        /// Continue an interrupted search from DIR/evaluations.csv.
        #[arg(long)]
        resume: bool,
    },
    /// Trim: the periodic equilibrium of level flight at the case's speed (trim.json per case).
    Trim {
        case: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out-trim")]
        out: PathBuf,
        /// Sweep the flight speed instead: envelope.csv and envelope.png per case.
        #[arg(long)]
        envelope: bool,
        /// Speeds of the envelope [m/s], comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6,7,8,9,10")]
        speeds: Vec<f64>,
    },
    /// The governor over many random starts around the trim (monte_carlo.csv and .json per
    /// case; needs flight.dynamics = "free" and governor.enabled = true).
    MonteCarlo {
        case: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out-monte-carlo")]
        out: PathBuf,
        /// Number of starts.
        #[arg(long, default_value_t = 200)]
        starts: usize,
        /// Seed of the draws.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Time the kernels, one gait cycle and one design evaluation.
    Bench {
        /// Quicker, smaller sizes.
        #[arg(long)]
        quick: bool,
        /// Only the rows that measure `Summation::Auto`'s break-even on the SIMD path in use
        /// (force a path with WAKEGAIT_SIMD).
        #[arg(long)]
        auto_thresholds: bool,
    },
}

/// `wakegait view DIR`.
fn view_dir(dir: &std::path::Path) -> Result<(), Failure> {
    let v = viewer::write_viewer(dir)?;
    let cases: Vec<String> = v
        .cases
        .iter()
        .map(|(n, s)| format!("{n} ({s} steps)"))
        .collect();
    eprintln!("wrote {} ({})", v.index.display(), cases.join(", "));
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // An unusable WAKEGAIT_SIMD is invalid input (exit 2), before any work.
    if let Err(e) = wakegait_core::simd::check_simd_env() {
        let f = Failure::Input(e.to_string());
        eprintln!("error: {f}");
        return ExitCode::from(f.exit_code());
    }
    let result = match cli.command.unwrap_or(Command::Run {
        case: None,
        out: PathBuf::from("out"),
        view: false,
    }) {
        Command::Run { case, out, view } => run::run(case.as_deref(), &out)
            .and_then(|()| if view { view_dir(&out) } else { Ok(()) }),
        Command::View { dir } => view_dir(&dir),
        Command::Config { print_default } => {
            if print_default {
                print!("{}", config::DEFAULT_CASE_TOML);
                Ok(())
            } else {
                Err(Failure::Input(
                    "wakegait config: use --print-default".into(),
                ))
            }
        }
        Command::Check { case } => check(&case),
        Command::Design { case, out, resume } => design::design(&case, &out, resume),
        Command::Bench {
            quick,
            auto_thresholds,
        } => bench::bench(quick, auto_thresholds),
        Command::Trim {
            case,
            out,
            envelope,
            speeds,
        } => {
            if envelope {
                trim::envelope_command(&case, &out, &speeds)
            } else {
                trim::trim_command(&case, &out)
            }
        }
        Command::MonteCarlo {
            case,
            out,
            starts,
            seed,
        } => monte_carlo::monte_carlo_command(&case, &out, starts, seed),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {f}");
            ExitCode::from(f.exit_code())
        }
    }
}
