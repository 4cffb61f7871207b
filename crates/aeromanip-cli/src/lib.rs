pub mod mcap_log;
pub mod plot;
