//! Bad values on the command line: exit 2 and one line that names the option, says what is
//! wrong with the value and what is allowed; clap's own messages keep their content.

mod support;

use support::cli::{example_plan, run, shipped};

/// Runs a command that must fail as bad input; returns its one stderr line.
fn refused(args: &[&str]) -> String {
    let (code, out, err) = run(args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(out.is_empty(), "{args:?}: {out}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn plan_with(extra: &[&str]) -> String {
    let map = shipped("warehouse.yaml");
    let mut args = example_plan(&map).to_vec();
    args.extend(extra);
    refused(&args)
}

#[test]
fn negative_numbers_are_read_as_values_and_refused_for_what_they_are() {
    for (option, value, allowed) in [
        ("--safety-margin", "-1", "at least 0"),
        ("--resolution", "-1", "greater than 0"),
        ("--time-budget-ms", "-5", "at least 1"),
        ("--heuristic-weight", "-2", "between 1 and 10"),
        ("--upsample", "-3", "between 1 and 1000"),
    ] {
        let err = plan_with(&[option, value]);
        assert!(!err.contains("unexpected argument"), "{err}");
        assert!(err.contains(option) && err.contains(allowed), "{err}");
    }
}

#[test]
fn lattice_sizes_out_of_range_name_the_option_and_the_range_in_a_short_line() {
    for (option, range) in [("--turn-levels", "1 and 8"), ("--yaw-bins", "12 and 720")] {
        let err = plan_with(&[option, "0"]);
        assert!(err.contains(option) && err.contains(range), "{err}");
        assert!(!err.contains("PlannerConfig"), "{err}");
        assert!(err.len() < 120, "{} characters: {err}", err.len());
    }
    let err = plan_with(&["--lattice-cell", "0"]);
    assert!(
        err.contains("--lattice-cell") && err.contains("between 0.01 and 10"),
        "{err}"
    );
}

#[test]
fn huge_numbers_print_in_a_short_form() {
    let err = refused(&["model", "solve", "--wl", "1", "--wr", "1e308"]);
    assert!(err.contains("1.000e308"), "{err}");
    assert!(err.len() < 120, "{err}");
    let err = plan_with(&["--safety-margin", "-1e300"]);
    assert!(err.len() < 120, "{err}");
}

#[test]
fn clap_messages_keep_the_missing_names_and_the_did_you_mean_tip_without_the_usage() {
    let map = shipped("warehouse.yaml");
    let err = refused(&["plan", "--map", &map, "--start", "2,3,0"]);
    assert!(
        err.contains("required arguments were not provided"),
        "{err}"
    );
    assert!(err.contains("--goal <GOAL>"), "{err}");
    assert!(!err.contains("Usage"), "{err}");
    let err = refused(&["plan", "--map", &map, "--start", "2,3,0", "--gaol", "1,1,0"]);
    assert!(
        err.contains("'--gaol'") && err.contains("'--goal'"),
        "{err}"
    );
    assert!(!err.contains("For more information"), "{err}");
}

#[test]
fn a_yaw_beyond_1e4_rad_is_refused_like_the_service_does() {
    let map = shipped("warehouse.yaml");
    let limit = trackplan::service::convert::MAX_YAW;
    let err = refused(&[
        "plan",
        "--map",
        &map,
        "--start",
        "2,3,1e300",
        "--goal",
        "20,16,0",
    ]);
    assert!(err.contains("yaw") && err.contains("1e4"), "{err}");
    let just_over = format!("20,16,{}", limit * 1.001);
    refused(&[
        "plan", "--map", &map, "--start", "2,3,0", "--goal", &just_over,
    ]);
    refused(&["map", "check", &map, "--pose", "8.5,1.1,-2e4"]);
    // Within the limit a large yaw is an ordinary heading (here 1000 turns plus 0.3 rad).
    let within = format!("8.5,1.1,{}", 2000.0 * std::f64::consts::PI + 0.3);
    let (code, _, err) = run(&["map", "check", &map, "--pose", &within]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn resolution_is_refused_on_a_yaml_map_which_states_its_own() {
    let err = plan_with(&["--resolution", "0.5"]);
    assert!(
        err.contains("--resolution") && err.contains("states its own"),
        "{err}"
    );
    let err = refused(&[
        "map",
        "info",
        &shipped("warehouse.yaml"),
        "--resolution",
        "0.5",
    ]);
    assert!(err.contains("states its own"), "{err}");
    // A bare PGM takes it.
    let (code, out, err) = run(&[
        "map",
        "info",
        &shipped("warehouse.pgm"),
        "--resolution",
        "0.5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["resolution"], 0.5);
}

#[test]
fn help_shows_every_default_and_no_developer_notes() {
    let (_, plan, _) = run(&["plan", "--help"]);
    let c = trackplan::plan::PlannerConfig::default();
    for (option, default) in [
        ("--heuristic-weight", c.heuristic_weight.to_string()),
        ("--lattice-cell", c.cell.to_string()),
        ("--yaw-bins", c.yaw_bins.to_string()),
        ("--turn-levels", c.turn_levels.to_string()),
        ("--goal-tolerance", "0.1,0.1".into()),
    ] {
        let line = plan.lines().find(|l| l.contains(option)).unwrap();
        assert!(line.contains(&format!("[default: {default}]")), "{line}");
    }
    let line = plan.lines().find(|l| l.contains("--resolution")).unwrap();
    assert!(
        line.contains("0.05 for `.pgm`") && line.contains("0.1 for `.map`"),
        "{line}"
    );
    for cmd in [
        vec!["plan", "--help"],
        vec!["bench", "--help"],
        vec!["map", "check", "--help"],
        vec!["map", "info", "--help"],
        vec!["model", "solve", "--help"],
        vec!["simulate", "--help"],
    ] {
        let (code, help, _) = run(&cmd);
        assert_eq!(code, 0);
        for note in ["clap", "Parsed by", "TODO"] {
            assert!(!help.contains(note), "{cmd:?}: {help}");
        }
    }
}
