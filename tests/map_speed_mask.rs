//! Speed masks where users keep them: beside their map in a served directory, through
//! `Maps.Put` / `Maps.Get` (versioned and written back with the map), and on the command
//! line (`--speed-mask`, `map save`).

mod support;

use std::path::Path;
use support::service::{bad_fields, channel, config, planner, warehouse_request, TestServer};
use support::{scratch, shipped_path, write};
use trackplan::map::filters::{load_map_in_dir, load_map_with_masks, MaskFiles};
use trackplan::map::{LoadOptions, MapRegistry, SpeedUnit};
use trackplan::service::proto;
use trackplan::service::proto::maps_client::MapsClient;

/// Writes a raw-mode m/s speed mask `<dir>/<stem>.yaml` + `.pgm` of the warehouse's
/// geometry (600 x 400 cells of 0.05 m): value `value` where `limited(col, row from top)`.
fn speed_mask(dir: &Path, stem: &str, value: u8, limited: impl Fn(usize, usize) -> bool) {
    let (w, h) = (600, 400);
    let mut image = format!("P5\n{w} {h}\n255\n").into_bytes();
    for row in 0..h {
        for col in 0..w {
            image.push(if limited(col, row) { value } else { 0 });
        }
    }
    write(dir, &format!("{stem}.pgm"), image);
    write(
        dir,
        &format!("{stem}.yaml"),
        format!("image: {stem}.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 1.0\nfree_thresh: 0.0\nmode: raw\nfilter_type: 2\nmultiplier: 0.01\n"),
    );
}

#[test]
fn a_maps_directory_applies_name_speed_yaml_and_serves_no_mask_as_a_map() {
    let d = scratch("speed-dir");
    for f in ["warehouse.yaml", "warehouse.pgm"] {
        std::fs::copy(shipped_path(f), d.join(f)).unwrap();
    }
    speed_mask(&d, "warehouse.speed", 40, |col, _| col < 100);
    let registry = MapRegistry::load_dir(&d, &LoadOptions::default()).unwrap();
    assert_eq!(registry.ids().collect::<Vec<_>>(), ["warehouse"]);
    let mask = registry
        .get("warehouse")
        .unwrap()
        .grid()
        .speed_mask()
        .unwrap();
    assert_eq!(mask.unit(), SpeedUnit::MetresPerSecond);
    assert_eq!(mask.limited_cells(), 100 * 400);
    assert!((mask.limit_mps(0, 1.0).unwrap() - 0.4).abs() < 1e-12);
    assert!(registry.unpaired_images().is_empty());
}

