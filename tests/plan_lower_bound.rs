//! The any-angle disc reference length, checked against closed forms (straight lines,
//! tangent-arc-tangent around an inflated corner) and a brute-force visibility graph.

mod support;

use std::f64::consts::PI;
use support::geometry::grid_with;
use support::{data, SplitMix64};
use trackplan::geometry::Point2;
use trackplan::map::{Cell, Footprint, MapHandle, OccupancyGrid};
use trackplan::model::Vehicle;
use trackplan::plan::measures::polyline_sign_changes;
use trackplan::tools::lower_bound::{any_angle_length, any_angle_route};

const BUDGET: usize = 10_000_000;

fn block(
    g: &mut OccupancyGrid,
    cols: std::ops::RangeInclusive<usize>,
    rows: std::ops::RangeInclusive<usize>,
) {
    for j in rows {
        for i in cols.clone() {
            g.set(i, j, Cell::Occupied);
        }
    }
}

/// Shortest path from `s` to `g` that wraps once around the circle (`c`, `r`) on the side
/// away from the smaller angle `s c g`: two tangents and the arc between them (m).
fn wrap_length(s: Point2, g: Point2, c: Point2, r: f64) -> f64 {
    let (ds, dg) = (s.distance(c), g.distance(c));
    let dot = (s.x - c.x) * (g.x - c.x) + (s.y - c.y) * (g.y - c.y);
    let theta = (dot / (ds * dg)).clamp(-1.0, 1.0).acos();
    let arc = 2.0 * PI - theta - (r / ds).acos() - (r / dg).acos();
    assert!(arc > 0.0, "the path must wrap the circle");
    (ds * ds - r * r).sqrt() + (dg * dg - r * r).sqrt() + r * arc
}

/// On a 0.1 m map with a 0.3 m disc, the path from `s` to `g` around the blocked corner
/// cell centred at `c` keeps at least `r - h` from `c` (h = half a cell diagonal), and a path
/// keeping `r + h` from it is visible, so its length lies between the two wraps (plus one
/// cell for bending only at cell centres).
fn assert_wraps_the_inflated_corner(map: &MapHandle, s: Point2, g: Point2, c: Point2) {
    let (r, res) = (0.3, 0.1);
    let h = res * std::f64::consts::FRAC_1_SQRT_2;
    let len = any_angle_length(map, r, s, g, BUDGET).unwrap();
    let (lo, hi) = (wrap_length(s, g, c, r - h), wrap_length(s, g, c, r + h));
    assert!(len >= lo - 1e-9, "{len} < {lo}");
    assert!(len <= hi + res, "{len} > {hi} + one cell");
    assert!(len >= s.distance(g));
}

#[test]
fn open_map_length_is_the_straight_line() {
    let map = MapHandle::new(grid_with(50, 50, 0.1, &[]));
    for (s, g) in [
        (Point2::new(1.23, 1.37), Point2::new(3.71, 4.02)),
        (Point2::new(4.4, 0.6), Point2::new(0.6, 4.4)),
        (Point2::new(2.5, 2.5), Point2::new(2.52, 2.51)),
    ] {
        let len = any_angle_length(&map, 0.3, s, g, BUDGET).unwrap();
        assert!(
            (len - s.distance(g)).abs() < 1e-9,
            "{len} vs {}",
            s.distance(g)
        );
    }
}

#[test]
fn wall_with_a_gap_is_passed_around_its_inflated_end() {
    // Wall: column 30, rows 0..=24 (y in [0, 2.5] m), open above up to the top at 4 m.
    let mut grid = grid_with(60, 40, 0.1, &[]);
    block(&mut grid, 30..=30, 0..=24);
    let map = MapHandle::new(grid);
    let (s, g) = (Point2::new(1.05, 1.05), Point2::new(5.05, 1.05));
    assert_wraps_the_inflated_corner(&map, s, g, Point2::new(3.05, 2.45));
}

