//! Hybrid A* over turning-model arcs.
