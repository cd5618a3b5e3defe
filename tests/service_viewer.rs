//! The browser viewer on the HTTP listener: a link plans in a real (headless) browser and
//! the page shows the plan gRPC gives for the same request; bad requests get the HTTP status
//! and a JSON body naming the key, as the service's own validation and admission decide.

mod support;

use serde_json::Value;
use std::net::SocketAddr;
use std::time::Duration;
use support::browser;
use support::service::*;
use trackplan::service::proto;
use trackplan::service::viewer::VIEWER_SAMPLE_PERIOD;

/// The README example's start yaw as typed in the link (`1.5708`, not exactly pi/2).
#[allow(clippy::approx_constant)]
const TYPED_NORTH: f64 = 1.5708;

/// The README example as a viewer link.
const README_LINK: &str = "/?map=warehouse&start=2,3,1.5708&goal=20,16,0";

/// One server with its HTTP listener on for the whole test binary.
fn server() -> &'static TestServer {
    static S: std::sync::OnceLock<TestServer> = std::sync::OnceLock::new();
    S.get_or_init(|| {
        let mut config = config();
        config.http_addr = Some(SocketAddr::from(([127, 0, 0, 1], 0)));
        TestServer::start(config)
    })
}

fn http_addr(server: &TestServer) -> SocketAddr {
    server.http_addr.expect("the HTTP listener is on")
}

/// The README request over gRPC, exactly as the viewer link asks it.
async fn grpc_readme_plan(addr: SocketAddr) -> proto::PlanResponse {
    let request = proto::PlanRequest {
        start: Some(pose(2.0, 3.0, TYPED_NORTH)),
        profile_sample_period: Some(VIEWER_SAMPLE_PERIOD),
        ..warehouse_request()
    };
    planner(addr)
        .await
        .plan(request)
        .await
        .unwrap()
        .into_inner()
}

/// The value of `attribute` on the element with `id` in `dom`.
fn attribute(dom: &str, id: &str, attribute: &str) -> Option<String> {
    let at = dom.find(&format!("id=\"{id}\""))?;
    let tag_end = at + dom[at..].find('>')?;
    let tag_start = dom[..at].rfind('<')?;
    let tag = &dom[tag_start..tag_end];
    let key = format!("{attribute}=\"");
    let from = tag.find(&key)? + key.len();
    Some(tag[from..from + tag[from..].find('"')?].to_string())
}

