//! `trackplan serve` as a process: it announces where it listens, plans, and stops cleanly on
//! SIGTERM; bad settings exit 2 with one line.

mod support;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::cli::run;

#[test]
fn bad_settings_exit_2_with_one_line_naming_the_setting() {
    let dir = support::scratch("serve-settings");
    let unknown = support::write(&dir, "unknown.toml", "workers = 2\nqueue_length = 5\n");
    let zero_budget = support::write(&dir, "budget.toml", "max_budget_ms = 0\n");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--listen".into(), "nowhere".into()], "--listen"),
        (
            vec![
                "--config".into(),
                dir.join("missing.toml").display().to_string(),
            ],
            "missing.toml",
        ),
        (
            vec!["--config".into(), unknown.display().to_string()],
            "queue_length",
        ),
        (
            vec!["--config".into(), zero_budget.display().to_string()],
            "max_budget_ms",
        ),
        (
            vec![
                "--maps".into(),
                dir.join("no-such-dir").display().to_string(),
            ],
            "no-such-dir",
        ),
        (vec!["--queue".into(), "1000000".into()], "queue"),
        (vec!["--log-format".into(), "xml".into()], "xml"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["serve".to_string(), "--listen".into(), "127.0.0.1:0".into()];
        args.extend(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, stdout, stderr) = run(&args);
        assert_eq!(code, 2, "{args:?}: {stdout} {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

#[test]
fn serve_announces_its_address_plans_and_stops_on_sigterm() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trackplan"))
        .args([
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--drain-delay-ms",
            "100",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    let addr: std::net::SocketAddr = first
        .split("serving gRPC on ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or_else(|| panic!("no address in {first:?}"))
        .parse()
        .unwrap();
    // Three maps, the built-in vehicle and the two shipped ones, then the grpcurl hint.
    let announced: Vec<String> = lines.by_ref().take(8).map(|l| l.unwrap()).collect();
    for map in ["corridor", "warehouse", "yard"] {
        assert!(
            announced.iter().any(|l| l.contains(&format!("map {map}"))),
            "{announced:?}"
        );
    }
    for (id, kind) in [("tracked", "(tracked)"), ("tricycle", "(tricycle)")] {
        assert!(
            announced
                .iter()
                .any(|l| l.contains(&format!("vehicle {id}")) && l.contains(kind)),
            "{announced:?}"
        );
    }
    assert!(announced
        .iter()
        .any(|l| l.contains("grpcurl") && l.contains(&addr.to_string())));

    let runtime = tokio::runtime::Runtime::new().unwrap();
    let segments = runtime.block_on(async {
        use trackplan::service::proto;
        let mut client = proto::planner_client::PlannerClient::connect(format!("http://{addr}"))
            .await
            .unwrap();
        let request = proto::PlanRequest {
            map_id: "warehouse".into(),
            start: Some(proto::Pose2D {
                x: 2.0,
                y: 3.0,
                yaw: std::f64::consts::FRAC_PI_2,
            }),
            goal: Some(proto::Pose2D {
                x: 20.0,
                y: 16.0,
                yaw: 0.0,
            }),
            ..Default::default()
        };
        client
            .plan(request)
            .await
            .unwrap()
            .into_inner()
            .segments
            .len()
    });
    assert!(segments > 0);

    let pid = child.id() as i32;
    // SAFETY: sending a signal to our own child process.
    unsafe {
        libc::kill(pid, libc::SIGTERM);
    }
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "serve did not stop"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(stderr.contains("plan answered"), "{stderr}");
    assert!(stderr.contains("shutting down"), "{stderr}");
    assert!(stderr.contains("stopped"), "{stderr}");
}

#[test]
fn serve_json_announces_one_object_and_the_metrics_addr_alias_starts_the_viewer() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trackplan"))
        .args([
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--metrics-addr",
            "127.0.0.1:0",
            "--drain-delay-ms",
            "0",
            "--json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    let announced: serde_json::Value = serde_json::from_str(&first).unwrap();
    let grpc: std::net::SocketAddr = announced["grpc"].as_str().unwrap().parse().unwrap();
    assert_ne!(grpc.port(), 0);
    let http: std::net::SocketAddr = announced["http"].as_str().unwrap().parse().unwrap();
    assert_eq!(announced["viewer"], format!("http://{http}/"));
    assert_eq!(announced["metrics"], format!("http://{http}/metrics"));
    let maps: Vec<&str> = announced["maps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["id"].as_str().unwrap())
        .collect();
    assert_eq!(maps, ["corridor", "warehouse", "yard"]);
    // The one JSON line is all stdout says.
    let page = {
        use std::io::{Read, Write};
        let mut stream = std::net::TcpStream::connect(http).unwrap();
        stream
            .write_all(b"GET / HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")
            .unwrap();
        let mut page = String::new();
        stream.read_to_string(&mut page).unwrap();
        page
    };
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(page.contains("trackplan viewer"), "{page}");
    // SAFETY: sending a signal to our own child process.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    assert!(child.wait().unwrap().success());
    assert!(lines.next().is_none(), "more than one line on stdout");
}
