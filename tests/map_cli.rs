//! The `trackplan map` commands, run as the real binary.

mod support;

use support::cli::run;

#[test]
fn map_info_json_reports_the_grid() {
    let (code, out, err) = run(&["map", "info", "maps/warehouse.yaml", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["width"], 600);
    assert_eq!(v["height"], 400);
    assert_eq!(v["resolution"], 0.05);
    let f = v["occupied_fraction"].as_f64().unwrap();
    assert!(f > 0.2 && f < 0.4, "{f}");
    let version = v["version"].as_str().unwrap();
    assert_eq!(version.len(), 16);
    assert!(u64::from_str_radix(version, 16).is_ok());
}

#[test]
fn map_info_on_movingai_uses_the_given_resolution() {
    let Some(path) = support::data::bench_data("movingai/den312d.map") else {
        return;
    };
    let path = path.to_str().unwrap();
    let (_, out, _) = run(&["map", "info", path, "--resolution", "0.25", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(65), Some(81))
    );
    assert_eq!(v["resolution"], 0.25);
}

#[test]
fn map_check_reports_free_and_blocked_poses() {
    // Aisle centre (free) and inside a rack (blocked) of the shipped warehouse.
    let (_, out, _) = run(&[
        "map",
        "check",
        "maps/warehouse.yaml",
        "--pose",
        "8.5,1.1,0.3",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["free"], true);
    let c = v["clearance"].as_f64().unwrap();
    assert!(c > 0.1 && c < 0.9, "{c}");
    let (_, out, _) = run(&[
        "map",
        "check",
        "maps/warehouse.yaml",
        "--pose",
        "8.5,2.6,-1.0",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["free"], false);
    assert_eq!(v["clearance"], 0.0);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    for args in [
        &["map", "info", "maps/missing.yaml"][..],
        &["map", "check", "maps/warehouse.yaml", "--pose", "1,nan,0"][..],
    ] {
        let (code, out, err) = run(args);
        assert_eq!(code, 2, "{args:?}");
        assert!(out.is_empty());
        assert!(err.contains("missing.yaml") || err.contains("nan"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}

/// A scale-mode map with every kind of cell: free, occupied, transparent (unknown) and
/// three costs, top row first.
fn scale_map(dir: &std::path::Path) -> std::path::PathBuf {
    // Grey + alpha pixels: (254) free, (0) occupied, alpha 0 unknown, 200 / 160 / 120
    // costs 4 / 38 / 72 (floor(99 (p - 0.196) / 0.454), p = (255 - x) / 255).
    let px: [[u8; 2]; 6] = [
        [254, 255],
        [0, 255],
        [254, 0],
        [200, 255],
        [160, 255],
        [120, 255],
    ];
    let img = image::GrayAlphaImage::from_fn(3, 2, |x, y| image::LumaA(px[(y * 3 + x) as usize]));
    img.save(dir.join("src.png")).unwrap();
    let yaml = "image: src.png\nresolution: 0.25\norigin: [-1.0, 2.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n";
    support::write(dir, "src.yaml", yaml)
}

#[test]
fn map_save_writes_map_server_files_that_load_back_identically() {
    use trackplan::map::{load_map, Cell, LoadOptions};
    let d = support::scratch("map-save");
    let src = scale_map(&d);
    let original = load_map(&src, &LoadOptions::default()).unwrap();
    // Row 0 is the image's bottom row: costs 4 / 38 / 72.
    assert_eq!(original.costs().unwrap(), &[4, 38, 72, 0, 0, 0]);
    for format in ["pgm", "png"] {
        let out = d.join(format!("saved-{format}.yaml"));
        let (code, _, err) = run(&[
            "map",
            "save",
            src.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--format",
            format,
        ]);
        assert_eq!(code, 0, "{err}");
        let back = load_map(&out, &LoadOptions::default()).unwrap();
        assert_eq!(back.cells(), original.cells(), "{format}");
        assert_eq!(back.costs(), original.costs(), "{format}");
        assert_eq!(back.version(), original.version(), "{format}");
        assert_eq!(
            (back.resolution(), back.origin()),
            (original.resolution(), original.origin())
        );
        // Plain map_server YAML: its keys and nothing else, raw mode for a map with costs.
        let text = std::fs::read_to_string(&out).unwrap();
        let keys: Vec<&str> = text.lines().map(|l| l.split(':').next().unwrap()).collect();
        assert_eq!(
            keys,
            [
                "image",
                "resolution",
                "origin",
                "negate",
                "occupied_thresh",
                "free_thresh",
                "mode"
            ]
        );
        assert!(
            text.contains(&format!("image: saved-{format}.{format}\n")),
            "{text}"
        );
        assert!(text.contains("mode: raw\n"), "{text}");
        // map_server's raw rule on the written pixels: the value is the occupancy (0 free,
        // 100 occupied, above 100 unknown, else that cost).
        let img = image::open(d.join(format!("saved-{format}.{format}")))
            .unwrap()
            .to_luma8();
        let want: Vec<(Cell, u8)> = (0..2)
            .flat_map(|j| (0..3).map(move |i| (i, j)))
            .map(|(i, j)| (original.get(i, j).unwrap(), original.cost(i, j)))
            .collect();
        let got: Vec<(Cell, u8)> = (0..2u32)
            .flat_map(|j| (0..3u32).map(move |i| (i, j)))
            .map(|(i, j)| match img.get_pixel(i, 1 - j).0[0] {
                0 => (Cell::Free, 0),
                100 => (Cell::Occupied, 0),
                v if v > 100 => (Cell::Unknown, 0),
                v => (Cell::Free, v),
            })
            .collect();
        assert_eq!(got, want, "{format}");
    }
}

#[test]
fn map_save_of_a_map_without_costs_writes_map_savers_trinary() {
    let d = support::scratch("map-save-trinary");
    let out = d.join("w.yaml");
    let (code, _, err) = run(&[
        "map",
        "save",
        "maps/warehouse.yaml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(d.join("w.pgm")).unwrap(),
        std::fs::read("maps/warehouse.pgm").unwrap()
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("mode: trinary\n") && text.contains("image: w.pgm\n"),
        "{text}"
    );
}

#[test]
fn map_save_refuses_bad_outputs_in_one_line() {
    let d = support::scratch("map-save-bad");
    for (out, word) in [
        (d.join("x.pgm"), "must name a .yaml file"),
        (d.join("missing/dir/x.yaml"), "cannot write"),
    ] {
        let (code, _, err) = run(&[
            "map",
            "save",
            "maps/warehouse.yaml",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_ne!(code, 0);
        assert!(
            err.contains(word) && err.trim().lines().count() == 1,
            "{err}"
        );
    }
    let (code, _, err) = run(&[
        "map",
        "save",
        "maps/warehouse.yaml",
        "--out",
        "x.yaml",
        "--format",
        "gif",
    ]);
    assert_ne!(code, 0, "{err}");
}
