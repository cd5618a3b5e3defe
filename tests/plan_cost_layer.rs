//! The map's cost layer in the planner: a costly band across the direct route is avoided
//! when a free detour is cheaper by the cost arithmetic, and crossed when the detour is
//! dearer; lethal cells stay lethal.

mod support;

use std::time::Duration;
use support::plan::{assert_valid, for_each_dense_pose, open_map, planner};
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{MapHandle, OccupancyGrid};
use trackplan::plan::{Costs, PlanRequest, PlanResult};

/// The band spans x in [6, 14] m: 8 m of it on any route from x = 2 to x = 18.
const BAND: (f64, f64) = (6.0, 14.0);

/// A 20 m x 12 m open map whose band of cost `cost` (0..=99) covers y in [0, `top`) m.
fn banded(top: f64, cost: u8) -> MapHandle {
    let g = open_map(20.0, 12.0);
    let mut costs = vec![0u8; g.width() * g.height()];
    for j in 0..g.height() {
        for i in 0..g.width() {
            let c = g.cell_centre(i as i64, j as i64);
            if (BAND.0..BAND.1).contains(&c.x) && c.y < top {
                costs[j * g.width() + i] = cost;
            }
        }
    }
    MapHandle::new(g.with_costs(costs).unwrap())
}

fn request() -> PlanRequest {
    let mut req = PlanRequest::new(Pose2::new(2.0, 5.0, 0.0), Pose2::new(18.0, 5.0, 0.0));
    // No clearance term, so the only map cost is the layer's.
    req.costs = Costs {
        clearance_weight: 0.0,
        ..Costs::default()
    };
    req.time_budget = Duration::from_secs(30);
    req
}

/// Metres the plan's reference point drives over the band, from its dense poses.
fn band_metres(map: &MapHandle, plan: &PlanResult) -> f64 {
    let mut poses = Vec::new();
    for_each_dense_pose(plan, |p| poses.push(p.position()));
    poses
        .windows(2)
        .filter(|w| {
            let mid = Point2::new(0.5 * (w[0].x + w[1].x), 0.5 * (w[0].y + w[1].y));
            map.grid().cost_at(mid) > 0
        })
        .map(|w| w[0].distance(w[1]))
        .sum()
}

/// Extra cost per metre over a cell of `cost` (m/m): `weight * cost / 100`.
fn per_metre(costs: &Costs, cost: u8) -> f64 {
    costs.map_cost_weight * f64::from(cost) / 100.0
}

/// The straight route's cost: 16 m plus the band's 8 m at [`per_metre`].
fn straight_cost(costs: &Costs, cost: u8) -> f64 {
    16.0 + per_metre(costs, cost) * (BAND.1 - BAND.0)
}

#[test]
fn a_short_detour_around_a_costly_band_beats_crossing_it() {
    // The band (cost 99) stops at y = 7.5: around its end is (2,5) -> (6,8.5) -> (14,8.5)
    // -> (18,5), 2 sqrt(4² + 3.5²) + 8 = 18.6 m, 2.6 m longer than straight, against the
    // 15.84 m that crossing 8 m of cost 99 adds at weight 2 (straight: 31.84 m): even with
    // turning and the search's 1.2 heuristic weight, going around is the cheaper answer.
    let map = banded(7.5, 99);
    let req = request();
    let plan = planner().plan(&map, None, &req).unwrap();
    assert_valid(&map, &req, &plan);
    // Around, at most clipping the band's corner (each metre over it costs 1.98 m more; the
    // straight route drives 8 m over it).
    let over = band_metres(&map, &plan);
    assert!(over < 2.0, "{over} m over the band");
    let mut top: f64 = 0.0;
    for_each_dense_pose(&plan, |p| top = top.max(p.y));
    assert!(top > 7.0, "top {top}");
    // Its cost is its length plus turning plus what it pays over the band, well below the
    // straight route's.
    let layer = per_metre(&req.costs, 99) * over;
    assert!(plan.stats.cost >= plan.stats.length + layer - 0.1);
    let straight = straight_cost(&req.costs, 99);
    assert!(
        plan.stats.cost < straight - 5.0,
        "{} vs {straight}",
        plan.stats.cost
    );
}

#[test]
fn a_long_detour_loses_to_crossing_the_band() {
    // The band (cost 30) reaches y = 10: the way around, (2,5) -> (6,11) -> (14,11) ->
    // (18,5), is 2 sqrt(4² + 6²) + 8 = 22.4 m before turning, above the straight route's
    // 16 + 8 x 0.6 = 20.8 m. Any crossing drives at least 8 m over cost 30, so the plan's
    // cost is at least 20.8 (less a sample's share at each band edge).
    let map = banded(10.0, 30);
    let req = request();
    let plan = planner().plan(&map, None, &req).unwrap();
    assert_valid(&map, &req, &plan);
    let over = band_metres(&map, &plan);
    assert!(over >= 7.9, "{over} m over the band");
    let straight = straight_cost(&req.costs, 30);
    assert!(plan.stats.cost >= straight - 0.1, "{}", plan.stats.cost);
    assert!(plan.stats.cost <= 1.05 * straight, "{}", plan.stats.cost);
    // Without the layer's weight the same plan is priced by length and turning alone.
    let mut plain = req.clone();
    plain.costs.map_cost_weight = 0.0;
    let flat = planner().plan(&map, None, &plain).unwrap();
    assert!(flat.stats.cost <= 16.0 * 1.05, "{}", flat.stats.cost);
}

#[test]
fn a_cost_layer_cannot_make_occupied_cells_passable() {
    let mut g: OccupancyGrid = open_map(20.0, 12.0);
    // A wall across x in [9.5, 10.5] everywhere but a gap at y in [9, 12].
    support::plan::block(&mut g, 9.5, 0.0, 10.5, 9.0);
    // Cost 50 over the left part, where the start is.
    let costs = (0..g.width() * g.height())
        .map(|k| if k % g.width() < 160 { 50 } else { 0 })
        .collect();
    let map = MapHandle::new(g.with_costs(costs).unwrap());
    let req = request();
    let plan = planner().plan(&map, None, &req).unwrap();
    assert_valid(&map, &req, &plan);
    let mut highest: f64 = 0.0;
    for_each_dense_pose(&plan, |p| highest = highest.max(p.y));
    assert!(highest > 9.0, "went through the wall: top {highest}");
}
