//! The viewer's plan request: the page's query string
//! (`map=warehouse&start=2,3,1.5708&goal=20,16,0`), or the same keys in a JSON object, read
//! into the gRPC `PlanRequest` that the service then validates and plans like any other.
//!
//! This file checks only the syntax (a pose is three numbers, a model one of three names);
//! judging the values is the service's, so NaN, an out-of-range yaw or an unknown map get the
//! same answer as over gRPC. Errors name the key the page sent: [`query_field`] turns the
//! service's message field names (`map_id`, `time_budget`) into the keys (`map`,
//! `budget_ms`).

use super::super::proto;
use super::super::status::FieldViolation;
use std::time::Duration;

/// The longest query string or JSON body the viewer reads (bytes): a plan request is a few
/// short keys, so anything longer is refused before it is parsed.
pub(crate) const MAX_QUERY_BYTES: usize = 4096;

/// The sample period (s) of the profiles the viewer plots: the library's default.
pub const VIEWER_SAMPLE_PERIOD: f64 = 0.02;

/// The request id the viewer's plans carry in logs.
const REQUEST_ID: &str = "viewer";

/// The keys a viewer plan request may have, each once.
const KEYS: [&str; 9] = [
    "map",
    "start",
    "goal",
    "vehicle",
    "model",
    "mode",
    "budget_ms",
    "deadline_ms",
    "safety_margin",
];

/// A plan request from the viewer: the gRPC message, and the deadline the caller set.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ViewerRequest {
    /// The request, as a gRPC client would send it.
    pub(crate) message: proto::PlanRequest,
    /// The caller's deadline from `deadline_ms`, like a gRPC call's `grpc-timeout`.
    pub(crate) deadline: Option<Duration>,
}

/// The key of a viewer request that a service field violation is about.
pub(crate) fn query_field(field: &str) -> String {
    let head = field.split(['.', '[']).next().unwrap_or(field);
    match head {
        "map_id" | "map_version" => "map",
        "goal_tolerance" => "goal",
        "time_budget" => "budget_ms",
        "start" | "goal" | "vehicle" | "model" | "mode" | "safety_margin" => head,
        _ => return field.to_string(),
    }
    .to_string()
}

/// The key-value pairs of a URL query string (`+` is a space, `%XX` a byte; the text must be
/// UTF-8).
pub(crate) fn pairs_from_query(query: &str) -> Result<Vec<(String, String)>, FieldViolation> {
    if query.len() > MAX_QUERY_BYTES {
        return Err(too_long(query.len()));
    }
    query
        .split('&')
        .filter(|part| !part.is_empty())
        .map(|part| {
            let (key, value) = part.split_once('=').unwrap_or((part, ""));
            let key = percent_decode(key).ok_or_else(|| {
                FieldViolation::new("query", "is not valid percent-encoded UTF-8")
            })?;
            let value = percent_decode(value).ok_or_else(|| {
                FieldViolation::new(key.clone(), "is not valid percent-encoded UTF-8")
            })?;
            Ok((key, value))
        })
        .collect()
}

/// The key-value pairs of a JSON object whose values are strings or numbers (the body's size
/// is bounded where it is read).
pub(crate) fn pairs_from_json(body: &[u8]) -> Result<Vec<(String, String)>, FieldViolation> {
    let value: serde_json::Value = serde_json::from_slice(body)
        .map_err(|e| FieldViolation::new("body", format!("is not JSON: {e}")))?;
    let serde_json::Value::Object(object) = value else {
        return Err(FieldViolation::new(
            "body",
            "must be a JSON object of the query's keys",
        ));
    };
    object
        .into_iter()
        .map(|(key, value)| match value {
            serde_json::Value::String(s) => Ok((key, s)),
            serde_json::Value::Number(n) => Ok((key, n.to_string())),
            _ => Err(FieldViolation::new(key, "must be a string or a number")),
        })
        .collect()
}

fn too_long(bytes: usize) -> FieldViolation {
    FieldViolation::new(
        "query",
        format!("is {bytes} bytes; a viewer request is at most {MAX_QUERY_BYTES}"),
    )
}

/// `%XX` escapes and `+` decoded; `None` for a bad escape or bytes that are not UTF-8.
fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'+' => out.push(b' '),
            b'%' => {
                let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
                out.push(u8::from_str_radix(hex, 16).ok()?);
                i += 2;
            }
            b => out.push(b),
        }
        i += 1;
    }
    String::from_utf8(out).ok()
}