#[test]
fn l_shaped_obstacle_is_passed_around_its_outer_corner() {
    // Vertical arm: column 30, rows 10..=40; horizontal arm: row 10, columns 30..=50.
    let mut grid = grid_with(60, 50, 0.1, &[]);
    block(&mut grid, 30..=30, 10..=40);
    block(&mut grid, 30..=50, 10..=10);
    let map = MapHandle::new(grid);
    let (s, g) = (Point2::new(2.05, 2.05), Point2::new(4.05, 0.45));
    assert_wraps_the_inflated_corner(&map, s, g, Point2::new(3.05, 1.05));
}

#[test]
fn blocked_start_moves_to_the_nearest_free_cell_within_two_cells() {
    // Free for 0.3 m at 0.1 m: at least 4 cells from the outside ring, i.e. columns 3..=46.
    let map = MapHandle::new(grid_with(50, 50, 0.1, &[]));
    let goal = Point2::new(2.55, 2.55);
    // Column 1 -> column 3 (0.2 m), then straight on.
    let len = any_angle_length(&map, 0.3, Point2::new(0.15, 2.55), goal, BUDGET).unwrap();
    assert!((len - 2.4).abs() < 1e-9, "{len}");
    // Column 0 is three cells from the nearest free column.
    assert_eq!(
        any_angle_length(&map, 0.3, Point2::new(0.05, 2.55), goal, BUDGET),
        None
    );
}

#[test]
fn sealed_box_outside_points_and_a_spent_budget_give_none() {
    let mut grid = grid_with(60, 60, 0.1, &[]);
    // A ring around the centre, interior 20 x 20 cells.
    block(&mut grid, 19..=40, 19..=19);
    block(&mut grid, 19..=40, 40..=40);
    block(&mut grid, 19..=19, 19..=40);
    block(&mut grid, 40..=40, 19..=40);
    let map = MapHandle::new(grid);
    let inside = Point2::new(3.0, 3.0);
    let outside = Point2::new(0.8, 0.8);
    assert_eq!(any_angle_length(&map, 0.3, inside, outside, BUDGET), None);
    assert_eq!(any_angle_length(&map, 0.3, outside, inside, BUDGET), None);
    assert_eq!(
        any_angle_length(&map, 0.3, Point2::new(-1.0, 3.0), outside, BUDGET),
        None
    );
    assert_eq!(
        any_angle_length(&map, 0.3, outside, Point2::new(0.8, 6.5), BUDGET),
        None
    );
    assert_eq!(
        any_angle_length(&map, 0.3, Point2::new(f64::NAN, 1.0), outside, BUDGET),
        None
    );
    // Around the box: found with a budget, not with a single expansion.
    let far = Point2::new(5.2, 5.2);
    assert!(any_angle_length(&map, 0.3, outside, far, BUDGET).is_some());
    assert_eq!(any_angle_length(&map, 0.3, outside, far, 1), None);
}

/// A random map: a few rectangles of blocked cells on a `n` x `n` grid at 0.1 m.
fn random_grid(rng: &mut SplitMix64, n: usize, rects: usize) -> OccupancyGrid {
    let mut g = grid_with(n, n, 0.1, &[]);
    for _ in 0..rects {
        let i = (rng.next_u64() % n as u64) as usize;
        let j = (rng.next_u64() % n as u64) as usize;
        let (a, b) = (1 + rng.next_u64() % 6, 1 + rng.next_u64() % 6);
        block(
            &mut g,
            i..=(i + a as usize).min(n - 1),
            j..=(j + b as usize).min(n - 1),
        );
    }
    g
}

/// Cells free for the disc, by brute force over every blocked cell centre and the ring of
/// cells just outside the grid.
fn brute_free(g: &OccupancyGrid, radius: f64) -> Vec<bool> {
    let (w, h) = (g.width() as i64, g.height() as i64);
    let res = g.resolution();
    let mut blocked = Vec::new();
    for j in -1..=h {
        for i in -1..=w {
            if g.is_blocked(i, j) {
                blocked.push((i, j));
            }
        }
    }
    let mut free = vec![false; (w * h) as usize];
    for j in 0..h {
        for i in 0..w {
            let d2 = blocked
                .iter()
                .map(|&(bi, bj)| ((bi - i).pow(2) + (bj - j).pow(2)) as f64)
                .fold(f64::INFINITY, f64::min);
            free[(j * w + i) as usize] = d2.sqrt() * res >= radius;
        }
    }
    free
}