#[test]
fn plan_and_map_save_take_a_speed_mask_on_the_command_line() {
    let d = scratch("speed-cli");
    // 0.3 m/s everywhere: no reference sample is faster.
    speed_mask(&d, "slow", 30, |_, _| true);
    let mask = d.join("slow.yaml");
    let map = shipped_path("warehouse.yaml");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "plan",
            "--map",
            map.to_str().unwrap(),
            "--start",
            "2,3,1.5708",
            "--goal",
            "20,16,0",
        ];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| support::cli::run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (code, out, err) = run(args(&[
        "--profile",
        "--json",
        "--speed-mask",
        mask.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let fastest = json["reference"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["v"].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(fastest <= 0.3 + 1e-6 && fastest > 0.29, "{fastest}");
    // A keepout mask given as the speed mask is refused in one line.
    let keepout = write(
        &d,
        "k.yaml",
        std::fs::read_to_string(&mask)
            .unwrap()
            .replace("filter_type: 2", "filter_type: 0"),
    );
    let (code, _, err) = run(args(&["--speed-mask", keepout.to_str().unwrap()]));
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("k.yaml:8: filter_type 0 is a keepout mask"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // map save writes the mask beside the map; both load back to the same version.
    let out = d.join("saved.yaml");
    let (code, _, err) = support::cli::run(&[
        "map",
        "save",
        map.to_str().unwrap(),
        "--speed-mask",
        mask.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let masks = MaskFiles {
        keepout: None,
        speed: Some(&mask),
    };
    let original = load_map_with_masks(&map, masks, &LoadOptions::default()).unwrap();
    let saved = load_map_in_dir(&out, &LoadOptions::default()).unwrap();
    assert!(d.join("saved.speed.yaml").is_file());
    assert_eq!(saved.speed_mask(), original.speed_mask());
    assert_eq!(saved.version(), original.version());
}

/// A 40 x 20 map of 0.1 m cells, free.
fn small_grid() -> proto::OccupancyGrid {
    proto::OccupancyGrid {
        width: 40,
        height: 20,
        resolution: 0.1,
        origin: Some(proto::Point2D { x: 0.0, y: 0.0 }),
        cells: vec![0; 800],
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn masks_go_through_put_come_back_from_get_and_are_written_with_the_map() {
    let mut server = TestServer::start(config());
    let mut maps = MapsClient::new(channel(server.addr).await);
    let values: Vec<u8> = (0..800).map(|k| if k % 40 < 10 { 25 } else { 0 }).collect();
    let keepout: Vec<u8> = (0..800)
        .map(|k| if k % 40 == 39 { 100 } else { 0 })
        .collect();
    let put =
        |grid: proto::OccupancyGrid, keepout: Option<proto::KeepoutMask>| proto::MapsPutRequest {
            map_id: "zoned".into(),
            grid: Some(grid),
            if_version: None,
            keepout,
        };
    let grid = proto::OccupancyGrid {
        speed_mask: Some(proto::SpeedMask {
            filter_type: 2,
            base: 0.0,
            multiplier: Some(0.02),
            values: values.clone(),
        }),
        ..small_grid()
    };
    let mask = proto::KeepoutMask {
        base: 0.0,
        multiplier: None,
        values: keepout,
    };
    // A keepout file left beside the map would be applied again on reload: a put removes it.
    let dir = server.state.config.maps_dir.clone();
    speed_mask(&dir, "zoned.keepout", 100, |_, _| false);
    let info = maps
        .put(put(grid.clone(), Some(mask)))
        .await
        .unwrap()
        .into_inner()
        .info
        .unwrap();
    assert_eq!((info.speed_limited_cells, info.speed_filter_type), (200, 2));
    let got = maps
        .get(proto::MapsGetRequest {
            map_id: "zoned".into(),
            include_cells: true,
        })
        .await
        .unwrap()
        .into_inner()
        .grid
        .unwrap();
    assert_eq!(got.speed_mask.as_ref().unwrap().values, values);
    assert_eq!(got.speed_mask.as_ref().unwrap().multiplier, Some(0.02));
    // The keepout column is occupied in the stored cells.
    assert!((0..20).all(|j| got.cells[j * 40 + 39] == 1));
    assert!((0..20).all(|j| got.cells[j * 40 + 38] == 0));
    // Written with the map: the directory loads back to the same version.
    assert!(dir.join("zoned.speed.yaml").is_file());
    assert!(!dir.join("zoned.keepout.yaml").exists());
    let back = load_map_in_dir(&dir.join("zoned.yaml"), &LoadOptions::default()).unwrap();
    assert_eq!(format!("{:016x}", back.version()), info.version);
    // A put without a mask drops it, and its file.
    let plain = maps
        .put(put(small_grid(), None))
        .await
        .unwrap()
        .into_inner()
        .info
        .unwrap();
    assert_eq!(plain.speed_limited_cells, 0);
    assert!(!dir.join("zoned.speed.yaml").exists());
    assert_ne!(plain.version, info.version);
    // Bad masks are refused field by field.
    let with = |m: proto::SpeedMask| proto::OccupancyGrid {
        speed_mask: Some(m),
        ..small_grid()
    };
    let good = proto::SpeedMask {
        filter_type: 1,
        base: 0.0,
        multiplier: None,
        values: values.clone(),
    };
    let cases = [
        (
            with(proto::SpeedMask {
                filter_type: 3,
                ..good.clone()
            }),
            None,
            "grid.speed_mask.filter_type",
        ),
        (
            with(proto::SpeedMask {
                values: vec![1; 799],
                ..good.clone()
            }),
            None,
            "grid.speed_mask.values",
        ),
        (
            with(proto::SpeedMask {
                values: vec![101; 800],
                ..good.clone()
            }),
            None,
            "grid.speed_mask.values",
        ),
        (
            with(proto::SpeedMask {
                base: 100.0,
                multiplier: Some(-4.0),
                ..good.clone()
            }),
            None,
            "grid.speed_mask.multiplier",
        ),
        (
            with(proto::SpeedMask {
                base: f64::NAN,
                ..good.clone()
            }),
            None,
            "grid.speed_mask.base",
        ),
        (
            small_grid(),
            Some(proto::KeepoutMask {
                base: -1.0,
                multiplier: None,
                values: vec![0; 800],
            }),
            "keepout.base",
        ),
        (
            small_grid(),
            Some(proto::KeepoutMask {
                base: 0.0,
                multiplier: None,
                values: vec![7; 10],
            }),
            "keepout.values",
        ),
        (
            small_grid(),
            Some(proto::KeepoutMask {
                base: 0.0,
                multiplier: None,
                values: vec![200; 800],
            }),
            "keepout.values",
        ),
    ];
    for (grid, keepout, field) in cases {
        let e = maps.put(put(grid, keepout)).await.unwrap_err();
        assert_eq!(e.code(), tonic::Code::InvalidArgument, "{field}: {e:?}");
        assert_eq!(bad_fields(&e), [field], "{e:?}");
    }
    // An id that names a mask file is not a map's.
    for id in ["lane.speed", "lane.KEEPOUT"] {
        let e = maps
            .put(proto::MapsPutRequest {
                map_id: id.into(),
                ..put(small_grid(), None)
            })
            .await
            .unwrap_err();
        assert_eq!(bad_fields(&e), ["map_id"], "{e:?}");
    }
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_on_a_served_map_keeps_its_speed_mask() {
    let cfg = config();
    // 0.25 m/s over the first aisle (x < 8 m), where the README route starts.
    speed_mask(&cfg.maps_dir, "warehouse.speed", 25, |col, _| col < 160);
    let mut server = TestServer::start(cfg);
    let mut client = planner(server.addr).await;
    let request = proto::PlanRequest {
        profile_sample_period: Some(0.02),
        ..warehouse_request()
    };
    let r = client.plan(request).await.unwrap().into_inner();
    let samples = r.reference.unwrap().samples;
    let inside = |s: &proto::ReferenceSample| s.pose.as_ref().is_some_and(|p| p.x < 7.5);
    let fastest_in = samples
        .iter()
        .filter(|s| inside(s))
        .map(|s| s.path_speed.abs())
        .fold(0.0, f64::max);
    let fastest_out = samples
        .iter()
        .filter(|s| !inside(s))
        .map(|s| s.path_speed.abs())
        .fold(0.0, f64::max);
    assert!(
        fastest_in <= 0.25 + 1e-6 && fastest_in > 0.24,
        "{fastest_in}"
    );
    assert!(fastest_out > 0.8, "{fastest_out}");
    server.stop();
}
