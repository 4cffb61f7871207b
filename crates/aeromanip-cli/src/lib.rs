//! The CLI's library half: MCAP logs with Foxglove schemas and SVG plots, shared with
//! the Python package so both write the same files.

pub mod atomic;
pub mod mcap_info;
pub mod mcap_log;
pub mod plot;
