use aeromanip_core::sim::{Scenario, Simulation};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("pick-place");
    for model in ["coupled", "decoupled", "corrected"] {
        let sc = Scenario::builtin(name).unwrap();
        let sc = sc.with_overrides(&[("simulation.model".into(), toml::Value::String(model.into()))]).unwrap();
        let mut sim = Simulation::new(&sc).unwrap();
        match sim.run_to_end() {
            Ok(s) => println!("{model}: final_y {:.4} peak_y {:.4} roll {:.3} dz {:.4} rotor {:.3} sat {:.3} wall {:.3}", s.final_lateral_m, s.peak_lateral_m, s.peak_roll_deg, s.peak_altitude_error_m, s.peak_rotor_use, s.saturation_s, s.wall_s),
            Err(e) => println!("{model}: {e}"),
        }
    }
}
