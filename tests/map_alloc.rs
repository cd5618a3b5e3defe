//! Hot-path checks allocate nothing: counted with a global allocator, on this thread only.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;
use std::sync::Arc;
use trackplan::geometry::{Direction, Point2, Pose2, Shape};
use trackplan::map::{
    Cell as MapCell, CollisionChecker, Footprint, MapHandle, MapLimits, OccupancyGrid,
    PointObstacles,
};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(Cell::get)
}

#[test]
fn pose_and_motion_checks_do_not_allocate() {
    let mut g = OccupancyGrid::filled(
        100,
        100,
        0.05,
        Pose2::default(),
        MapCell::Free,
        MapLimits::default(),
    )
    .unwrap();
    for j in 0..100 {
        g.set(50, j, MapCell::Occupied);
    }
    let pts: Vec<Point2> = (0..200)
        .map(|k| Point2::new(1.0 + 0.01 * k as f64, 3.5))
        .collect();
    let c = CollisionChecker::new(MapHandle::new(g), Footprint::new(0.8, 0.6).unwrap())
        .with_obstacles(Arc::new(PointObstacles::new(&pts).unwrap()));
    let n = allocations(|| {
        for k in 0..200 {
            let pose = Pose2::new(
                0.5 + 0.02 * k as f64,
                1.0 + 0.013 * k as f64,
                0.1 * k as f64 - PI,
            );
            std::hint::black_box(c.pose_free(pose));
            std::hint::black_box(c.pose_clearance(pose).0);
            std::hint::black_box(c.arc_free(pose, 0.8, 1.0));
            std::hint::black_box(c.pivot_free(pose, 2.0));
            let back = Shape::arc(0.7, -0.5, Direction::Reverse);
            std::hint::black_box(c.motion_min_clearance(pose, &back).0);
            std::hint::black_box(c.clearance_at(pose.position()).0);
        }
    });
    assert_eq!(n, 0);
    // The counter works: a Vec does allocate.
    assert!(
        allocations(|| {
            std::hint::black_box(vec![1u8; 10]);
        }) >= 1
    );
}
