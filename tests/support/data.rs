//! The one place tests and benches find the benchmark data sets (Nav2 maps and pairs,
//! MovingAI maps and scenarios), which live outside the repository in `../shared/bench-maps`,
//! and the one loader for them.
//!
//! A user's clone has no such folder, so a test or bench that needs it skips politely, and
//! says so on both stdout and stderr (visible with `--nocapture`). With
//! `TRACKPLAN_REQUIRE_DATA=1` in the environment (CI always has the data) a missing data set
//! fails the test instead, so the test cannot pass there without having run.

use std::path::PathBuf;
use trackplan::geometry::Pose2;
use trackplan::map::{load_map, LoadOptions, MapHandle, MapLimits, OccupancyGrid};
use trackplan::tools::pairs::Pair;
use trackplan::tools::scenario::{load_scen, Scenario};

/// The environment variable that turns a missing data set into a failure.
pub const REQUIRE_DATA: &str = "TRACKPLAN_REQUIRE_DATA";

/// The environment variable naming another benchmark data root (a downloaded copy).
pub const DATA_ROOT: &str = "TRACKPLAN_BENCH_MAPS";

/// The benchmark data root: [`DATA_ROOT`] if set, else `<crate>/../shared/bench-maps`.
pub fn bench_maps_root() -> PathBuf {
    match std::env::var_os(DATA_ROOT) {
        Some(root) => PathBuf::from(root),
        None => PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/bench-maps")),
    }
}

/// `relative` (a file or folder) under the benchmark data root, if it exists. When it does
/// not: prints a skip note and returns `None`, or panics when [`REQUIRE_DATA`] is `1`.
pub fn bench_data(relative: &str) -> Option<PathBuf> {
    found_or_skip(bench_maps_root().join(relative), "benchmark data")
}

/// `relative` under CI's data copy `<crate>/../shared` (such as `vda5050/...`), if it exists;
/// absent, like [`bench_data`].
pub fn shared_data(relative: &str) -> Option<PathBuf> {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared"));
    found_or_skip(root.join(relative), "shared data")
}

fn found_or_skip(path: PathBuf, what: &str) -> Option<PathBuf> {
    if path.exists() {
        return Some(path);
    }
    if std::env::var(REQUIRE_DATA).is_ok_and(|v| v == "1") {
        panic!(
            "{what} {} is missing and {REQUIRE_DATA}=1 requires it",
            path.display()
        );
    }
    let note = format!(
        "note: skipping: {what} {} is absent (set {REQUIRE_DATA}=1 to make this a failure)",
        path.display()
    );
    println!("{note}");
    eprintln!("{note}");
    None
}

/// The densities (per cent of cells occupied) of the three Nav2 benchmark maps.
pub const NAV2_DENSITIES: [u32; 3] = [10, 15, 20];

/// One Nav2 benchmark set: the 2000 x 2000 map at 0.05 m and its 100 start/goal pairs.
pub struct Nav2 {
    /// Per cent of cells occupied: 10, 15 or 20.
    pub density: u32,
    /// `nav2/100by100_<density>.yaml`.
    pub map: MapHandle,
    /// `nav2/pairs_<density>.json`: (start, goal) poses (m, m, rad).
    pub pairs: Vec<(Pose2, Pose2)>,
}

/// The Nav2 set of `density`, or `None` after a skip note (see [`bench_data`]).
pub fn nav2(density: u32) -> Option<Nav2> {
    let dir = bench_data("nav2")?;
    let grid = load_map(
        dir.join(format!("100by100_{density}.yaml")),
        &LoadOptions::default(),
    )
    .expect("the Nav2 map loads");
    let path = dir.join(format!("pairs_{density}.json"));
    let text = std::fs::read_to_string(&path).expect("the Nav2 pairs file reads");
    let pairs: Vec<Pair> = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{}: not a pairs file: {e}", path.display()));
    Some(Nav2 {
        density,
        map: MapHandle::new(grid),
        pairs: pairs.iter().map(Pair::poses).collect(),
    })
}

/// All three Nav2 sets, in [`NAV2_DENSITIES`] order, or `None` after one skip note.
pub fn nav2_all() -> Option<Vec<Nav2>> {
    bench_data("nav2")?;
    NAV2_DENSITIES.iter().map(|&d| nav2(d)).collect()
}

/// The MovingAI maps that come with a scenario list (`movingai/<name>.map.scen`).
pub const MOVINGAI_SCENARIO_MAPS: [&str; 5] = [
    "den312d",
    "AR0011SR",
    "16room_000",
    "maze512-8-0",
    "random512-10-0",
];

/// The MovingAI map `movingai/<name>.map` at `resolution` (m per cell), upsampled `factor`
/// times, or `None` after a skip note.
pub fn movingai_map(name: &str, resolution: f64, factor: usize) -> Option<MapHandle> {
    let path = bench_data("movingai")?.join(format!("{name}.map"));
    let options = LoadOptions {
        resolution: Some(resolution),
        ..LoadOptions::default()
    };
    let base = load_map(path, &options).expect("the MovingAI map loads");
    let grid = if factor == 1 {
        base
    } else {
        base.upsampled(factor, MapLimits::default())
            .expect("the upsampled MovingAI map fits the limits")
    };
    Some(MapHandle::new(grid))
}

/// The scenario list `movingai/<name>.map.scen` and the map its first line names, at the
/// default resolution, or `None` after a skip note.
pub fn movingai_scenarios(name: &str) -> Option<(Vec<Scenario>, OccupancyGrid)> {
    let scen_path = bench_data("movingai")?.join(format!("{name}.map.scen"));
    let scen = load_scen(&scen_path).expect("the scenario list loads");
    assert!(!scen.is_empty(), "{}: no scenarios", scen_path.display());
    let grid = load_map(scen[0].resolve_map(&scen_path), &LoadOptions::default())
        .expect("the scenario's map loads");
    Some((scen, grid))
}

/// The VDA 5050 2.1 order schema (`vda5050/order-2.1.0.schema.json` in the shared data) as a
/// validator that checks formats too; `None` (with a note) when the data is absent.
pub fn vda5050_validator() -> Option<jsonschema::Validator> {
    let file = shared_data("vda5050/order-2.1.0.schema.json")?;
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    Some(
        jsonschema::options()
            .should_validate_formats(true)
            .build(&schema)
            .unwrap(),
    )
}
