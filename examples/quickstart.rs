//! The README's Rust example: fly MSMC through the hover scenario and print two metrics.
//! `cargo run --release --example quickstart`

use quadsmc::controllers::{ControllerSpec, FlightJob, MetricOptions};
use quadsmc::env::{Scenario, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut sim = SimConfig::default();
    sim.plant.ground = false; // the paper's model has no ground
    let job = FlightJob::new(
        sim,
        Scenario::preset("hover")?,
        ControllerSpec::by_name("msmc")?,
    );
    let flight = job.fly()?;
    let m = flight.metrics(&MetricOptions::default());
    println!(
        "CF1 = {:.3}, chattering = {:.1} rad/s",
        m.cf1, m.chattering_index
    );
    Ok(())
}
