//! Progress on stderr for work that takes longer than about a second: a bar when the amount
//! of work is known (plans of a bench), a spinner with the time so far otherwise (table
//! builds, map preparation, fits, load-test phases, a server's start-up).
//!
//! Nothing is drawn under `--quiet` or when stderr is not a terminal, so logs, pipes and CI
//! output get no control characters.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Set by `--quiet`.
static QUIET: AtomicBool = AtomicBool::new(false);

/// How often a spinner redraws.
const TICK: Duration = Duration::from_millis(120);

/// Turns progress off (`--quiet`) or on.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether progress is drawn: not quiet, and stderr is a terminal.
pub fn shown() -> bool {
    !QUIET.load(Ordering::Relaxed) && std::io::stderr().is_terminal()
}

/// A bar over `len` steps of `unit` (e.g. "plans"), hidden unless [`shown`].
pub fn bar(len: u64, unit: &str) -> ProgressBar {
    if !shown() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    let template = format!("{{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} elapsed");
    bar.set_style(
        ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A spinner saying `what` is under way, with the time so far, hidden unless [`shown`]; it
/// goes when dropped or cleared.
pub fn spinner(what: &str) -> ProgressBar {
    if !shown() {
        return ProgressBar::hidden();
    }
    let spinner = ProgressBar::new_spinner();
    spinner.set_style(
        ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    spinner.set_message(what.to_string());
    spinner.enable_steady_tick(TICK);
    spinner
}

/// Runs `work` with a spinner saying `what` is under way.
pub fn during<T>(what: &str, work: impl FnOnce() -> T) -> T {
    let spinner = spinner(what);
    let result = work();
    spinner.finish_and_clear();
    result
}
