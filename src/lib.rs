//! Umbrella package of the workspace: its `tests/` and `benches/` exercise the crates together.
pub use aeromanip_core as core;
