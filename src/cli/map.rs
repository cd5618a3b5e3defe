//! `trackplan map ...` (filled in by the maps work).

use super::CliError;
use clap::Subcommand;

/// Map commands.
#[derive(Debug, Subcommand)]
pub enum MapCmd {}

/// Runs a map command.
pub fn run(cmd: MapCmd) -> Result<(), CliError> {
    match cmd {}
}
