//! Deadlines: the `grpc-timeout` header and the search budget it leaves.
//!
//! tonic reports a client's expired deadline as CANCELLED and does not stop the handler, so
//! the server reads the header itself: the planner gets the time that remains minus a
//! margin for the answer to travel, and a backstop answers DEADLINE_EXCEEDED just before the
//! deadline if the worker has not.

use std::time::{Duration, Instant};

/// The `grpc-timeout` value (`1` to `8` digits and a unit `H M S m u n`), per the gRPC HTTP/2
/// protocol; `None` when malformed.
pub(crate) fn parse_grpc_timeout(value: &str) -> Option<Duration> {
    let value = value.trim();
    if value.len() < 2 || value.len() > 9 || !value.is_ascii() {
        return None;
    }
    let (digits, unit) = value.split_at(value.len() - 1);
    if !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: u64 = digits.parse().ok()?;
    Some(match unit {
        "H" => Duration::from_secs(n.checked_mul(3600)?),
        "M" => Duration::from_secs(n.checked_mul(60)?),
        "S" => Duration::from_secs(n),
        "m" => Duration::from_millis(n),
        "u" => Duration::from_micros(n),
        "n" => Duration::from_nanos(n),
        _ => return None,
    })
}

/// When a call must be answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Deadline {
    /// The instant the client gives up.
    pub at: Instant,
    /// Kept back for the answer to travel.
    pub margin: Duration,
}

impl Deadline {
    /// A deadline `timeout` after `received`, keeping back `margin`.
    pub(crate) fn new(received: Instant, timeout: Duration, margin: Duration) -> Self {
        Self {
            at: received.checked_add(timeout).unwrap_or_else(far_future),
            margin,
        }
    }

    /// The search budget left at `now`, at most `requested`: what remains minus the margin
    /// and 5 % of what remains (post-processing after the search takes a little time too);
    /// `None` when nothing is left.
    pub(crate) fn budget(&self, now: Instant, requested: Duration) -> Option<Duration> {
        let left = self.at.checked_duration_since(now)?;
        let usable = left.checked_sub(self.margin + left / 20)?;
        (!usable.is_zero()).then(|| usable.min(requested))
    }

    /// When the server stops waiting for the worker and answers DEADLINE_EXCEEDED itself:
    /// half the margin before the deadline.
    pub(crate) fn backstop(&self) -> Instant {
        self.at.checked_sub(self.margin / 2).unwrap_or(self.at)
    }
}

fn far_future() -> Instant {
    Instant::now() + Duration::from_secs(86_400 * 365)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grpc_timeout_units_follow_the_protocol() {
        assert_eq!(parse_grpc_timeout("1H"), Some(Duration::from_secs(3600)));
        assert_eq!(parse_grpc_timeout("2M"), Some(Duration::from_secs(120)));
        assert_eq!(parse_grpc_timeout("3S"), Some(Duration::from_secs(3)));
        assert_eq!(parse_grpc_timeout("250m"), Some(Duration::from_millis(250)));
        assert_eq!(
            parse_grpc_timeout("99999999u"),
            Some(Duration::from_micros(99_999_999))
        );
        assert_eq!(parse_grpc_timeout("5n"), Some(Duration::from_nanos(5)));
        for bad in ["", "m", "10", "10x", "-5m", "123456789m", "1.5S", "１S"] {
            assert_eq!(parse_grpc_timeout(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn the_budget_keeps_the_margin_and_five_percent_back() {
        let t0 = Instant::now();
        let d = Deadline::new(t0, Duration::from_millis(100), Duration::from_millis(2));
        // 100 ms left: 100 - 2 - 5 = 93 ms.
        assert_eq!(
            d.budget(t0, Duration::from_secs(1)),
            Some(Duration::from_millis(93))
        );
        // A smaller request wins.
        assert_eq!(
            d.budget(t0, Duration::from_millis(10)),
            Some(Duration::from_millis(10))
        );
        // Nothing left past the deadline or inside the margin.
        assert_eq!(
            d.budget(t0 + Duration::from_millis(99), Duration::from_secs(1)),
            None
        );
        assert_eq!(
            d.budget(t0 + Duration::from_millis(200), Duration::from_secs(1)),
            None
        );
        assert_eq!(d.backstop(), t0 + Duration::from_millis(99));
    }
}