/// True when the segment a-b (cell units) meets the closed square [i, i+1] x [j, j+1]
/// (Liang–Barsky clipping, widened by 1e-9 cells to count touching).
fn touches(a: (f64, f64), b: (f64, f64), i: i64, j: i64) -> bool {
    let e = 1e-9;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let d = (b.0 - a.0, b.1 - a.1);
    for (p, q) in [
        (-d.0, a.0 - (i as f64 - e)),
        (d.0, (i as f64 + 1.0 + e) - a.0),
        (-d.1, a.1 - (j as f64 - e)),
        (d.1, (j as f64 + 1.0 + e) - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 <= t1
}

/// Visibility by brute force: no non-free cell in the segment's bounding box (plus one cell)
/// touches it.
fn brute_visible(free: &[bool], w: i64, h: i64, a: (f64, f64), b: (f64, f64)) -> bool {
    let (x0, x1) = (
        a.0.min(b.0).floor() as i64 - 1,
        a.0.max(b.0).floor() as i64 + 1,
    );
    let (y0, y1) = (
        a.1.min(b.1).floor() as i64 - 1,
        a.1.max(b.1).floor() as i64 + 1,
    );
    for j in y0..=y1 {
        for i in x0..=x1 {
            let ok = i >= 0 && j >= 0 && i < w && j < h && free[(j * w + i) as usize];
            if !ok && touches(a, b, i, j) {
                return false;
            }
        }
    }
    true
}

/// Shortest visible polyline (cell units) from `s` to `g` through free cell centres: dense
/// Dijkstra over start, goal and every free cell centre (a superset of the centres next to
/// obstacles, so the optimum over all centre polylines).
fn visibility_graph_length(free: &[bool], w: i64, h: i64, s: (f64, f64), g: (f64, f64)) -> f64 {
    let mut nodes = vec![s, g];
    for j in 0..h {
        for i in 0..w {
            if free[(j * w + i) as usize] {
                nodes.push((i as f64 + 0.5, j as f64 + 0.5));
            }
        }
    }
    let n = nodes.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    dist[0] = 0.0;
    loop {
        let Some(u) = (0..n)
            .filter(|&k| !done[k] && dist[k].is_finite())
            .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        else {
            return f64::INFINITY;
        };
        if u == 1 {
            return dist[1];
        }
        done[u] = true;
        for v in 0..n {
            if done[v] {
                continue;
            }
            let c = dist[u] + (nodes[u].0 - nodes[v].0).hypot(nodes[u].1 - nodes[v].1);
            if c < dist[v] && brute_visible(free, w, h, nodes[u], nodes[v]) {
                dist[v] = c;
            }
        }
    }
}

#[test]
fn agrees_with_a_brute_force_visibility_graph_on_random_maps() {
    // 0.12 m lies strictly between one cell (0.1 m) and a cell diagonal (0.141 m), so the
    // brute-force free set cannot differ from the stored field's by rounding.
    let radius = 0.12;
    let n = 32usize;
    let mut rng = SplitMix64::new(7);
    let mut compared = 0;
    for _ in 0..8 {
        let grid = random_grid(&mut rng, n, 14);
        let free = brute_free(&grid, radius);
        let map = MapHandle::new(grid);
        for _ in 0..3 {
            let mut pick = || loop {
                let p = Point2::new(rng.uniform(0.0, 3.2), rng.uniform(0.0, 3.2));
                let (i, j) = ((p.x / 0.1).floor() as usize, (p.y / 0.1).floor() as usize);
                if free[j * n + i] {
                    return p;
                }
            };
            let (s, g) = (pick(), pick());
            let want = visibility_graph_length(
                &free,
                n as i64,
                n as i64,
                (s.x / 0.1, s.y / 0.1),
                (g.x / 0.1, g.y / 0.1),
            ) * 0.1;
            let got = any_angle_length(&map, radius, s, g, BUDGET);
            match got {
                None => assert!(want.is_infinite(), "Theta* found nothing, optimum {want}"),
                Some(len) => {
                    compared += 1;
                    assert!(len >= want - 1e-9, "{len} shorter than the optimum {want}");
                    assert!(len <= want * 1.02 + 1e-9, "{len} > 1.02 x optimum {want}");
                    assert!(len >= s.distance(g) - 1e-9);
                }
            }
        }
    }
    assert!(compared >= 12, "only {compared} connected pairs");
}

#[test]
fn never_shorter_than_euclidean_and_symmetric() {
    let mut rng = SplitMix64::new(11);
    for _ in 0..6 {
        let grid = random_grid(&mut rng, 60, 30);
        let map = MapHandle::new(grid);
        for _ in 0..5 {
            let s = Point2::new(rng.uniform(0.0, 6.0), rng.uniform(0.0, 6.0));
            let g = Point2::new(rng.uniform(0.0, 6.0), rng.uniform(0.0, 6.0));
            let fwd = any_angle_length(&map, 0.2, s, g, BUDGET);
            let back = any_angle_length(&map, 0.2, g, s, BUDGET);
            match (fwd, back) {
                (Some(a), Some(b)) => {
                    assert!(a >= s.distance(g) - 1e-9 && b >= s.distance(g) - 1e-9);
                    assert!((a - b).abs() <= 0.1, "{a} vs {b}");
                }
                (None, None) => {}
                other => panic!("asymmetric existence: {other:?}"),
            }
        }
    }
}

#[test]
fn nav2_benchmark_pairs_have_a_reference_length() {
    let Some(nav2) = data::nav2(10) else {
        return;
    };
    let radius = Footprint::from_vehicle(&Vehicle::default())
        .unwrap()
        .inscribed_radius();
    for (start, goal) in nav2.pairs.iter().take(10) {
        let (s, g) = (start.position(), goal.position());
        let len = any_angle_length(&nav2.map, radius, s, g, BUDGET)
            .unwrap_or_else(|| panic!("no reference length for {s:?} -> {g:?}"));
        assert!(len >= s.distance(g) - 1e-9, "{len} < {}", s.distance(g));
    }
}

#[test]
fn the_reference_route_bends_one_way_around_a_corner_and_both_ways_through_a_chicane() {
    // A 5 m x 5 m room at 0.1 m. One block: the route bends around it one way only.
    let mut g = grid_with(50, 50, 0.1, &[]);
    block(&mut g, 20..=29, 0..=29);
    let map = MapHandle::new(g);
    let (s, goal) = (Point2::new(1.0, 1.0), Point2::new(4.0, 1.0));
    let route = any_angle_route(&map, 0.3, s, goal, BUDGET).unwrap();
    assert_eq!(
        route.length,
        any_angle_length(&map, 0.3, s, goal, BUDGET).unwrap()
    );
    let path = route.taut;
    assert_eq!((path[0], path[path.len() - 1]), (s, goal));
    let len: f64 = path.windows(2).map(|w| w[0].distance(w[1])).sum();
    // Taut: no longer than the reference length, no shorter than the straight line.
    assert!(len <= route.length + 1e-9);
    assert!(len > s.distance(goal));
    // Every vertex is above the block's top (y = 3.0) plus most of the disc.
    assert!(
        path[1..path.len() - 1].iter().all(|p| p.y > 3.0 + 0.2),
        "{path:?}"
    );
    assert_eq!(polyline_sign_changes(&path), 0);
    // A chicane: a wall from below, then one from above; the route bends right around the
    // first wall's end, then left around the second's: one change.
    let mut g = grid_with(50, 50, 0.1, &[]);
    block(&mut g, 15..=16, 0..=34);
    block(&mut g, 33..=34, 15..=49);
    let map = MapHandle::new(g);
    let (s, goal) = (Point2::new(0.5, 0.5), Point2::new(4.5, 4.5));
    let path = any_angle_route(&map, 0.3, s, goal, BUDGET).unwrap().taut;
    assert_eq!(polyline_sign_changes(&path), 1, "{path:?}");
}
