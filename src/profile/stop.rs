//! When timing must stop: a deadline and a cancel flag, checked between runs and every few
//! hundred samples, so timing a path never outlives the request it serves.

use super::ProfileError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Samples computed between two checks of a [`Stop`].
pub(crate) const CHECK_EVERY: usize = 256;

/// A deadline and a cancel flag; the default never stops.
#[derive(Debug, Clone, Default)]
pub struct Stop {
    /// Timing fails with [`ProfileError::DeadlineReached`] after this instant.
    pub deadline: Option<Instant>,
    /// Timing fails with [`ProfileError::Cancelled`] once this is set.
    pub cancel: Option<Arc<AtomicBool>>,
}

impl Stop {
    /// Stops at `deadline` or when `cancel` is set.
    pub fn new(deadline: Option<Instant>, cancel: Option<Arc<AtomicBool>>) -> Self {
        Self { deadline, cancel }
    }

    /// `Err` once the flag is set or the deadline has passed; `stage` names what was running.
    pub fn check(&self, stage: &'static str) -> Result<(), ProfileError> {
        if self
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            return Err(ProfileError::Cancelled { stage });
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(ProfileError::DeadlineReached { stage });
        }
        Ok(())
    }
}
