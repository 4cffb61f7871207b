//! Step-rate benchmarks of the dynamics (issue 6): one ABA / CRBA / RNEA call on the
//! S1000 + 3-DOF arm, and one RK4 step of free forward dynamics (4 × ABA + integrate,
//! the problem the MuJoCo and Pinocchio anchors solve) for the UAV alone, with the 1-DOF
//! arm and with the 3-DOF arm.
//!
//! Every optimised path has its pre-optimisation twin under `baseline/…` (the old code,
//! kept in `benches/baseline/`), timed in the same run:
//! `cargo bench --bench dynamics -- 'aba_arm3'` runs `dynamics/aba_arm3` and
//! `baseline/aba_arm3` back to back.

mod baseline;
mod common;

use aeromanip_core::algorithms::{aba, crba, hybrid_dynamics, rnea};
use aeromanip_core::data::Data;
use aeromanip_core::integrator::{FreeDynamics, Rk4, State};
use common::{hover_forces, moving_state, s1000, Arm};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn dynamics(c: &mut Criterion) {
    let model = s1000(Arm::ThreeDof);
    let (q, v) = moving_state(&model);
    let tau = hover_forces(&model);
    let a: Vec<f64> = (0..model.nv()).map(|k| 0.1 * (k as f64 + 1.0)).collect();
    let prescribed: Vec<bool> = (0..model.nv()).map(|k| k >= 6).collect();
    let mut data = Data::new(&model);
    let mut scratch = baseline::HybridScratch::new(&model);

    // The A/B pairs compute the same thing: check it once before timing.
    {
        let mut d2 = Data::new(&model);
        let close = |a: &nalgebra::DVector<f64>, b: &nalgebra::DVector<f64>| {
            (a - b).amax() < 1e-10 * (1.0 + b.amax())
        };
        let new = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
        assert!(
            close(&new, baseline::aba(&model, &mut d2, &q, &v, &tau).unwrap()),
            "aba"
        );
        let new = rnea(&model, &mut data, &q, &v, &a).clone();
        assert!(
            close(&new, baseline::rnea(&model, &mut d2, &q, &v, &a)),
            "rnea"
        );
        let new = crba(&model, &mut data, &q).clone();
        assert!(
            (&new - baseline::crba(&model, &mut d2, &q)).amax() < 1e-12,
            "crba"
        );
        hybrid_dynamics(&model, &mut data, &q, &v, &tau, &a, &prescribed).unwrap();
        baseline::hybrid_dynamics(&model, &mut d2, &mut scratch, &q, &v, &tau, &a, &prescribed)
            .unwrap();
        assert!(
            close(&data.ddq, &d2.ddq) && close(&data.tau, &d2.tau),
            "hybrid_dynamics"
        );
    }

    let mut g = c.benchmark_group("dynamics");
    g.bench_function("aba_arm3", |b| {
        b.iter(|| {
            black_box(
                aba(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&v),
                    black_box(&tau),
                )
                .is_some(),
            )
        })
    });
    g.bench_function("crba_arm3", |b| {
        b.iter(|| black_box(crba(&model, &mut data, black_box(&q))[(0, 0)]))
    });
    g.bench_function("rnea_arm3", |b| {
        b.iter(|| {
            black_box(
                rnea(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&v),
                    black_box(&a),
                )[0],
            )
        })
    });
    g.bench_function("hybrid_arm3", |b| {
        b.iter(|| {
            black_box(hybrid_dynamics(
                &model,
                &mut data,
                black_box(&q),
                black_box(&v),
                black_box(&tau),
                black_box(&a),
                &prescribed,
            ))
        })
    });
    g.finish();

    let mut g = c.benchmark_group("baseline");
    g.bench_function("aba_arm3", |b| {
        b.iter(|| {
            black_box(
                baseline::aba(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&v),
                    black_box(&tau),
                )
                .is_some(),
            )
        })
    });
    g.bench_function("crba_arm3", |b| {
        b.iter(|| black_box(baseline::crba(&model, &mut data, black_box(&q))[(0, 0)]))
    });
    g.bench_function("rnea_arm3", |b| {
        b.iter(|| {
            black_box(
                baseline::rnea(
                    &model,
                    &mut data,
                    black_box(&q),
                    black_box(&v),
                    black_box(&a),
                )[0],
            )
        })
    });
    g.bench_function("hybrid_arm3", |b| {
        b.iter(|| {
            let (q, v, tau, a) = (black_box(&q), black_box(&v), black_box(&tau), black_box(&a));
            black_box(baseline::hybrid_dynamics(
                &model,
                &mut data,
                &mut scratch,
                q,
                v,
                tau,
                a,
                &prescribed,
            ))
        })
    });
    g.finish();
}

/// One RK4 step of 1 ms from the same state each time (the copy back is a few ns).
fn rk4_steps(c: &mut Criterion) {
    const DT: f64 = 1e-3;
    for (name, arm) in [
        ("fd_rk4_uav", Arm::None),
        ("fd_rk4_arm1", Arm::OneDof),
        ("fd_rk4_arm3", Arm::ThreeDof),
    ] {
        let model = s1000(arm);
        let (q, v) = moving_state(&model);
        let tau = hover_forces(&model);
        let mut state = State {
            q: q.clone(),
            v: v.clone(),
            x: vec![],
        };
        let reset = |s: &mut State| {
            s.q.copy_from_slice(&q);
            s.v.copy_from_slice(&v);
        };

        let mut sys = FreeDynamics::new(&model);
        sys.tau.copy_from_slice(&tau);
        let mut rk = Rk4::new(&model, 0);
        c.benchmark_group("step").bench_function(name, |b| {
            b.iter(|| {
                reset(&mut state);
                rk.step(&model, &mut sys, 0.0, black_box(DT), &mut state)
                    .unwrap();
                black_box(state.q[0])
            })
        });

        let space = baseline::OldSpace(&model);
        let mut sys = baseline::OldFreeDynamics {
            model: &model,
            data: Data::new(&model),
            tau: tau.clone(),
        };
        let mut rk = baseline::OldRk4::new(&space, 0);
        c.benchmark_group("baseline").bench_function(name, |b| {
            b.iter(|| {
                reset(&mut state);
                rk.step(&space, &mut sys, 0.0, black_box(DT), &mut state)
                    .unwrap();
                black_box(state.q[0])
            })
        });
    }
}

criterion_group!(benches, dynamics, rk4_steps);
criterion_main!(benches);
