//! The fuzz tests' harness: byte mutations of seed files, a per-case time bound that catches
//! hangs, and a per-thread allocation count that catches unbounded allocation.
//!
//! A fuzz test file declares the counting allocator itself (a binary has one global
//! allocator, and other test files bring their own):
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOCATOR: support::fuzz::Counting = support::fuzz::Counting;
//! ```

use proptest::prelude::*;
use proptest::test_runner::Config;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The longest one decode may take before it counts as a hang.
pub const CASE_LIMIT: Duration = Duration::from_secs(5);

/// Cases per property: `PROPTEST_CASES` when set (a longer campaign), else `default`.
pub fn config(default: u32) -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    Config {
        cases,
        // Shrinking a failure keeps the run bounded too.
        max_shrink_iters: 2000,
        ..Config::default()
    }
}

/// A global allocator that counts, on threads that ask for it, the bytes live at once.
pub struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to `System` unchanged; the counters are thread-local
// `Cell`s, touched without allocating.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            let live = LIVE.with(|l| {
                l.set(l.get() + layout.size() as isize);
                l.get()
            });
            PEAK.with(|p| p.set(p.get().max(live)));
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if COUNTING.with(Cell::get) {
            LIVE.with(|l| l.set(l.get() - layout.size() as isize));
        }
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            let live = LIVE.with(|l| {
                l.set(l.get() - layout.size() as isize + new_size as isize);
                l.get()
            });
            PEAK.with(|p| p.set(p.get().max(live)));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// What one bounded run of a decoder saw.
pub struct Run<T> {
    /// The decoder's answer.
    pub value: T,
    /// The most bytes it held allocated at once (with the counting allocator installed).
    pub peak_bytes: usize,
}

/// Runs `f` on its own thread: a panic fails the caller with the panic's message, a run
/// longer than [`CASE_LIMIT`] fails it as a hang (the stuck thread is left behind), and the
/// answer comes back with the peak bytes `f` held allocated at once.
pub fn bounded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Run<T> {
    let (tx, rx) = mpsc::channel();
    let began = Instant::now();
    std::thread::spawn(move || {
        LIVE.with(|l| l.set(0));
        PEAK.with(|p| p.set(0));
        COUNTING.with(|c| c.set(true));
        let value = f();
        COUNTING.with(|c| c.set(false));
        let peak = PEAK.with(Cell::get).max(0) as usize;
        let _ = tx.send((value, peak));
    });
    match rx.recv_timeout(CASE_LIMIT) {
        Ok((value, peak_bytes)) => Run { value, peak_bytes },
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("no answer within {CASE_LIMIT:?}: a hang"),
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            panic!(
                "the decoder panicked after {:?} (its message is above)",
                began.elapsed()
            )
        }
    }
}

/// One byte-level change to a seed file.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// XOR the byte at a position with a mask.
    Flip(usize, u8),
    /// Insert a byte.
    Insert(usize, u8),
    /// Delete a byte.
    Delete(usize),
    /// Cut the file at a position.
    Truncate(usize),
    /// Replace the run of digits (or the byte) at a position with an extreme token.
    Token(usize, usize),
    /// Copy a range of the file over another place.
    Splice(usize, usize, usize),
}

/// Tokens a hostile or broken file may hold where a number belongs.
pub const TOKENS: &[&str] = &[
    "0",
    "-1",
    "65535",
    "65536",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999999999",
    "1e308",
    "1e309",
    "-1e309",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e-320",
    "-0",
    "0x10",
    "",
    "\u{0}",
    "\u{feff}",
    "é",
    "\r\n",
    "#",
    "[",
    "]",
    ",",
    ":",
    "\"",
];

/// Any mutation; positions are taken modulo the file's length when applied.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(p, m)| Mutation::Flip(p, m)),
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Insert(p, b)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(p, t)| Mutation::Token(p, t)),
        (any::<usize>(), any::<usize>(), 1..64usize)
            .prop_map(|(a, b, n)| Mutation::Splice(a, b, n)),
    ]
}

/// `seed` with `mutations` applied in order.
pub fn mutate(seed: &[u8], mutations: &[Mutation]) -> Vec<u8> {
    let mut out = seed.to_vec();
    for m in mutations {
        let len = out.len();
        let at = |p: usize| if len == 0 { 0 } else { p % len };
        match *m {
            Mutation::Flip(p, mask) if len > 0 => out[at(p)] ^= mask,
            Mutation::Insert(p, b) => out.insert(at(p), b),
            Mutation::Delete(p) if len > 0 => {
                out.remove(at(p));
            }
            Mutation::Truncate(p) => out.truncate(at(p)),
            Mutation::Token(p, t) => {
                let start = at(p);
                let mut end = start;
                while end < len && out[end].is_ascii_digit() {
                    end += 1;
                }
                let end = end.max((start + 1).min(len));
                out.splice(start..end, TOKENS[t].bytes());
            }
            Mutation::Splice(a, b, n) if len > 0 => {
                let (from, to) = (at(a), at(b));
                let piece: Vec<u8> = out[from..(from + n).min(len)].to_vec();
                out.splice(to..(to + piece.len()).min(len), piece);
            }
            _ => {}
        }
    }
    out
}

/// An error message is one short line: it names the problem, it does not echo the input.
pub fn assert_one_line(message: &str) {
    assert!(!message.is_empty(), "an empty error message");
    assert!(
        message.len() <= 600 && !message.contains('\n'),
        "an error message of {} bytes: {message:.200}",
        message.len()
    );
}

/// [`assert_one_line`] for a decoder whose messages quote the offending line of its input
/// (the TOML parser's do): longer by at most that line.
pub fn assert_one_line_quoting(message: &str, input: &[u8]) {
    let longest = input
        .split(|&b| b == b'\n')
        .map(<[u8]>::len)
        .max()
        .unwrap_or(0);
    assert!(!message.is_empty(), "an empty error message");
    assert!(
        message.len() <= 600 + 2 * longest && !message.contains('\n'),
        "an error message of {} bytes: {message:.200}",
        message.len()
    );
}
