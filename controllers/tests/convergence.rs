//! The hover metrics converge in the physics step, first order, to one limit on both backends.
//!
//! Measured (hover, control 1 kHz with zero-order hold, physics 1/2/4/10 kHz): the analytic
//! CF1 of SMC, S-SMC and SSF-SMC changes by 0.058 %, 0.096 %, 0.092 % between 4 and 10 kHz, and
//! `D = Σ_i |ISE_i(rapier) − ISE_i(analytic)|` falls by 1.97–2.00 per halving of dt and by
//! 2.48–2.49 from 4 to 10 kHz (first order: 2 and 2.5). MSMC is *not* in this test: its hover
//! is not converged in dt (CF1 4.43 / 4.70 / 4.95 / 6.31 on rapier) because the flight is
//! sensitive to perturbations at the rounding level (see the convergence module's report).

use quadsmc_controllers::convergence::{study, ConvergenceOptions, ConvergenceStudy};
use quadsmc_env::BackendKind;

const CHANNELS: [&str; 6] = ["phi", "theta", "psi", "x", "y", "z"];
const RATES: [u32; 4] = [1000, 2000, 4000, 10000];
const LAWS: [&str; 3] = ["smc", "s-smc", "ssf-smc"];

fn hover() -> ConvergenceStudy {
    study(&ConvergenceOptions {
        controllers: LAWS.iter().map(|s| s.to_string()).collect(),
        physics_hz: RATES.to_vec(),
        backends: vec![BackendKind::Rapier, BackendKind::Analytic],
        paper_model: false,
        ..Default::default()
    })
    .unwrap()
}

fn ise(s: &ConvergenceStudy, c: &str, backend: &str, hz: u32) -> [f64; 6] {
    let r = s.row(c, backend, hz).unwrap();
    assert!(r.completed, "{c} {backend} {hz}");
    let i = r.ise;
    [i.phi, i.theta, i.psi, i.x, i.y, i.z]
}

#[test]
fn hover_converges_first_order_in_the_physics_step() {
    let s = hover();
    for c in LAWS {
        // 1. Converged: the analytic CF1 moves by < 0.5 % from 4 to 10 kHz (measured ≤ 0.1 %;
        //    MSMC moves by 22–28 %, so the bound separates a converged flight from one that is
        //    not).
        let a4 = s.row(c, "analytic", 4000).unwrap().cf1;
        let a10 = s.row(c, "analytic", 10000).unwrap().cf1;
        let change = ((a10 - a4) / a10).abs();
        eprintln!(
            "{c}: analytic CF1 {a4:.4} → {a10:.4} ({:.3} %)",
            100.0 * change
        );
        assert!(change < 5e-3, "{c}: {a4} vs {a10}");

        // 2. The backends' difference is integration error of first order: it halves as dt
        //    halves (ratio 2 ± 0.2) and falls by 2.5 ± 0.25 from 4 to 10 kHz.
        let d: Vec<f64> = RATES
            .iter()
            .map(|&hz| {
                let (r, a) = (ise(&s, c, "rapier", hz), ise(&s, c, "analytic", hz));
                (0..6).map(|i| (r[i] - a[i]).abs()).sum()
            })
            .collect();
        eprintln!("{c}: Σ|ΔISE| rapier − analytic {d:.5?}");
        for (k, (lo, hi)) in [(1.8, 2.2), (1.8, 2.2), (2.25, 2.75)]
            .into_iter()
            .enumerate()
        {
            let ratio = d[k] / d[k + 1];
            assert!(
                (lo..=hi).contains(&ratio),
                "{c}: D({}) / D({}) = {ratio} ({d:?}) over {CHANNELS:?}",
                RATES[k],
                RATES[k + 1]
            );
        }
        // 3. One limit: the two backends' CF1 agree within 0.05 % at 10 kHz (measured ≤ 0.02 %).
        let r10 = s.row(c, "rapier", 10000).unwrap().cf1;
        assert!(((r10 - a10) / a10).abs() < 5e-4, "{c}: {r10} vs {a10}");
    }
}
