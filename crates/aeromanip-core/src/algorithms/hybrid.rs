//! Hybrid dynamics: some coordinates have prescribed accelerations (an arm following its
//! trajectory), the others are free (the floating base); solve for both the free
//! accelerations and the forces the prescribed coordinates need.
//!
//! With F the free and P the prescribed coordinates, `M q̈ + h = τ` splits into
//! `M_FF q̈_F = τ_F − (h + M_·P q̈_P)_F` and `τ_P = (h + M_·P q̈_P)_P + M_PF q̈_F`. One RNEA
//! (with `q̈_F = 0`) gives `h + M_·P q̈_P`; CRBA gives M; a Cholesky factorisation of the
//! small free block does the rest.
#![allow(non_snake_case)]

use super::{crba, rnea};
use crate::data::Data;
use crate::model::Model;

/// Solves hybrid dynamics at `(q, v)`. `prescribed[k]` marks coordinate k of `v` as
/// prescribed with acceleration `accel[k]`; the free ones take their force `tau[k]`.
/// Writes `data.ddq` (every acceleration) and `data.tau` (every force: the given ones on
/// free coordinates, the required ones on prescribed ones). `None` if `M_FF` is singular.
pub fn hybrid_dynamics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
) -> Option<()> {
    let nv = model.nv;
    data.free_index.clear();
    for k in 0..nv {
        let value = if prescribed[k] { accel[k] } else { 0.0 };
        data.scratch_accel[k] = value;
        if !prescribed[k] {
            data.free_index.push(k);
        }
    }
    let a0 = std::mem::replace(&mut data.scratch_accel, nalgebra::DVector::zeros(0));
    rnea(model, data, q, v, a0.as_slice());
    data.scratch_vector.copy_from(&data.tau);
    crba(model, data, q);
    let nf = data.free_index.len();
    // Free block of M, then in-place Cholesky (lower triangle).
    for (r, &i) in data.free_index.iter().enumerate() {
        for (c, &j) in data.free_index.iter().enumerate() {
            data.scratch_matrix[(r, c)] = data.M[(i, j)];
        }
    }
    let factored = cholesky_in_place(&mut data.scratch_matrix, nf);
    let mut ddq = std::mem::replace(&mut data.ddq, nalgebra::DVector::zeros(0));
    if factored {
        for (r, &i) in data.free_index.iter().enumerate() {
            ddq[r] = tau[i] - data.scratch_vector[i];
        }
        cholesky_solve_in_place(&data.scratch_matrix, nf, ddq.as_mut_slice());
        // Scatter: free solutions sit in ddq[..nf]; walk backwards so nothing is overwritten
        // before it is read (free indices are increasing, free_index[r] ≥ r).
        for r in (0..nf).rev() {
            let i = data.free_index[r];
            ddq[i] = ddq[r];
        }
        for k in 0..nv {
            if prescribed[k] {
                ddq[k] = accel[k];
            }
        }
        for k in 0..nv {
            let coupling: f64 = data.free_index.iter().map(|&j| data.M[(k, j)] * ddq[j]).sum();
            data.tau[k] = if prescribed[k] { data.scratch_vector[k] + coupling } else { tau[k] };
        }
    }
    data.ddq = ddq;
    data.scratch_accel = a0;
    factored.then_some(())
}

/// Cholesky factorisation `A = L Lᵀ` of the leading n×n block, L written into the lower
/// triangle. Returns false when A is not positive definite.
fn cholesky_in_place(A: &mut nalgebra::DMatrix<f64>, n: usize) -> bool {
    for j in 0..n {
        let mut d = A[(j, j)];
        for k in 0..j {
            d -= A[(j, k)] * A[(j, k)];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        A[(j, j)] = d;
        for i in j + 1..n {
            let mut s = A[(i, j)];
            for k in 0..j {
                s -= A[(i, k)] * A[(j, k)];
            }
            A[(i, j)] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place with the factor of `cholesky_in_place`.
fn cholesky_solve_in_place(L: &nalgebra::DMatrix<f64>, n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= L[(i, k)] * b[k];
        }
        b[i] = s / L[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= L[(k, i)] * b[k];
        }
        b[i] = s / L[(i, i)];
    }
}
