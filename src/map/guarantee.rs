//! What a clearance query guarantees, in its type: the checks prove "free" only from a
//! [`LowerBound`]; an [`Exact`] distance is for reports; an [`Estimate`] prices paths.

use serde::Serialize;

/// A clearance (m) the true one is at least: enough to prove a footprint or point free when
/// positive.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default, Serialize)]
pub struct LowerBound(pub f64);

/// A clearance (m) equal to the true one up to round-off (or to the query's cap).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default, Serialize)]
pub struct Exact(pub f64);

/// A clearance (m) near the true one but neither bound: for costs, never for proofs.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default, Serialize)]
pub struct Estimate(pub f64);

impl LowerBound {
    /// The value (m).
    pub fn metres(self) -> f64 {
        self.0
    }
}

impl Exact {
    /// The value (m).
    pub fn metres(self) -> f64 {
        self.0
    }
}

impl Estimate {
    /// The value (m).
    pub fn metres(self) -> f64 {
        self.0
    }
}
