//! The airframe's aerodynamic drag in a steady wind, as the UAV plants evaluate it at
//! every RK4 stage (it depends on the stage's velocity, so it cannot be held over a step
//! as a disturbance's wrench is).
#![allow(non_snake_case)]

use crate::vehicle::AirframeDrag;
use nalgebra::{Matrix3, Vector3};

/// A vehicle's [`AirframeDrag`] in the scenario's wind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// The coefficients (the vehicle file's `[drag]`).
    pub airframe: AirframeDrag,
    /// The air's velocity, world axes (m/s): the scenario's `wind.velocity_m_s`.
    pub wind_W: Vector3<f64>,
}

impl Drag {
    /// `airframe` in `wind_W`, or `None` for an airframe without drag (then there is
    /// nothing to evaluate: a run without drag is unchanged bit for bit).
    pub fn of(airframe: &AirframeDrag, wind_W: Vector3<f64>) -> Option<Self> {
        (!airframe.is_none()).then_some(Drag {
            airframe: *airframe,
            wind_W,
        })
    }

    /// The force (N, body axes) on an airframe at attitude `R_WB` whose frame's origin
    /// moves at `v_B` (body axes): against its airspeed `v_B − R_WBᵀ wind`.
    #[inline]
    pub fn force_B(&self, R_WB: &Matrix3<f64>, v_B: &Vector3<f64>) -> Vector3<f64> {
        self.airframe.force(&(v_B - R_WB.tr_mul(&self.wind_W)))
    }

    /// The force (N, world axes) in the paper's small-angle equations, where body and
    /// world axes are taken as one: against `v_W − wind`.
    #[inline]
    pub fn force_small_angle_W(&self, v_W: &Vector3<f64>) -> Vector3<f64> {
        self.airframe.force(&(v_W - self.wind_W))
    }
}
