//! Hybrid A* over turning-model arcs.

pub mod analytic;
pub mod lower_bound;
