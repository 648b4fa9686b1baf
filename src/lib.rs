//! # quadsmc
//!
//! The umbrella package of the workspace: its `tests/` are the closed-loop tests (the
//! controllers flying the simulator) and its `examples/` short programs on the public API:
//! `quickstart` (one flight), `reproduce` (the paper's comparison), `convergence` (the
//! physics-rate study), `tune` (gain tuning on a small budget), `tune_compare` (the tuning
//! methods at equal budget), `bench` (throughput of the layers) and `vec_scaling` (the vector
//! env across sizes and threads). It re-exports the two core crates under short names. The
//! crates' own tests are in `env/tests/`, `controllers/tests/` and `python/tests/`.

pub use quadsmc_controllers as controllers;
pub use quadsmc_env as env;

/// Resident memory of this process: `(current, peak)` in MiB, from `/proc/self/status`
/// (`None` where that file does not exist).
pub fn memory_mib() -> Option<(f64, f64)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| -> Option<f64> {
        let line = status.lines().find(|l| l.starts_with(name))?;
        let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb / 1024.0)
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}
