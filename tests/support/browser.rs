//! A headless Chromium for the viewer's tests: the page is loaded, its script run, and the
//! rendered DOM or a screenshot taken.
//!
//! A user's clone may have no Chromium, so a test that needs one skips and says so on stdout
//! and stderr. Under CI (`CI=true`, which `.ci/run` installs Chromium for) a missing Chromium
//! fails the test instead, so the test cannot pass there without having run.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The environment variable naming the browser to use instead of the first one found.
pub const BROWSER: &str = "TRACKPLAN_CHROMIUM";

/// Virtual time the page gets to load, plan and draw (ms); Chromium also waits for the
/// page's requests, so a plan slower than this is still awaited.
const VIRTUAL_TIME_MS: u32 = 30_000;

/// The Chromium to run: [`BROWSER`] if set, else `chromium`, `chromium-browser` or
/// `google-chrome` on the PATH. When there is none: prints a skip note and returns `None`, or
/// panics when `CI` is `true`.
pub fn chromium() -> Option<PathBuf> {
    let named = std::env::var_os(BROWSER)
        .map(PathBuf::from)
        .filter(|p| p.is_file());
    let found = named.or_else(|| {
        let path = std::env::var_os("PATH")?;
        std::env::split_paths(&path).find_map(|dir| {
            ["chromium", "chromium-browser", "google-chrome"]
                .iter()
                .map(|name| dir.join(name))
                .find(|p| p.is_file())
        })
    });
    if found.is_some() {
        return found;
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("no Chromium on the PATH (or in {BROWSER}) and CI=true requires one");
    }
    let note = format!(
        "note: skipping: no Chromium on the PATH (install chromium, or set {BROWSER}; CI=true makes this a failure)"
    );
    println!("{note}");
    eprintln!("{note}");
    None
}

fn headless(browser: &Path) -> Command {
    let mut c = Command::new(browser);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--hide-scrollbars",
        "--no-first-run",
        "--window-size=1240,1000",
    ])
    .arg(format!("--virtual-time-budget={VIRTUAL_TIME_MS}"));
    c
}

/// The DOM of `url` after its script has run.
pub fn dump_dom(browser: &Path, url: &str) -> String {
    let mut command = headless(browser);
    command.arg("--dump-dom").arg(url);
    String::from_utf8(succeeded(command).stdout).unwrap()
}

/// A screenshot of `url` after its script has run, written to `file` (PNG).
pub fn screenshot(browser: &Path, url: &str, file: &Path) {
    let mut command = headless(browser);
    command
        .arg(format!("--screenshot={}", file.display()))
        .arg(url);
    succeeded(command);
}

/// What `command` printed; it must succeed (its stderr is the failure message).
fn succeeded(mut command: Command) -> std::process::Output {
    let out = command.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
