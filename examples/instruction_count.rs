//! Runs a fixed number of iterations of one benchmark case, for instruction counts under
//! valgrind (repeatable on a shared machine, unlike wall time; perf counters are not
//! available here). The count of N iterations minus the count of 2N, over N, is the cost
//! of one iteration without the set-up:
//!
//! ```sh
//! cargo build --release --example instruction_count
//! for n in 2000 4000; do
//!   valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.$n \
//!     target/release/examples/instruction_count fd_rk4_arm3 $n 2>&1 | grep Collected
//! done
//! ```
//!
//! Cases: `aba_arm3` (one ABA call), `fd_rk4_{uav,arm1,arm3}` (one RK4 step of free
//! dynamics), `pick_place` (one closed-loop step of the built-in scenario) and `decoupled`
//! (the same with the decoupled model, stage A alongside), as in `benches/`. The
//! closed-loop cases run the first N steps of the scenario (N ≤ 5000: the arm moving
//! throughout).

#[path = "../benches/common/mod.rs"]
mod common;

use aeromanip_core::algorithms::aba;
use aeromanip_core::data::Data;
use aeromanip_core::integrator::{FreeDynamics, Rk4, State};
use aeromanip_core::sim::{Scenario, Simulation};
use common::{hover_forces, moving_state, s1000, Arm};
use std::hint::black_box;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let (Some(case), Some(Ok(n))) = (args.get(1), args.get(2).map(|n| n.parse::<u64>())) else {
        eprintln!("usage: instruction_count <aba_arm3 | fd_rk4_uav | fd_rk4_arm1 | fd_rk4_arm3 | pick_place | decoupled> <iterations>");
        return ExitCode::from(2);
    };
    match case.as_str() {
        "aba_arm3" => {
            let model = s1000(Arm::ThreeDof);
            let (q, v) = moving_state(&model);
            let tau = hover_forces(&model);
            let mut data = Data::new(&model);
            for _ in 0..n {
                black_box(aba(&model, &mut data, black_box(&q), black_box(&v), &tau).is_some());
            }
        }
        "fd_rk4_uav" | "fd_rk4_arm1" | "fd_rk4_arm3" => {
            let arm = match case.as_str() {
                "fd_rk4_uav" => Arm::None,
                "fd_rk4_arm1" => Arm::OneDof,
                _ => Arm::ThreeDof,
            };
            let model = s1000(arm);
            let (q, v) = moving_state(&model);
            let mut sys = FreeDynamics::new(&model);
            sys.tau.copy_from_slice(&hover_forces(&model));
            let mut rk4 = Rk4::new(&model, 0);
            let start = State { q, v, x: vec![] };
            let mut state = start.clone();
            for _ in 0..n {
                state.q.copy_from_slice(&start.q);
                state.v.copy_from_slice(&start.v);
                rk4.step(&model, &mut sys, 0.0, 1e-3, black_box(&mut state))
                    .expect("finite step");
            }
            black_box(&state);
        }
        "pick_place" | "decoupled" => {
            let mut scenario = Scenario::builtin("pick-place").expect("built-in scenario");
            if case == "decoupled" {
                let model = ("simulation.model".to_string(), "decoupled".into());
                scenario = scenario.with_overrides(&[model]).expect("a valid override");
            }
            let mut sim = Simulation::new(&scenario).expect("valid scenario");
            for _ in 0..n.min(sim.total_steps()) {
                sim.step().expect("finite step");
            }
            black_box(sim.state().q[0]);
        }
        other => {
            eprintln!("unknown case '{other}'");
            return ExitCode::from(2);
        }
    }
    ExitCode::SUCCESS
}
