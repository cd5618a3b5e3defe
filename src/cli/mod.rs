//! The `trackplan` command line: one file per command group, each parsing its own
//! arguments and printing its own output. Errors become one line on stderr and exit code 2.

pub mod bench;
mod calibrate;
pub mod export;
pub mod loadtest;
pub mod map;
pub mod model;
pub mod pictures;
pub mod plan;
pub mod progress;
pub mod routes;
pub mod serve;
pub mod simulate;
pub mod size;

use clap::{Parser, Subcommand};

/// Anything a command can fail with; printed as one line.
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

/// Top-level arguments.
#[derive(Debug, Parser)]
#[command(
    name = "trackplan",
    version,
    about = "Motion planning for tracked robots with a fitted turning model"
)]
pub struct Cli {
    /// No progress bars or spinners on stderr (they are drawn only on a terminal anyway).
    #[arg(long, short = 'q', global = true)]
    pub quiet: bool,
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The command groups.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the gRPC API (maps from `maps/`, vehicles from `vehicles/`) until Ctrl-C.
    Serve(serve::ServeArgs),
    /// Plan a path on a map.
    Plan(plan::PlanArgs),
    /// Plan, time and drive a path in closed loop on the MWD physics.
    Simulate(simulate::SimulateArgs),
    /// Run many plans on one map and summarise them.
    Bench(bench::BenchArgs),
    /// Load-test the gRPC service on loopback (started in this process).
    Loadtest(loadtest::LoadtestArgs),
    /// Drive sizing: tractive force, wheel torque and power, and a steady turn's track forces.
    Size(size::SizeArgs),
    /// Turning model: physics solve and fit.
    #[command(subcommand)]
    Model(model::ModelCmd),
    /// Maps: information and footprint checks.
    #[command(subcommand)]
    Map(map::MapCmd),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    progress::set_quiet(cli.quiet);
    match cli.command {
        Command::Serve(args) => serve::run(args),
        Command::Loadtest(args) => loadtest::run(args),
        Command::Model(cmd) => model::run(cmd),
        Command::Map(cmd) => map::run(cmd),
        Command::Plan(args) => plan::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Size(args) => size::run(args),
    }
    .map_err(name_the_option)
}

/// A planner error about a request or config field, with the option that set the field
/// named (the library names the field, which the user did not type).
fn name_the_option(e: CliError) -> CliError {
    use trackplan::{PlanError, PlannerError, RequestError};
    let option = match (e.downcast_ref(), e.downcast_ref()) {
        (Some(PlanError::InvalidRequest(r)), _) => match r {
            RequestError::NonFiniteStart { .. } => Some("--start"),
            RequestError::NonFiniteGoal { .. } => Some("--goal"),
            RequestError::PoseOutOfRange { field: "start", .. } => Some("--start"),
            RequestError::PoseOutOfRange { .. } => Some("--goal"),
            RequestError::PositionTolerance { .. } | RequestError::YawTolerance { .. } => {
                Some("--goal-tolerance")
            }
            RequestError::SafetyMargin { .. } => Some("--safety-margin"),
            RequestError::ZeroTimeBudget => Some("--time-budget-ms"),
            RequestError::StartState { .. } => Some("--start-speed, --start-curvature"),
            RequestError::MapTooLarge { .. } => Some("--map with --lattice-cell"),
            RequestError::Cost { .. }
            | RequestError::ZeroExpansions
            | RequestError::Previous { .. } => None,
        },
        (_, Some(PlannerError::Config(c))) => match c.field() {
            Some("cell") => Some("--lattice-cell"),
            Some("heuristic_weight") => Some("--heuristic-weight"),
            Some("yaw_bins" | "pivot_bins") => Some("--yaw-bins"),
            Some("turn_levels") => Some("--turn-levels"),
            _ => None,
        },
        _ => None,
    };
    match option {
        Some(option) => format!("{option}: {e}").into(),
        None => e,
    }
}

/// Prints `value` as one line of JSON on stdout; a write error is an error.
pub fn emit_json(value: &serde_json::Value) -> Result<(), CliError> {
    out(format_args!("{value}\n"))
}

/// Stdout could not be written (a full disk, `> /dev/full`); `main` exits 1 with one line.
#[derive(Debug)]
pub struct WriteError(pub std::io::Error);

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write to stdout: {}", self.0)
    }
}

impl std::error::Error for WriteError {}

/// Writes to stdout and flushes, so a write error is an error here and not a panic in
/// `println!`. (A closed pipe ends the process quietly through SIGPIPE, see `main`.) Every
/// command prints through this, usually via [`outln!`].
pub fn out(args: std::fmt::Arguments<'_>) -> Result<(), CliError> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_fmt(args)
        .and_then(|()| stdout.flush())
        .map_err(|e| WriteError(e).into())
}

/// `println!` that returns a [`CliError`] instead of panicking when stdout fails.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::out(format_args!("{}\n", format_args!($($arg)*)))
    };
}
pub(crate) use outln;

/// A number for messages: plain when that is short, else to 6 decimals or 4 significant
/// digits in exponent form, so `1e308` does not print 309 digits.
pub fn short(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 12 {
        plain
    } else if (1e-3..1e6).contains(&x.abs()) {
        let fixed = format!("{x:.6}");
        fixed
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{x:.3e}")
    }
}

/// Value parsers for numeric options: each names what is allowed, and clap adds the option.
pub mod value {
    use super::short;

    fn number(s: &str) -> Result<f64, String> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| "must be a finite number".to_string())
    }

    /// A finite number `>= 0`.
    pub fn non_negative(s: &str) -> Result<f64, String> {
        let x = number(s)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(format!("must be at least 0, got {}", short(x)))
        }
    }

    /// A finite number `> 0`.
    pub fn positive(s: &str) -> Result<f64, String> {
        let x = number(s)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(format!("must be greater than 0, got {}", short(x)))
        }
    }

    /// A finite number (any sign).
    pub fn finite(s: &str) -> Result<f64, String> {
        number(s)
    }

    /// A finite number in `lo..=hi`.
    pub fn within(lo: f64, hi: f64) -> impl Fn(&str) -> Result<f64, String> + Clone {
        move |s| {
            let x = number(s)?;
            if (lo..=hi).contains(&x) {
                Ok(x)
            } else {
                Err(format!(
                    "must be between {} and {}, got {}",
                    short(lo),
                    short(hi),
                    short(x)
                ))
            }
        }
    }

    /// A whole number `>= 1` (milliseconds, counts).
    pub fn positive_int(s: &str) -> Result<u64, String> {
        match s.trim().parse::<i128>() {
            Ok(n) if n >= 1 && n <= u64::MAX as i128 => Ok(n as u64),
            Ok(n) if n < 1 => Err(format!("must be at least 1, got {n}")),
            Ok(_) => Err(format!("must be at most {}", u64::MAX)),
            Err(_) => Err("must be a whole number".into()),
        }
    }

    /// A whole number in `lo..=hi`.
    pub fn int_within(lo: usize, hi: usize) -> impl Fn(&str) -> Result<usize, String> + Clone {
        move |s| match s.trim().parse::<i128>() {
            Ok(n) if (lo as i128..=hi as i128).contains(&n) => Ok(n as usize),
            Ok(n) => Err(format!("must be between {lo} and {hi}, got {n}")),
            _ => Err(format!("must be a whole number between {lo} and {hi}")),
        }
    }

    /// A fraction in `0..=1`.
    pub fn fraction(s: &str) -> Result<f64, String> {
        within(0.0, 1.0)(s)
    }
}
