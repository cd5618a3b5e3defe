//! Every way a vehicle profile can be wrong gets a typed error naming the field.

use trackplan::model::{Vehicle, VehicleError, DEFAULT_VEHICLE_TOML};

fn with(key: &str, value: &str) -> String {
    DEFAULT_VEHICLE_TOML
        .lines()
        .map(|l| {
            if l.split('=').next().map(str::trim) == Some(key) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn field_of(text: &str) -> &'static str {
    match Vehicle::from_toml_str(text) {
        Err(VehicleError::Invalid { field, .. }) => field,
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn the_embedded_default_parses() {
    assert_eq!(
        Vehicle::from_toml_str(DEFAULT_VEHICLE_TOML).unwrap(),
        Vehicle::default()
    );
}

#[test]
fn zero_negative_and_non_finite_values_name_their_field() {
    let keys = [
        "gauge",
        "contact_length",
        "sprocket_radius",
        "weight",
        "friction",
        "footprint_length",
        "footprint_width",
        "max_sprocket_speed",
        "max_sprocket_accel",
    ];
    for key in keys {
        for bad in ["0.0", "-1.0", "nan", "inf", "-inf"] {
            let text = with(key, bad);
            let field = field_of(&text);
            // A shrunken track may first trip the footprint check; never a different field.
            assert_eq!(field, key, "{key} = {bad}");
            let msg = Vehicle::from_toml_str(&text).unwrap_err().to_string();
            assert!(msg.contains(key), "{msg}");
        }
    }
}

#[test]
fn axle_count_must_be_at_least_one_and_bounded() {
    assert_eq!(field_of(&with("axles", "0")), "axles");
    assert_eq!(field_of(&with("axles", "100000")), "axles");
    assert!(matches!(
        Vehicle::from_toml_str(&with("axles", "-3")),
        Err(VehicleError::Parse { .. })
    ));
    assert!(matches!(
        Vehicle::from_toml_str(&with("axles", "2.5")),
        Err(VehicleError::Parse { .. })
    ));
}

#[test]
fn the_footprint_must_contain_the_tracks() {
    assert_eq!(
        field_of(&with("footprint_length", "0.5")),
        "footprint_length"
    );
    assert_eq!(field_of(&with("footprint_width", "0.4")), "footprint_width");
    // 0.8 m of footprint around 0.7 m of track: the centre may move 5 cm either way.
    for offset in ["0.05001", "-0.05001", "nan", "inf"] {
        let text = format!("{DEFAULT_VEHICLE_TOML}\nfootprint_offset = {offset}\n");
        assert_eq!(field_of(&text), "footprint_offset", "{offset}");
    }
    for offset in [0.05, -0.05, 0.0, 0.02] {
        let text = format!("{DEFAULT_VEHICLE_TOML}\nfootprint_offset = {offset:?}\n");
        let v = Vehicle::from_toml_str(&text).unwrap();
        assert_eq!(v.footprint_offset, offset);
        // It round-trips, and a centred footprint writes no key at all.
        let written = v.to_toml_string();
        assert_eq!(written.contains("footprint_offset"), offset != 0.0);
        assert_eq!(Vehicle::from_toml_str(&written).unwrap(), v);
    }
}

#[test]
fn malformed_profiles_are_parse_errors_at_their_line_and_column() {
    for (text, line, column, word) in [
        ("this is not toml", 1, 6, "key"),
        ("name = 'x'\ngauge = 'wide'\n", 2, 9, "expected f64"),
        ("name = 'x'\ngauge = 0.5\naxles = -3\n", 3, 9, "u32"),
        (
            &format!("{DEFAULT_VEHICLE_TOML}\ncolour = 'red'\n"),
            15,
            1,
            "unknown field `colour`",
        ),
    ] {
        match Vehicle::from_toml_str(text) {
            Err(e @ VehicleError::Parse { .. }) => {
                let VehicleError::Parse {
                    line: l,
                    column: c,
                    ref message,
                    ..
                } = e
                else {
                    unreachable!()
                };
                assert_eq!((l, c), (line, column), "{text:?}: {e}");
                assert!(message.contains(word) && !message.contains('\n'), "{e}");
                assert!(
                    e.to_string()
                        .starts_with(&format!("vehicle profile, line {line}, column {column}: ")),
                    "{e}"
                );
            }
            other => panic!("{text:?} gave {other:?}"),
        }
    }
}

#[test]
fn a_missing_key_is_named_with_its_meaning_not_quoted_from_line_1() {
    let missing = DEFAULT_VEHICLE_TOML
        .lines()
        .filter(|l| !l.starts_with("gauge"))
        .collect::<Vec<_>>()
        .join("\n");
    let e = Vehicle::from_toml_str(&missing).unwrap_err();
    assert!(
        matches!(
            e,
            VehicleError::MissingKey {
                key: "gauge",
                file: None,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "vehicle profile: required key `gauge` is missing: add a line `gauge = <value>` (track gauge d, m)"
    );
    // The first required key in file order that is absent; an empty file lacks the name.
    assert!(matches!(
        Vehicle::from_toml_str(""),
        Err(VehicleError::MissingKey { key: "name", .. })
    ));
    // Read from a file, the message names the file and nothing of its first line.
    let path = std::env::temp_dir().join(format!("trackplan-missing-{}.toml", std::process::id()));
    std::fs::write(&path, &missing).unwrap();
    let e = Vehicle::from_file(&path).unwrap_err().to_string();
    std::fs::remove_file(&path).ok();
    assert!(
        e.starts_with(&format!("{}: required key `gauge`", path.display())),
        "{e}"
    );
    assert!(!e.contains("Moghadam"), "{e}");
}

#[test]
fn a_misspelt_key_is_reported_as_unknown_where_it_is() {
    let text = DEFAULT_VEHICLE_TOML.replace("gauge = 0.5", "guage = 0.5");
    match Vehicle::from_toml_str(&text) {
        Err(VehicleError::Parse {
            line: 4,
            column: 1,
            message,
            ..
        }) => {
            assert!(message.starts_with("unknown field `guage`"), "{message}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn huge_values_print_in_exponent_form_and_file_errors_name_the_file() {
    let e = Vehicle::from_toml_str(&with("max_sprocket_accel", "-1e308"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "vehicle field `max_sprocket_accel` = -1e308 is invalid: must be within [0.01, 1e5] rad/s²"
    );
    let path = std::env::temp_dir().join(format!("trackplan-huge-{}.toml", std::process::id()));
    std::fs::write(&path, with("weight", "0.0")).unwrap();
    let e = Vehicle::from_file(&path).unwrap_err();
    std::fs::remove_file(&path).ok();
    assert!(
        matches!(&e, VehicleError::InFile { source, .. } if matches!(**source, VehicleError::Invalid { field: "weight", .. })),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with(&path.display().to_string()),
        "{e}"
    );
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    match Vehicle::from_file("/nonexistent/vehicle.toml") {
        Err(VehicleError::Io { path, .. }) => assert!(path.contains("nonexistent")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_binary_profile_is_a_parse_error_at_the_bad_byte() {
    let path = std::env::temp_dir().join(format!("trackplan-binary-{}.toml", std::process::id()));
    std::fs::write(&path, b"name = 'x'\ngau\xffge = 1\n").unwrap();
    let e = Vehicle::from_file(&path).unwrap_err();
    std::fs::remove_file(&path).ok();
    assert!(
        matches!(
            e,
            VehicleError::Parse {
                line: 2,
                column: 4,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string().ends_with("byte 0xff is not UTF-8 text"),
        "{e}"
    );
}

/// Every numeric field is refused just outside its documented range, naming the field, and
/// the range's text states the same bounds the check uses.
#[test]
fn every_field_is_refused_just_outside_its_range() {
    use trackplan::model::FIELD_RANGES;
    for range in FIELD_RANGES {
        let text = format!("[{}, {}]", short(range.min), short(range.max));
        assert!(
            range.allowed.contains(&text),
            "{}: {}",
            range.field,
            range.allowed
        );
        for bad in [range.min * 0.999, range.max * 1.001, -range.min, f64::NAN] {
            let value = if bad.is_nan() {
                "nan".to_string()
            } else {
                format!("{bad:?}")
            };
            let e = Vehicle::from_toml_str(&with(range.field, &value)).unwrap_err();
            assert!(
                matches!(e, VehicleError::Invalid { field, .. } if field == range.field),
                "{} = {bad}: {e}",
                range.field
            );
        }
    }
    let long = "x".repeat(129);
    let e = Vehicle::from_toml_str(&with("name", &format!("\"{long}\""))).unwrap_err();
    assert!(
        matches!(e, VehicleError::Invalid { field: "name", .. }),
        "{e}"
    );
    assert!(Vehicle::from_toml_str(&with("name", &format!("\"{}\"", &long[1..]))).is_ok());
}

/// `1e5` as the range text writes it; plain decimals otherwise.
fn short(v: f64) -> String {
    if v >= 1e4 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The default profile with a `[turning]` table whose `key` is `value`.
fn with_turning(key: &str, value: &str) -> String {
    let mut table = [
        ("c1", "1.45"),
        ("c2", "0.05"),
        ("c3", "0.68"),
        ("c4", "0.00035"),
        ("icr_offset", "-0.06"),
    ]
    .map(|(k, v)| (k, v.to_string()));
    for entry in table.iter_mut() {
        if entry.0 == key {
            entry.1 = value.to_string();
        }
    }
    let lines: Vec<String> = table.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    format!("{DEFAULT_VEHICLE_TOML}\n[turning]\n{}\n", lines.join("\n"))
}

#[test]
fn a_measured_turning_table_parses_and_every_bad_constant_is_named() {
    let v = Vehicle::from_toml_str(&with_turning("c1", "1.45")).unwrap();
    let t = v.turning.expect("the table is read");
    assert_eq!((t.c1, t.c3, t.icr_offset), (1.45, 0.68, -0.06));
    assert_eq!(Vehicle::from_toml_str(&v.to_toml_string()).unwrap(), v);
    for (key, value) in [
        ("c1", "0.1"),
        ("c1", "inf"),
        ("c1", "2.5"),  // c1 c3 = 1.7: faster than the tracks on a straight
        ("c2", "-0.8"), // the tightest arc's radius would be negative
        ("c2", "nan"),
        ("c3", "0.1"),
        ("c3", "1.6"),
        ("c4", "0.2"),
        ("icr_offset", "0.5"), // beyond half the 0.7 m contact
        ("icr_offset", "-1e300"),
    ] {
        let field = field_of(&with_turning(key, value));
        assert_eq!(field, format!("turning.{key}"), "{key} = {value}");
    }
    // An incomplete or misspelt table is a parse error at its line.
    let missing = format!("{DEFAULT_VEHICLE_TOML}\n[turning]\nc1 = 1.4\n");
    assert!(matches!(
        Vehicle::from_toml_str(&missing),
        Err(VehicleError::Parse { .. })
    ));
    let unknown = with_turning("c1", "1.45") + "c5 = 1\n";
    match Vehicle::from_toml_str(&unknown) {
        Err(VehicleError::Parse { message, .. }) => assert!(message.contains("c5"), "{message}"),
        other => panic!("{other:?}"),
    }
}
