use quadsmc_controllers::*;
use quadsmc_env::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let law: LawKind = args[1].parse().unwrap();
    let scen = args.get(2).cloned().unwrap_or("hover".into());
    let backend: BackendKind = args.get(3).map(|s| s.parse().unwrap()).unwrap_or_default();
    let every: usize = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(1);
    let until: f64 = args.get(5).map(|s| s.parse().unwrap()).unwrap_or(0.1);
    let mut sim_cfg = SimConfig::default();
    sim_cfg.plant.backend = backend;
    let mut job = FlightJob::new(
        sim_cfg,
        Scenario::preset(&scen).unwrap(),
        ControllerSpec::paper(law),
    );
    job.options.record = Record::Every(every);
    let f = job.fly().unwrap();
    for s in f.samples.iter().filter(|s| s.time <= until) {
        println!(
            "t={:.3} pos {:.4?} eul {:.4?} rates {:.3?} sp {:.4?} U {:.3?} w {:.1?}",
            s.time,
            s.truth.position,
            s.truth.euler,
            s.truth.euler_rates,
            s.setpoint,
            s.commanded,
            s.rotor_speeds
        );
    }
}
