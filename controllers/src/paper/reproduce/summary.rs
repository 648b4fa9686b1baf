//! The terminal summary of a reproduction: Table 3 side by side and the completion counts.

use std::fmt::Write as _;

use super::results::{FlightResult, Results, ScenarioTable};

/// Four significant digits, scientific below 1e-3.
pub fn sig(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        format!("{x:.3e}")
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.4}")
    }
}

/// `(completed, flown, largest tilt in rad)` of a section.
pub fn completion(t: &ScenarioTable) -> (usize, usize, f64) {
    let all: Vec<&FlightResult> = t.values().flat_map(|c| c.values()).collect();
    let done = all.iter().filter(|r| r.completed).count();
    let tilt = all.iter().map(|r| r.max_tilt).fold(0.0, f64::max);
    (done, all.len(), tilt)
}

impl Results {
    /// Our Table 3 row of a controller key from the main section: `(hover ISE, CF1, circle
    /// MSE, CF2)`, if both scenarios were flown.
    pub fn table3_row(&self, key: &str) -> Option<([f64; 6], f64, [f64; 6], f64)> {
        let h = self.scenarios.get("hover")?.get(key)?;
        let c = self.scenarios.get("circle_disturbed")?.get(key)?;
        Some((h.ise.to_array(), h.cf1, c.mse.to_array(), c.cf2))
    }

    /// A few lines for the terminal: the main section and why, Table 3 ours / paper / ratio,
    /// how many flights of each section completed.
    pub fn summary(&self) -> String {
        let mut o = String::new();
        let m = &self.meta;
        let _ = writeln!(
            o,
            "{} flights on {} ({} actuation, {} Hz) in {:.1} s. Main section: `{}`.",
            m.flights, m.backend, m.actuation, m.physics_hz, m.wall_time_s, m.main
        );
        let head = ["phi", "theta", "psi", "x", "y", "z"]
            .map(|c| format!("{c:>10}"))
            .join("");
        let mut any = false;
        for (key, paper) in &self.paper.0 {
            let Some((ise, cf1, mse, cf2)) = self.table3_row(key) else {
                continue;
            };
            if !any {
                let _ = writeln!(
                    o,
                    "\nTable 3: hover ISE + CF1, disturbed circle MSE + CF2 (ours / paper / ratio)"
                );
                let _ = writeln!(o, "{:<16}{head} | {:>9}", "", "CF");
                any = true;
            }
            let line = |o: &mut String, label: &str, v: &[f64; 6], cf: f64| {
                let cells: String = v.iter().map(|x| format!("{:>10}", sig(*x))).collect();
                let _ = writeln!(o, "{label:<16}{cells} | {:>9}", sig(cf));
            };
            let ratio =
                |a: &[f64; 6], b: &[f64; 6]| -> [f64; 6] { std::array::from_fn(|i| a[i] / b[i]) };
            let (p_ise, p_mse) = (paper.hover_ise.to_array(), paper.circle_mse.to_array());
            line(&mut o, &format!("{key} hover"), &ise, cf1);
            line(&mut o, "  paper", &p_ise, paper.cf1);
            line(&mut o, "  ratio", &ratio(&ise, &p_ise), cf1 / paper.cf1);
            line(&mut o, &format!("{key} circle_d"), &mse, cf2);
            line(&mut o, "  paper", &p_mse, paper.cf2);
            line(&mut o, "  ratio", &ratio(&mse, &p_mse), cf2 / paper.cf2);
        }
        let _ = writeln!(o, "\nFlights completed (largest tilt):");
        let mut sections = vec![(m.main.as_str(), &self.scenarios)];
        sections.extend(
            self.variants
                .0
                .iter()
                .map(|(k, v)| (k.as_str(), &v.scenarios)),
        );
        for (i, (name, t)) in sections.into_iter().enumerate() {
            let (done, n, tilt) = completion(t);
            let _ = writeln!(
                o,
                "  {:<18} {done:>3} of {n:<3} ({:.0} deg){}",
                name,
                tilt.to_degrees(),
                if i == 0 { "  <- main" } else { "" }
            );
        }
        o
    }
}
