//! The distance transform against brute force, and its caching per map.

mod support;

use proptest::prelude::*;
use support::geometry::*;
use support::SplitMix64;
use trackplan::geometry::Pose2;
use trackplan::map::{Cell, ClearanceField, MapHandle, MapLimits, OccupancyGrid};

/// Brute force: centre-to-centre distance (m) to the nearest blocked cell, with the ring of
/// cells just outside the grid blocked.
fn brute(grid: &OccupancyGrid, i: i64, j: i64) -> f64 {
    let (w, h) = (grid.width() as i64, grid.height() as i64);
    let mut best = f64::INFINITY;
    for jj in -1..=h {
        for ii in -1..=w {
            if grid.is_blocked(ii, jj) {
                best = best.min((((ii - i).pow(2) + (jj - j).pow(2)) as f64).sqrt());
            }
        }
    }
    best * grid.resolution()
}

fn assert_matches_brute(grid: &OccupancyGrid) {
    let field = ClearanceField::compute(grid);
    for j in 0..grid.height() {
        for i in 0..grid.width() {
            let want = brute(grid, i as i64, j as i64);
            let got = field.distance(i, j).unwrap();
            assert!(
                got <= want && got >= want * (1.0 - 1e-5),
                "cell ({i}, {j}): {got} vs {want}"
            );
        }
    }
}

#[test]
fn seeded_random_maps_match_brute_force() {
    let mut rng = SplitMix64::new(42);
    for trial in 0..30 {
        let w = 1 + rng.uniform(0.0, 40.0) as usize;
        let h = 1 + rng.uniform(0.0, 40.0) as usize;
        let density = [0.0, 0.001, 0.02, 0.1, 0.5, 0.95][trial % 6];
        assert_matches_brute(&random_grid(&mut rng, w, h, 0.05, density));
    }
}

proptest! {
    #[test]
    fn proptest_maps_match_brute_force(w in 1usize..25, h in 1usize..25, seed in any::<u64>(), density in 0.0f64..0.3) {
        let mut rng = SplitMix64::new(seed);
        assert_matches_brute(&random_grid(&mut rng, w, h, 0.1, density));
    }
}

#[test]
fn empty_map_distance_is_to_the_border() {
    // 11 x 5 free cells: the centre cell (5, 2) is 3 cells from the ring below/above.
    let g = grid_with(11, 5, 1.0, &[]);
    let f = ClearanceField::compute(&g);
    assert!((f.distance(5, 2).unwrap() - 3.0).abs() < 1e-5);
    assert!((f.distance(0, 0).unwrap() - 1.0).abs() < 1e-5);
    assert!(f.distance(11, 0).is_none());
}

#[test]
fn single_obstacle_gives_euclidean_distances() {
    let g = grid_with(101, 101, 0.1, &[(50, 50)]);
    let f = ClearanceField::compute(&g);
    assert_eq!(f.distance(50, 50), Some(0.0));
    assert!((f.distance(53, 54).unwrap() - 0.5).abs() < 1e-5);
    // A 0.3 m disc fits 4 cells away (0.4 m minus half a diagonal = 0.329 m) but not 3.
    assert!(f.disc_fits(54, 50, 0.3));
    assert!(!f.disc_fits(53, 50, 0.3));
}

#[test]
fn a_deadline_abandons_the_transform_and_none_completes_it() {
    let g = grid_with(301, 301, 0.1, &[(50, 50), (200, 120)]);
    let past = std::time::Instant::now();
    assert!(ClearanceField::compute_until(&g, Some(past)).is_none());
    let far = past + std::time::Duration::from_secs(3600);
    assert_eq!(
        ClearanceField::compute_until(&g, Some(far)),
        Some(ClearanceField::compute(&g))
    );
    // The shared map keeps nothing from an abandoned attempt.
    let map = MapHandle::new(g);
    let bare = map.heap_bytes();
    assert!(!map.prepare_until(Some(past)));
    assert_eq!(map.heap_bytes(), bare);
    assert!(map.prepare_until(None));
    assert_eq!(
        map.clearance().distance(53, 54),
        Some(
            ClearanceField::compute(map.grid())
                .distance(53, 54)
                .unwrap()
        )
    );
}

#[test]
fn unknown_policy_changes_the_field_and_the_version() {
    let mut g = grid_with(20, 20, 0.1, &[]);
    g.set(10, 10, Cell::Unknown);
    let blocked = ClearanceField::compute(&g);
    let free_g = g.clone().with_unknown_is_free(true);
    let free = ClearanceField::compute(&free_g);
    assert_eq!(blocked.distance(10, 10), Some(0.0));
    assert!(free.distance(10, 10).unwrap() > 0.9);
    assert_ne!(g.version(), free_g.version());
}

#[test]
fn handle_computes_the_field_once_and_shares_it() {
    let map = MapHandle::new(grid_with(50, 50, 0.1, &[(3, 3)]));
    let copy = map.clone();
    let a = map.clearance() as *const ClearanceField;
    let b = copy.clearance() as *const ClearanceField;
    assert_eq!(a, b);
    assert!(map.ptr_eq(&copy));
}

#[test]
fn version_is_fnv1a_of_the_documented_bytes() {
    let mut g = OccupancyGrid::filled(
        3,
        2,
        0.25,
        Pose2::new(-1.5, 2.0, 0.0),
        Cell::Free,
        MapLimits::default(),
    )
    .unwrap();
    g.set(1, 0, Cell::Occupied);
    g.set(2, 1, Cell::Unknown);
    let mut bytes = b"trackplan-grid-v1".to_vec();
    bytes.extend(3u64.to_le_bytes());
    bytes.extend(2u64.to_le_bytes());
    bytes.extend(0.25f64.to_bits().to_le_bytes());
    bytes.extend((-1.5f64).to_bits().to_le_bytes());
    bytes.extend(2.0f64.to_bits().to_le_bytes());
    bytes.push(0);
    bytes.extend([0u8, 1, 0, 0, 0, 2]);
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    assert_eq!(g.version(), h);
    let mut g2 = g.clone();
    g2.set(0, 0, Cell::Occupied);
    assert_ne!(g2.version(), g.version());
}

#[test]
fn tall_maps_whose_rows_are_shared_over_threads_match_brute_force() {
    // 700 rows: more than one thread's share (256 rows) on any multi-core machine. Sparse
    // obstacles keep the brute force cheap: nearest of the listed cells and the border ring.
    let (w, h) = (70usize, 700usize);
    let mut g = grid_with(w, h, 0.05, &[]);
    let mut rng = SplitMix64::new(9);
    let mut blocked = Vec::new();
    for _ in 0..40 {
        let (i, j) = (
            rng.uniform(0.0, w as f64) as usize,
            rng.uniform(0.0, h as f64) as usize,
        );
        g.set(i, j, Cell::Occupied);
        blocked.push((i as i64, j as i64));
    }
    let field = ClearanceField::compute(&g);
    for j in 0..h as i64 {
        for i in 0..w as i64 {
            let border = (i + 1).min(w as i64 - i).min(j + 1).min(h as i64 - j) as f64;
            let cells = blocked
                .iter()
                .map(|&(bi, bj)| (((bi - i).pow(2) + (bj - j).pow(2)) as f64).sqrt())
                .fold(f64::INFINITY, f64::min);
            let want = border.min(cells) * 0.05;
            let got = field.distance(i as usize, j as usize).unwrap();
            assert!(
                got <= want && got >= want * (1.0 - 1e-5),
                "cell ({i}, {j}): {got} vs {want}"
            );
        }
    }
}
