//! `trackplan model ...`

use super::CliError;
use clap::Subcommand;

/// Model commands.
#[derive(Debug, Subcommand)]
pub enum ModelCmd {}

/// Runs a model command.
pub fn run(cmd: ModelCmd) -> Result<(), CliError> {
    match cmd {}
}
