//! Hybrid A* over turning-model arcs.

pub mod analytic;
