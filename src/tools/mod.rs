//! Benchmark and test tooling, not part of the planning API: it may change in any release.
//!
//! The planner, profiler and service never use these; the `trackplan bench` command, the
//! `make_maps` binary, the tests and the benchmarks do. The crate root re-exports none of it.
//!
//! - [`lower_bound`]: the any-angle 2D reference length (Lazy Theta* for a disc) that the
//!   benchmark compares plan lengths against.
//! - [`generate`]: the maps the project ships in `maps/`, built deterministically.
//! - [`pairs`]: Nav2 benchmark start/goal pair files (JSON).
//! - [`scenario`]: MovingAI `.scen` scenario lists.
//! - [`ompl_log`]: OMPL's benchmark log format, for `ompl_benchmark_statistics` and Planner
//!   Arena.
//! - [`rng`]: [`SplitMix64`](rng::SplitMix64), a small seeded generator.

pub mod generate;
pub mod lower_bound;
pub mod ompl_log;
pub mod pairs;
pub mod rng;
pub mod scenario;
