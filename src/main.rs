use clap::error::ErrorKind;
use clap::Parser;
use std::process::ExitCode;

mod cli;

/// Collapses any message to one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A clap error on one line with all of its content (what is wrong, the missing arguments,
/// "a similar argument exists" tips) but without the usage block and the `--help` pointer.
fn clap_one_line(text: &str) -> String {
    let mut kept = Vec::new();
    let mut in_usage = false;
    for line in text.lines() {
        if line.starts_with("Usage:") {
            in_usage = true;
        } else if line.trim().is_empty() {
            in_usage = false;
        } else if !in_usage && !line.starts_with("For more information") {
            kept.push(line.trim());
        }
    }
    let line = one_line(&kept.join(" "));
    if line.is_empty() {
        "error: invalid arguments".into()
    } else {
        line
    }
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing into a closed pipe panics; behave like a Unix tool.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            e.exit()
        }
        Err(e) if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
        Err(e) => {
            eprintln!("{}", clap_one_line(&e.to_string()));
            return ExitCode::from(2);
        }
    };
    match cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // Stdout failed (e.g. a full disk): not the caller's input, so not status 2.
        // So is a run below `bench --min-success`.
        Err(e) if e.is::<cli::WriteError>() || e.is::<cli::bench::BelowMinSuccess>() => {
            eprintln!("error: {}", one_line(&e.to_string()));
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {}", one_line(&e.to_string()));
            ExitCode::from(2)
        }
    }
}
