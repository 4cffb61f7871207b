//! Step-rate benchmarks of the closed loop (issue 6): one step of the pick-and-place
//! scenario (controller every `control_every` steps, allocation, rotors, RK4 of the
//! coupled model with the arm prescribed, logging every 10 steps) per allocator; one step
//! of the decoupled model's UAV stage (stage B, stage A recorded before the timing) and
//! one whole decoupled step (stage A running alongside, as in a run); one whole 30 s run;
//! and 64 whole runs, serially and on every core. `pick_place_pinv_moving` walks the
//! first 5 s only, where the arm moves at every step (the coupled plant recomputes the
//! arm's terms only when its motion changes, so the whole run's figure is lower).
//!
//! The per-step benches walk through whole runs (a fresh simulation, built outside the
//! timing, replaces one that reached its end), so each figure is amortised over a run:
//! control samples, QP solves and log records in their real proportions.

use aeromanip_core::sim::{run_batch, Scenario, Simulation};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn scenario(overrides: &[(&str, toml::Value)]) -> Scenario {
    let o: Vec<(String, toml::Value)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    Scenario::builtin("pick-place")
        .unwrap()
        .with_overrides(&o)
        .unwrap()
}

fn pinv() -> (&'static str, toml::Value) {
    ("allocator", toml::Value::String("pseudo_inverse".into()))
}

fn qp() -> (&'static str, toml::Value) {
    (
        "allocator",
        toml::Value::Table(
            [("qp".to_string(), toml::Value::Table(Default::default()))]
                .into_iter()
                .collect(),
        ),
    )
}

/// A fresh run of `sc`, with the decoupled model's stage A recorded ahead when `ahead`.
fn fresh(sc: &Scenario, ahead: bool) -> Simulation {
    let mut sim = Simulation::new(sc).unwrap();
    if ahead {
        sim.record_ahead().unwrap();
    }
    sim
}

/// Times `iters` consecutive `Simulation::step` calls, starting a new run when one ends.
fn steps(sim: &mut Simulation, sc: &Scenario, ahead: bool, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        if sim.step_count() >= sim.total_steps() {
            *sim = fresh(sc, ahead);
        }
        let n = left.min(sim.total_steps() - sim.step_count());
        let start = Instant::now();
        for _ in 0..n {
            sim.step().unwrap();
        }
        total += start.elapsed();
        left -= n;
    }
    black_box(sim.state().q[0]);
    total
}

fn closed_loop_steps(c: &mut Criterion) {
    let decoupled = ("simulation.model", toml::Value::String("decoupled".into()));
    let cases = [
        ("pick_place_pinv", scenario(&[pinv()]), false),
        ("pick_place_qp", scenario(&[qp()]), false),
        (
            "pick_place_pinv_moving",
            scenario(&[pinv(), ("simulation.duration_s", toml::Value::Float(5.0))]),
            false,
        ),
        (
            "decoupled_stage_b",
            scenario(&[pinv(), decoupled.clone()]),
            true,
        ),
        ("decoupled", scenario(&[pinv(), decoupled]), false),
    ];
    let mut g = c.benchmark_group("step");
    for (name, sc, ahead) in &cases {
        // Built on first use, so that a filtered-out case costs nothing.
        let mut sim: Option<Simulation> = None;
        g.bench_function(*name, |b| {
            let sim = sim.get_or_insert_with(|| fresh(sc, *ahead));
            b.iter_custom(|iters| steps(sim, sc, *ahead, iters))
        });
    }
    g.finish();
}

/// One whole 30 s pick-and-place run, set-up included: the "≤ 0.1 s wall" target.
fn whole_run(c: &mut Criterion) {
    let sc = scenario(&[pinv()]);
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    g.bench_function("pick_place_30s", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(black_box(&sc)).unwrap();
            sim.run_to_end().unwrap()
        })
    });
    g.finish();
}

fn batch(c: &mut Criterion) {
    let scenarios: Vec<Scenario> = vec![scenario(&[pinv()]); 64];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    for (label, n) in [("serial", 1), ("parallel", threads)] {
        g.bench_function(BenchmarkId::new("pick_place_x64", label), |b| {
            b.iter(|| {
                let results = run_batch(black_box(&scenarios), n);
                assert!(results.iter().all(|r| r.is_ok()));
                results
            })
        });
    }
    g.finish();
}

criterion_group!(benches, closed_loop_steps, whole_run, batch);
criterion_main!(benches);
