use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = trackplan::cli::Cli::parse();
    match trackplan::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line, whatever the error's own formatting.
            let msg = e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ");
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}