/// The markup inside the element with `id` up to its first `</div>` (the pictures' holders
/// are divs that hold one SVG, which has no div of its own).
fn inside<'a>(dom: &'a str, id: &str) -> &'a str {
    let at = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no #{id}"));
    let rest = &dom[at..];
    &rest[..rest.find("</div>").unwrap_or(rest.len())]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_link_plans_in_the_browser_and_shows_the_plan_grpc_gives() {
    let Some(chromium) = browser::chromium() else {
        return;
    };
    let server = server();
    let expected = grpc_readme_plan(server.addr).await;
    let stats = expected.stats.unwrap();
    let url = format!("http://{}{README_LINK}", http_addr(server));
    let dom = tokio::task::spawn_blocking({
        let (chromium, url) = (chromium.clone(), url.clone());
        move || browser::dump_dom(&chromium, &url)
    })
    .await
    .unwrap();
    assert_eq!(
        attribute(&dom, "request", "id").as_deref(),
        Some("request"),
        "the page did not load: {dom}"
    );
    let state = dom
        .split("<body data-state=\"")
        .nth(1)
        .and_then(|s| s.split('"').next());
    assert_eq!(state, Some("done"), "{}", inside(&dom, "status"));
    let length: f64 = attribute(&dom, "length", "data-length-m")
        .expect("the page shows the length")
        .parse()
        .unwrap();
    assert_eq!(length, stats.length, "the page's length is the gRPC plan's");
    assert!(
        inside(&dom, "length").contains(&format!("{:.2} m", stats.length)),
        "{}",
        inside(&dom, "length")
    );
    let duration: f64 = attribute(&dom, "duration", "data-value")
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(duration, expected.profile.unwrap().duration);
    let clearance: f64 = attribute(&dom, "clearance", "data-value")
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(clearance, stats.min_clearance);
    // The path is drawn: one polyline per drive (this plan drives forward only, so none is
    // dashed) in its kind's colour, besides the legend's sample of each kind.
    let map = inside(&dom, "map-svg");
    let drives = expected
        .segments
        .iter()
        .filter(|s| s.kind != proto::SegmentKind::Pivot as i32)
        .count();
    assert!(drives > 0 && expected.segments.iter().all(|s| !s.reverse));
    let drawn: usize = ["#1F77B4", "#2CA02C", "#FF7F0E"]
        .iter()
        .map(|colour| {
            map.matches(&format!(
                "<polyline fill=\"none\" opacity=\"1\" stroke=\"{colour}\" stroke-width=\"3\""
            ))
            .count()
                - 1
        })
        .sum();
    assert_eq!(drawn, drives, "the map picture's path");
    assert!(map.contains("min clearance"), "no clearance mark");
    assert!(
        inside(&dom, "profile-view").contains("sprocket"),
        "no profile plot"
    );

    let shot = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer-warehouse.png");
    let _ = std::fs::remove_file(&shot);
    tokio::task::spawn_blocking({
        let shot = shot.clone();
        move || browser::screenshot(&chromium, &url, &shot)
    })
    .await
    .unwrap();
    let png = std::fs::read(&shot).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000);
    println!("screenshot: {}", shot.display());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_link_shows_the_error_and_marks_the_field() {
    let Some(chromium) = browser::chromium() else {
        return;
    };
    let url = format!(
        "http://{}/?map=warehouse&start=NaN,3,0&goal=20,16,0",
        http_addr(server())
    );
    let dom = tokio::task::spawn_blocking(move || browser::dump_dom(&chromium, &url))
        .await
        .unwrap();
    let status = inside(&dom, "status");
    assert!(dom.contains("<body data-state=\"error\""), "{status}");
    assert!(status.contains("invalid_request [start]"), "{status}");
    assert_eq!(
        attribute(&dom, "start", "aria-invalid").as_deref(),
        Some("true")
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn get_and_post_plan_what_grpc_plans() {
    let server = server();
    let expected = grpc_readme_plan(server.addr).await.stats.unwrap();
    let at = http_addr(server);
    let get = http(at, "GET", &format!("/api/plan{}", &README_LINK[1..]), None).await;
    assert_eq!(get.status, 200, "{}", get.body);
    assert_eq!(get.header("content-type"), Some("application/json"));
    let post_body = br#"{"map": "warehouse", "start": "2,3,1.5708", "goal": "20,16,0"}"#;
    let post = http(at, "POST", "/api/plan", Some(post_body)).await;
    assert_eq!(post.status, 200, "{}", post.body);
    for answer in [get.json(), post.json()] {
        let stats = &answer["stats"];
        assert_eq!(stats["length_m"].as_f64(), Some(expected.length));
        assert_eq!(
            stats["min_clearance_m"].as_f64(),
            Some(expected.min_clearance)
        );
        assert_eq!(
            stats["segments"].as_u64(),
            Some(u64::from(expected.segment_count))
        );
        assert!(answer["svg"].as_str().unwrap().starts_with("<svg"));
        assert!(answer["profile_svg"].as_str().unwrap().starts_with("<svg"));
        // A tracked vehicle's peak is its sprockets'; the tricycle's keys stay null.
        assert!(stats["peak_sprocket_speed_rad_s"].as_f64().unwrap() > 0.0);
        assert!(stats["peak_drive_speed_rad_s"].is_null());
        // Where the picture puts the world: the map's 30 m x 20 m over its plot area.
        let f = &answer["frame"];
        assert_eq!(
            (f["x_min"].as_f64(), f["x_max"].as_f64()),
            (Some(0.0), Some(30.0))
        );
        assert_eq!(
            (f["y_min"].as_f64(), f["y_max"].as_f64()),
            (Some(0.0), Some(20.0))
        );
    }
    let page = http(at, "GET", "/", None).await;
    assert_eq!(page.status, 200);
    assert!(page.body.contains("<script src=\"/viewer.js\">"));
    let csp = page.header("content-security-policy").unwrap();
    assert!(csp.contains("default-src 'none'"), "{csp}");
    let script = http(at, "GET", "/viewer.js", None).await;
    assert_eq!(script.status, 200);
    assert!(script.body.contains("/api/plan"));
    // Viewer plans are counted beside the gRPC calls.
    let metrics = http(at, "GET", "/metrics", None).await;
    assert!(
        metrics.body.contains("method=\"Viewer.Plan\",code=\"Ok\"")
            || metrics.body.contains("code=\"Ok\",method=\"Viewer.Plan\""),
        "{}",
        metrics.body
    );
}

/// The `error` object of an answer, checked to have `status`, `reason` and `field`.
fn assert_error(answer: &HttpAnswer, status: u16, reason: &str, field: Option<&str>) -> Value {
    assert_eq!(answer.status, status, "{}", answer.body);
    assert_eq!(answer.header("content-type"), Some("application/json"));
    let error = answer.json()["error"].clone();
    assert_eq!(error["status"].as_u64(), Some(u64::from(status)));
    assert_eq!(error["reason"].as_str(), Some(reason), "{error}");
    assert_eq!(error["field"].as_str(), field, "{error}");
    assert!(!error["message"].as_str().unwrap().is_empty());
    error
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_requests_get_their_status_and_a_json_error_naming_the_key() {
    let at = http_addr(server());
    let cases: [(&str, u16, &str, Option<&str>); 11] = [
        (
            "map=atlantis&start=2,3,0&goal=20,16,0",
            404,
            "map_not_found",
            Some("map"),
        ),
        (
            "map=warehouse&start=NaN,3,0&goal=20,16,0",
            400,
            "invalid_request",
            Some("start"),
        ),
        (
            "map=warehouse&start=2,3,1e9&goal=20,16,0",
            400,
            "invalid_request",
            Some("start"),
        ),
        (
            "map=warehouse&start=2,3&goal=20,16,0",
            400,
            "invalid_request",
            Some("start"),
        ),
        (
            "map=warehouse&start=2,3,0",
            400,
            "invalid_request",
            Some("goal"),
        ),
        (
            "map=warehouse&start=0.1,0.1,0&goal=20,16,0",
            422,
            "start_occupied",
            Some("start"),
        ),
        (
            "map=warehouse&start=2,3,0&goal=90,16,0",
            400,
            "goal_outside_map",
            Some("goal"),
        ),
        (
            "map=warehouse&start=2,3,0&goal=20,16,0&budget_ms=0",
            400,
            "invalid_request",
            Some("budget_ms"),
        ),
        (
            "map=warehouse&start=2,3,0&goal=20,16,0&vehicle=nope",
            404,
            "vehicle_not_found",
            Some("vehicle"),
        ),
        (
            "map=warehouse&start=2,3,0&goal=20,16,0&strat=1",
            400,
            "invalid_request",
            Some("strat"),
        ),
        (
            "map=warehouse&start=2,3,0&goal=20,16,0&deadline_ms=1",
            504,
            "deadline_exceeded",
            Some("deadline_ms"),
        ),
    ];
    for (query, status, reason, field) in cases {
        let answer = http(at, "GET", &format!("/api/plan?{query}"), None).await;
        assert_error(&answer, status, reason, field);
    }
    // The same request over gRPC is refused for the same reason.
    let mut client = planner(server().addr).await;
    let nan = proto::PlanRequest {
        start: Some(pose(f64::NAN, 3.0, 0.0)),
        ..warehouse_request()
    };
    let e = client.plan(nan).await.unwrap_err();
    assert_eq!(reason(&e).as_deref(), Some("invalid_request"));

    let long = format!("/api/plan?map={}", "w".repeat(5000));
    assert_error(
        &http(at, "GET", &long, None).await,
        414,
        "query_too_long",
        Some("query"),
    );
    let huge = vec![b' '; 100_000];
    let answer = http(at, "POST", "/api/plan", Some(&huge)).await;
    assert_error(&answer, 413, "body_too_large", Some("body"));
    let answer = http(at, "POST", "/api/plan", Some(b"{not json")).await;
    assert_error(&answer, 400, "invalid_request", Some("body"));
    let answer = http(at, "GET", "/api/map?map=atlantis", None).await;
    assert_error(&answer, 404, "map_not_found", Some("map"));
    assert_error(
        &http(at, "GET", "/nowhere", None).await,
        404,
        "not_found",
        Some("path"),
    );
    // The server is still there after all of that.
    assert_eq!(http(at, "GET", "/api/maps", None).await.status, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_catalogue_and_a_map_picture_describe_the_served_maps() {
    let at = http_addr(server());
    let catalogue = http(at, "GET", "/api/maps", None).await.json();
    let ids: Vec<&str> = catalogue["maps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["id"].as_str().unwrap())
        .collect();
    for id in ["corridor", "warehouse", "yard", "trap"] {
        assert!(ids.contains(&id), "{ids:?}");
    }
    let vehicles = catalogue["vehicles"].as_array().unwrap();
    assert!(vehicles.iter().any(|v| v["id"] == "default"));
    let map = http(at, "GET", "/api/map?map=yard", None).await;
    assert_eq!(map.status, 200, "{}", map.body);
    let map = map.json();
    assert_eq!(map["map"]["id"], "yard");
    assert_eq!(map["frame"]["x_max"].as_f64(), Some(30.0));
    assert!(map["svg"].as_str().unwrap().starts_with("<svg"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn viewer_plans_wait_in_the_same_pool_and_are_refused_when_it_is_full() {
    let mut config = config();
    config.http_addr = Some(SocketAddr::from(([127, 0, 0, 1], 0)));
    config.workers = 1;
    config.queue = 0;
    let server = TestServer::start(config);
    // A long gRPC plan holds the one worker.
    let mut client = planner(server.addr).await;
    let long = tokio::spawn(async move { client.plan(long_request(Duration::from_secs(3))).await });
    assert!(wait_until(Duration::from_secs(2), || server
        .state
        .pool
        .busy()
        == 1));
    let at = http_addr(&server);
    let answer = http(at, "GET", &format!("/api/plan{}", &README_LINK[1..]), None).await;
    assert_error(&answer, 429, "overloaded", None);
    server.state.in_flight.cancel_all();
    let _ = long.await;
    assert!(wait_until(Duration::from_secs(2), || server
        .state
        .pool
        .busy()
        == 0));
    let answer = http(at, "GET", &format!("/api/plan{}", &README_LINK[1..]), None).await;
    assert_eq!(answer.status, 200, "{}", answer.body);
}
