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
        Err(VehicleError::Parse(_))
    ));
    assert!(matches!(
        Vehicle::from_toml_str(&with("axles", "2.5")),
        Err(VehicleError::Parse(_))
    ));
}

#[test]
fn the_footprint_must_contain_the_tracks() {
    assert_eq!(
        field_of(&with("footprint_length", "0.5")),
        "footprint_length"
    );
    assert_eq!(field_of(&with("footprint_width", "0.4")), "footprint_width");
}

#[test]
fn malformed_profiles_are_parse_errors() {
    let missing = DEFAULT_VEHICLE_TOML
        .lines()
        .filter(|l| !l.starts_with("gauge"))
        .collect::<Vec<_>>()
        .join("\n");
    for text in [
        missing.as_str(),
        "this is not toml",
        "name = 'x'\ngauge = 'wide'\n",
        &format!("{DEFAULT_VEHICLE_TOML}\ncolour = 'red'\n"),
        "",
    ] {
        match Vehicle::from_toml_str(text) {
            Err(VehicleError::Parse(msg)) => assert!(!msg.contains('\n')),
            other => panic!("{text:?} gave {other:?}"),
        }
    }
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    match Vehicle::from_file("/nonexistent/vehicle.toml") {
        Err(VehicleError::Io { path, .. }) => assert!(path.contains("nonexistent")),
        other => panic!("{other:?}"),
    }
}