/// The plan request the pairs describe, or every key that is missing, unknown, repeated or
/// malformed.
pub(crate) fn plan_request(
    pairs: &[(String, String)],
) -> Result<ViewerRequest, Vec<FieldViolation>> {
    let mut errors = key_errors(pairs);
    let get = |key: &str| pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.trim());
    let mut message = proto::PlanRequest {
        request_id: REQUEST_ID.into(),
        profile_sample_period: Some(VIEWER_SAMPLE_PERIOD),
        omit_poses: true,
        ..Default::default()
    };
    match get("map") {
        Some(id) => message.map_id = id.to_string(),
        None => errors.push(FieldViolation::new(
            "map",
            "is required (a map id, see /api/maps)",
        )),
    }
    read_ends(&get, &mut message, &mut errors);
    if let Some(id) = get("vehicle") {
        message.vehicle = Some(proto::VehicleSelector {
            vehicle: Some(proto::vehicle_selector::Vehicle::VehicleId(id.to_string())),
        });
    }
    read_choices(&get, &mut message, &mut errors);
    let deadline = read_numbers(&get, &mut message, &mut errors);
    if errors.is_empty() {
        Ok(ViewerRequest { message, deadline })
    } else {
        Err(errors)
    }
}

/// The pairs' unknown and repeated keys.
fn key_errors(pairs: &[(String, String)]) -> Vec<FieldViolation> {
    let mut errors = Vec::new();
    for (k, (key, _)) in pairs.iter().enumerate() {
        if !KEYS.contains(&key.as_str()) {
            errors.push(FieldViolation::new(
                key.clone(),
                format!("is not a viewer key (they are {})", KEYS.join(", ")),
            ));
        } else if pairs[..k].iter().any(|(earlier, _)| earlier == key) {
            errors.push(FieldViolation::new(key.clone(), "is given more than once"));
        }
    }
    errors
}

/// `start` and `goal` (both required) into `message`.
fn read_ends<'a>(
    get: &impl Fn(&str) -> Option<&'a str>,
    message: &mut proto::PlanRequest,
    errors: &mut Vec<FieldViolation>,
) {
    for key in ["start", "goal"] {
        match get(key).map(|text| pose(text, key == "goal")) {
            Some(Ok((p, _))) if key == "start" => message.start = Some(p),
            Some(Ok((p, any_yaw))) => {
                message.goal = Some(p);
                if any_yaw {
                    message.goal_tolerance = Some(proto::GoalTolerance {
                        any_yaw: true,
                        ..Default::default()
                    });
                }
            }
            Some(Err(e)) => errors.push(FieldViolation::new(key, e)),
            None => errors.push(FieldViolation::new(
                key,
                "is required (x,y,yaw in m, m, rad)",
            )),
        }
    }
}

/// `model` and `mode`, by name, into `message`.
fn read_choices<'a>(
    get: &impl Fn(&str) -> Option<&'a str>,
    message: &mut proto::PlanRequest,
    errors: &mut Vec<FieldViolation>,
) {
    let choices = [
        ("model", ["fitted", "physics", "ideal"]),
        ("mode", ["tracked", "forward", "reverse"]),
    ];
    for (key, names) in choices {
        let Some(text) = get(key) else { continue };
        match names.iter().position(|n| *n == text) {
            // The enums number their values from 1 in the order named.
            Some(i) if key == "model" => message.model = i as i32 + 1,
            Some(i) => message.mode = i as i32 + 1,
            None => errors.push(FieldViolation::new(
                key,
                format!("must be one of {}, got `{text}`", names.join(", ")),
            )),
        }
    }
}

/// `budget_ms` and `safety_margin` into `message`; gives the deadline `deadline_ms` sets.
fn read_numbers<'a>(
    get: &impl Fn(&str) -> Option<&'a str>,
    message: &mut proto::PlanRequest,
    errors: &mut Vec<FieldViolation>,
) -> Option<Duration> {
    let mut whole_ms = |key: &str| -> Option<Duration> {
        let text = get(key)?;
        match text.parse::<u64>() {
            Ok(ms) => Some(Duration::from_millis(ms)),
            Err(_) => {
                errors.push(FieldViolation::new(
                    key,
                    format!("must be a whole number of milliseconds, got `{text}`"),
                ));
                None
            }
        }
    };
    message.time_budget = whole_ms("budget_ms").map(|d| prost_types::Duration {
        seconds: d.as_secs() as i64,
        nanos: d.subsec_nanos() as i32,
    });
    let deadline = whole_ms("deadline_ms");
    if let Some(text) = get("safety_margin") {
        match text.parse::<f64>() {
            Ok(m) => message.safety_margin = m,
            Err(_) => errors.push(FieldViolation::new(
                "safety_margin",
                format!("must be a number of metres, got `{text}`"),
            )),
        }
    }
    if deadline.is_some_and(|d| d.is_zero()) {
        errors.push(FieldViolation::new("deadline_ms", "must be at least 1 ms"));
    }
    deadline
}

