//! Flies the controllers on each vehicle's rotors over the eight paper scenarios and prints
//! how each flight ends: `cargo run --release --example vehicles [-- crazyflie iris]`.
//!
//! The SMCs fly the vehicle's `rotors` gains where it has them, else the paper vehicle's (to
//! see how far they carry); PID and SE(3) their gains derived from the vehicle's mass and
//! inertia.

use quadsmc_controllers::*;
use quadsmc_env::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let names: Vec<String> = std::env::args().skip(1).collect();
    let names = if names.is_empty() {
        Vehicle::PRESETS.iter().map(|s| s.to_string()).collect()
    } else {
        names
    };
    for name in names {
        let sim = SimOptions {
            vehicle: Some(VehicleChoice::Named(name.clone())),
            actuator: ActuatorMode::RotorSpeeds,
            ground: false,
            ..SimOptions::default()
        }
        .build()?;
        let hover = RotorMixer::new(&sim.nominal).hover_speeds(sim.nominal.m * sim.nominal.g);
        println!(
            "== {name}: m {} kg, hover {:.0} rad/s of {:.0}, lag {:?} s, aero {}",
            sim.nominal.m,
            hover[0],
            sim.actuator.omega_max,
            sim.actuator.motor_time_constant,
            sim.aero.model.name()
        );
        let mut specs: Vec<ControllerSpec> = LawKind::ALL
            .iter()
            .map(|&law| {
                ControllerSpec::rotors_for(sim.vehicle, law)
                    .unwrap_or_else(|_| ControllerSpec::rotors(law))
            })
            .collect();
        specs.push(ControllerSpec::by_name("pid")?);
        specs.push(ControllerSpec::by_name("se3")?);
        let mut jobs = Vec::new();
        for spec in &specs {
            for s in Scenario::PRESETS {
                let mut job = FlightJob::new(sim, Scenario::preset(s)?, spec.clone());
                job.options.stop = StopConditions::divergence();
                jobs.push(job);
            }
        }
        let flights = fly_batch(&jobs);
        for (spec, row) in specs.iter().zip(flights.chunks(Scenario::PRESETS.len())) {
            let cells: Vec<String> = row
                .iter()
                .map(|f| match f {
                    Ok(f) if f.completed() => {
                        let e = (3..6)
                            .map(|i| f.signals.errors[i].last().map_or(f64::NAN, |v| v * v))
                            .sum::<f64>()
                            .sqrt();
                        format!("{e:6.3}")
                    }
                    Ok(f) => format!("X{:5.1}", f.time_flown()),
                    Err(e) => format!("err {e}"),
                })
                .collect();
            println!("{:10} {}", spec.name(), cells.join(" "));
        }
    }
    Ok(())
}
