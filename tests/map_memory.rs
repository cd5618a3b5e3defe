//! Memory per cell, measured by a counting global allocator (not by the code's own
//! accounting): loading a PGM holds at most the file and one byte per cell, and a prepared
//! map (grid, clearance field, blocked-cell bits) costs 5.125 bytes per cell plus row-sized
//! scratch. One test in this binary, so no other test's allocations are counted.

mod support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use trackplan::map::{load_map, LoadOptions, MapHandle};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Relaxed) + layout.size();
        PEAK.fetch_max(live, Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f` and returns its value with the peak of live heap bytes above the starting level.
fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.load(Relaxed);
    PEAK.store(base, Relaxed);
    let out = f();
    (out, PEAK.load(Relaxed) - base)
}

#[test]
fn a_prepared_map_costs_5_125_bytes_per_cell_and_loading_needs_no_pixel_copy() {
    let (w, h) = (1280, 1000);
    let cells = w * h;
    let dir = support::scratch("memory");
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    pgm.extend((0..cells).map(|k| if k % 97 == 0 { 0u8 } else { 254 }));
    let path = support::write(&dir, "m.pgm", &pgm);
    // Slack for paths, error-free bookkeeping and per-row scratch: far below a byte per cell.
    let slack = 64 * 1024 + 64 * w;

    let (grid, load_peak) = peak_during(|| load_map(&path, &LoadOptions::default()).unwrap());
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        load_peak <= pgm.len() + cells + slack,
        "loading peaked at {:.2} bytes per cell",
        load_peak as f64 / cells as f64
    );

    let before = LIVE.load(Relaxed);
    let (map, prepare_peak) = peak_during(|| {
        let map = MapHandle::new(grid);
        map.clearance();
        map.blocked_rows();
        map
    });
    // The grid (1 byte per cell) was already live; the fields add 4 + 1/8 bytes per cell.
    let added = LIVE.load(Relaxed) - before;
    let bits = h * w.div_ceil(64) * 8;
    assert!(
        added >= 4 * cells + bits && added <= 4 * cells + bits + slack,
        "{added}"
    );
    assert!(
        prepare_peak <= 4 * cells + bits + slack,
        "preparing peaked at {:.2} extra bytes per cell",
        prepare_peak as f64 / cells as f64
    );
    assert_eq!(map.heap_bytes(), cells + 4 * cells + bits);
}
