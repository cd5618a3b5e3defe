//! The `trackplan` command line: one file per command group, each parsing its own
//! arguments and printing its own output. Errors become one line on stderr and exit code 2.

pub mod bench;
pub mod loadtest;
pub mod map;
pub mod model;
pub mod plan;
pub mod serve;
pub mod simulate;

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
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The command groups.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the gRPC API (maps from `maps/`, the default vehicle) until Ctrl-C.
    Serve(serve::ServeArgs),
    /// Plan a path on a map.
    Plan(plan::PlanArgs),
    /// Plan, time and drive a path in closed loop on the MWD physics.
    Simulate(simulate::SimulateArgs),
    /// Run many plans on one map and summarise them.
    Bench(bench::BenchArgs),
    /// Load-test the gRPC service on loopback (started in this process).
    Loadtest(loadtest::LoadtestArgs),
    /// Turning model: physics solve and fit.
    #[command(subcommand)]
    Model(model::ModelCmd),
    /// Maps: information and footprint checks.
    #[command(subcommand)]
    Map(map::MapCmd),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Serve(args) => serve::run(args),
        Command::Loadtest(args) => loadtest::run(args),
        Command::Model(cmd) => model::run(cmd),
        Command::Map(cmd) => map::run(cmd),
        Command::Plan(args) => plan::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Simulate(args) => simulate::run(args),
    }
}

/// Prints `value` as one line of JSON on stdout.
pub fn print_json(value: &serde_json::Value) {
    println!("{value}");
}