/// A pose `x,y,yaw` (m, m, rad); for a goal, `x,y,any` accepts any heading (the flag).
fn pose(text: &str, goal: bool) -> Result<(proto::Pose2D, bool), String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let form = if goal {
        "x,y,yaw or x,y,any"
    } else {
        "x,y,yaw"
    };
    let [x, y, yaw] = parts[..] else {
        return Err(format!("must be {form} (m, m, rad), got `{text}`"));
    };
    let number = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| format!("must be {form} (m, m, rad); `{s}` is not a number"))
    };
    let any = goal && yaw == "any";
    let yaw = if any { 0.0 } else { number(yaw)? };
    Ok((
        proto::Pose2D {
            x: number(x)?,
            y: number(y)?,
            yaw,
        },
        any,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(query: &str) -> Result<ViewerRequest, Vec<FieldViolation>> {
        plan_request(&pairs_from_query(query).map_err(|v| vec![v])?)
    }

    #[test]
    fn a_link_is_the_request_it_spells() {
        let r = parse("map=warehouse&start=2,3,1.25&goal=20%2C16%2C0&model=ideal&budget_ms=500")
            .unwrap();
        let m = r.message;
        assert_eq!(m.map_id, "warehouse");
        assert_eq!(
            m.start,
            Some(proto::Pose2D {
                x: 2.0,
                y: 3.0,
                yaw: 1.25
            })
        );
        assert_eq!(
            m.goal,
            Some(proto::Pose2D {
                x: 20.0,
                y: 16.0,
                yaw: 0.0
            })
        );
        assert_eq!(m.model, proto::ModelKind::Ideal as i32);
        assert_eq!(m.time_budget.map(|d| d.nanos), Some(500_000_000));
        assert_eq!(m.profile_sample_period, Some(VIEWER_SAMPLE_PERIOD));
        assert_eq!(r.deadline, None);
    }

    #[test]
    fn every_bad_key_is_named() {
        let fields = |q: &str| -> Vec<String> {
            parse(q).unwrap_err().into_iter().map(|v| v.field).collect()
        };
        assert_eq!(fields("start=1,2&goal=3,4,x"), ["map", "start", "goal"]);
        assert_eq!(
            fields("map=a&map=b&start=0,0,0&goal=1,1,0&strat=1"),
            ["map", "strat"]
        );
        assert_eq!(
            fields("map=a&start=0,0,0&goal=1,1,any&mode=sideways"),
            ["mode"]
        );
        assert_eq!(
            fields("map=a&start=0,0,0&goal=1,1,0&budget_ms=-1"),
            ["budget_ms"]
        );
        assert_eq!(fields("map=%ZZ"), ["map"]);
        assert!(parse(&"a".repeat(MAX_QUERY_BYTES + 1)).is_err());
    }

    #[test]
    fn nan_is_left_to_the_service_to_refuse() {
        let r = parse("map=a&start=NaN,0,0&goal=1,1,any").unwrap();
        assert!(r.message.start.unwrap().x.is_nan());
        assert!(r.message.goal_tolerance.unwrap().any_yaw);
    }

    #[test]
    fn service_fields_become_keys() {
        assert_eq!(query_field("map_id"), "map");
        assert_eq!(query_field("start.x"), "start");
        assert_eq!(query_field("time_budget"), "budget_ms");
        assert_eq!(query_field("vehicle.id"), "vehicle");
        assert_eq!(
            query_field("profile_sample_period"),
            "profile_sample_period"
        );
    }

    #[test]
    fn json_bodies_give_the_same_pairs() {
        let mut pairs = pairs_from_json(br#"{"map": "w", "budget_ms": 200}"#).unwrap();
        pairs.sort();
        assert_eq!(
            pairs,
            [
                ("budget_ms".into(), "200".into()),
                ("map".into(), "w".into())
            ]
        );
        assert_eq!(pairs_from_json(b"[1]").unwrap_err().field, "body");
        assert_eq!(
            pairs_from_json(br#"{"map": [1]}"#).unwrap_err().field,
            "map"
        );
    }
}
