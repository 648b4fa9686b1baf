use quadsmc_controllers::*;
use quadsmc_env::*;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scen = args.get(1).cloned().unwrap_or("hover".into());
    let backend: BackendKind = args.get(2).map(|s| s.parse().unwrap()).unwrap_or_default();
    let boundary: Boundary = args.get(3).map(|s| s.parse().unwrap()).unwrap_or_default();
    let rates = args.get(4).map(|s| s.as_str()).unwrap_or("zero");
    for law in LawKind::ALL {
        let mut gains = SmcGains::paper(law);
        gains.boundary = boundary;
        let mut cascade = CascadeOptions::paper();
        if rates != "zero" {
            cascade.setpoint_rates = SetpointRates::Filtered {
                bandwidth: rates.parse().unwrap(),
            };
        }
        let mut sim_cfg = SimConfig::default();
        sim_cfg.plant.backend = backend;
        let job = FlightJob::new(
            sim_cfg,
            Scenario::preset(&scen).unwrap(),
            ControllerSpec::Smc { gains, cascade },
        );
        let t0 = Instant::now();
        let f = job.fly().unwrap();
        let el = t0.elapsed().as_secs_f64();
        let m = f.metrics(&MetricOptions::default());
        let ise = m.ise();
        let mse = m.mse();
        println!("{:8} {:?} t={:.3}s ISE [{:.4} {:.4} {:.4} | {:.4} {:.4} {:.4}] CF1 {:.3} | MSE [{:.4e} {:.4e} {:.4e} | {:.4e} {:.4e} {:.4e}] CF2 {:.4}",
            f.controller, f.stop, el, ise[0], ise[1], ise[2], ise[3], ise[4], ise[5], m.cf1, mse[0], mse[1], mse[2], mse[3], mse[4], mse[5], m.cf2);
        let c = &m.control;
        println!(
            "     Mp {:?} ts {:?}",
            m.channels[3..]
                .iter()
                .map(|c| (c.step.overshoot * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>(),
            m.channels[3..]
                .iter()
                .map(|c| (c.step.settling_time * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>()
        );
        println!(
            "     final {:?}",
            m.channels
                .iter()
                .map(|c| format!("{:.2e}", c.final_abs))
                .collect::<Vec<_>>()
        );
        println!(
            "     peak {:.3?} tv {:.3?} hfshare {:.3?} hfrms {:.3?} idx {:.4}",
            c.peak, c.total_variation_rate, c.hf_share, c.hf_rms, m.chattering_index
        );
    }
}
