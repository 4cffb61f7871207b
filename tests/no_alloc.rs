//! The hot path allocates nothing: a counting global allocator around dynamics calls
//! and RK4 steps (as Pinocchio's "no malloc" and RigidBodyDynamics.jl's `@allocated`).

use aeromanip_core::algorithms::{aba, crba, hybrid_dynamics, rnea};
use aeromanip_core::data::Data;
use aeromanip_core::integrator::{FreeDynamics, Rk4, State};
use aeromanip_core::model::{BaseKind, Model, ModelBuilder, UrdfSource};
use aeromanip_core::sim::{Scenario, Simulation};
use aeromanip_core::spatial::Transform;
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

fn s1000_arm3() -> Model {
    let asset = |p: &str| format!("{}/assets/urdf/{p}", env!("CARGO_MANIFEST_DIR"));
    let body = UrdfSource::from_file(asset("s1000_body.urdf")).unwrap();
    let arm = UrdfSource::from_file(asset("arm_3dof.urdf")).unwrap();
    let mut b = ModelBuilder::from_urdf(&body, BaseKind::Floating).unwrap();
    b.attach_urdf(
        &arm,
        0,
        Transform::from_translation(Vector3::new(0.0, 0.0, -0.12)),
    )
    .unwrap();
    b.build().unwrap()
}

// One test function: the counter is global, and tests in one binary run in parallel.
#[test]
fn dynamics_and_rk4_steps_allocate_nothing() {
    let model = s1000_arm3();
    let mut data = Data::new(&model);
    let mut q = model.neutral_configuration();
    q[7] = 0.3;
    let v = vec![0.1; model.nv()];
    let a = vec![0.2; model.nv()];
    let tau = vec![0.5; model.nv()];
    let prescribed: Vec<bool> = (0..model.nv()).map(|k| k >= 6).collect();
    assert_eq!(
        allocations_during(|| {
            rnea(&model, &mut data, &q, &v, &a);
        }),
        0,
        "rnea"
    );
    assert_eq!(
        allocations_during(|| {
            crba(&model, &mut data, &q);
        }),
        0,
        "crba"
    );
    assert_eq!(
        allocations_during(|| {
            aba(&model, &mut data, &q, &v, &tau);
        }),
        0,
        "aba"
    );
    let n = allocations_during(|| {
        hybrid_dynamics(&model, &mut data, &q, &v, &tau, &a, &prescribed);
    });
    assert_eq!(n, 0, "hybrid_dynamics");

    let mut sys = FreeDynamics::new(&model);
    let mut rk = Rk4::new(&model, 0);
    let mut state = State {
        q: q.clone(),
        v: v.clone(),
        x: vec![],
    };
    let n = allocations_during(|| {
        for k in 0..100 {
            rk.step(&model, &mut sys, k as f64 * 1e-3, 1e-3, &mut state)
                .unwrap();
        }
    });
    assert_eq!(n, 0, "rk4 steps");

    // Whole closed-loop steps (controller, allocation, rotors, RK4, logging, a push) of every
    // model kind, past the first control and log samples.
    let cases = [
        ("coupled", "prescribed"),
        ("coupled", "servo"),
        ("decoupled", "prescribed"),
        ("corrected", "prescribed"),
    ];
    for (model_kind, arm_drive) in cases {
        let sc = Scenario::builtin("pick-place")
            .unwrap()
            .with_overrides(&[
                (
                    "simulation.model".into(),
                    toml::Value::String(model_kind.into()),
                ),
                (
                    "simulation.arm_drive".into(),
                    toml::Value::String(arm_drive.into()),
                ),
                // A push that starts and ends within the steps counted.
                (
                    "disturbance".into(),
                    toml::from_str::<toml::Table>(
                        "d = [{ force_n = [1.0, 0.0, 0.0], from_s = 0.5, until_s = 1.0 }]",
                    )
                    .unwrap()["d"]
                        .clone(),
                ),
            ])
            .unwrap();
        let mut sim = Simulation::new(&sc).unwrap();
        sim.step_n(100).unwrap();
        // A branch too: a clone keeps the room its log reserved for the rest of the run.
        let mut branch = sim.clone();
        let n = allocations_during(|| sim.step_n(2000).unwrap());
        assert_eq!(n, 0, "{model_kind} ({arm_drive}): closed-loop steps");
        let n = allocations_during(|| branch.step_n(2000).unwrap());
        assert_eq!(
            n, 0,
            "{model_kind} ({arm_drive}): a clone's closed-loop steps"
        );
    }
}
