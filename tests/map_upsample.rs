//! Upsampling a coarse grid keeps the world geometry and the occupancy of every point.

use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{Cell, MapError, MapLimits, OccupancyGrid};

fn coarse() -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(
        4,
        3,
        1.0,
        Pose2::new(-2.0, 5.0, 0.0),
        Cell::Free,
        MapLimits::default(),
    )
    .unwrap();
    g.set(1, 0, Cell::Occupied);
    g.set(3, 2, Cell::Unknown);
    g
}

#[test]
fn every_world_point_keeps_its_cell() {
    let g = coarse();
    let u = g.upsampled(5, MapLimits::default()).unwrap();
    assert_eq!((u.width(), u.height()), (20, 15));
    assert!((u.resolution() - 0.2).abs() < 1e-15);
    assert_eq!(u.origin(), g.origin());
    assert_eq!(u.extent(), g.extent());
    for k in 0..400 {
        let p = Point2::new(
            -2.0 + 4.0 * (k % 20) as f64 / 20.0 + 0.03,
            5.0 + 3.0 * (k / 20) as f64 / 20.0 + 0.01,
        );
        let (ci, cj) = g.cell_of(p);
        let (ui, uj) = u.cell_of(p);
        assert_eq!(
            g.get(ci as usize, cj as usize),
            u.get(ui as usize, uj as usize),
            "{p:?}"
        );
    }
    assert!((u.occupied_fraction() - g.occupied_fraction()).abs() < 1e-12);
    assert_ne!(u.version(), g.version());
}

#[test]
fn factor_one_is_the_same_map_and_huge_factors_are_refused() {
    let g = coarse();
    assert_eq!(g.upsampled(1, MapLimits::default()).unwrap(), g);
    assert!(matches!(
        g.upsampled(1 << 20, MapLimits::default()),
        Err(MapError::TooLarge { .. })
    ));
}
