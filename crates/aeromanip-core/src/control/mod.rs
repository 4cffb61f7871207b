//! Controllers: PID and the flight controller of the paper.
//!
//! Controllers are sampled at their own rate: call `update` once per sample period
//! (see [`SampleClock`]) and hold the output between samples; never evaluate them inside
//! integrator stages.

pub mod error;
pub mod flight;
pub mod pid;

pub use error::ControlError;
pub use flight::{FlightController, FlightControllerConfig, FlightSetpoint, FlightState};
pub use pid::{Pid, PidConfig, SampleClock, Saturation, DEFAULT_SAMPLE_PERIOD_S};
