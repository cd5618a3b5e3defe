//! Plans in other systems' formats (feature `vda5050`): a VDA 5050 2.1 order
//! ([`vda5050`]), whose edges carry the segments as NURBS curves ([`nurbs`]).

pub mod nurbs;
pub mod vda5050;

pub use vda5050::{to_vda5050_json, to_vda5050_order, Order, OrderOptions};

use thiserror::Error;

/// Why a plan could not be exported.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExportError {
    /// The plan has neither segments nor poses, so there is no node to write.
    #[error("the plan has no pose to export")]
    NoPose,
    /// A pose of the plan is NaN or infinite.
    #[error("the plan has a pose that is not finite")]
    NonFinitePose,
    /// A segment has no curve form.
    #[error("segment {index}: {source}")]
    Segment {
        /// Index of the segment in the plan.
        index: usize,
        /// What went wrong.
        source: nurbs::NurbsError,
    },
    /// An export option is out of range.
    #[error("export option `{field}` = {value} {reason}")]
    Option {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// The JSON encoder failed.
    #[error("cannot encode JSON: {0}")]
    Json(String),
}

/// `time` as ISO 8601 in UTC with milliseconds, `YYYY-MM-DDTHH:MM:SS.mmmZ`; times before
/// 1970 are written as 1970-01-01T00:00:00.000Z.
pub fn utc_timestamp(time: std::time::SystemTime) -> String {
    let since = time
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let secs = since.as_secs();
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    let (year, month, day) = civil_from_days(days);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{:03}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60,
        since.subsec_millis()
    )
}

/// The proleptic Gregorian date of `days` since 1970-01-01 (H. Hinnant's `civil_from_days`:
/// eras of 400 years, years starting on 1 March so the leap day comes last).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, UNIX_EPOCH};

    #[test]
    fn timestamps_match_known_dates() {
        let at = |s: u64, ms: u64| utc_timestamp(UNIX_EPOCH + Duration::from_millis(s * 1000 + ms));
        assert_eq!(at(0, 0), "1970-01-01T00:00:00.000Z");
        // 2000-02-29 is a leap day (a year divisible by 400); 951782400 s after the epoch.
        assert_eq!(at(951_782_400, 0), "2000-02-29T00:00:00.000Z");
        // The schema's example instant, 1991-03-11T11:40:03.12Z.
        assert_eq!(at(668_691_603, 120), "1991-03-11T11:40:03.120Z");
    }
}
