//! The reproduction's results in the core (`controllers::reproduce`): sections, schema, the
//! main-section rule, determinism, bad input.

use quadsmc_controllers::reproduce::*;
use quadsmc_controllers::*;

fn opts(scenarios: &[&str]) -> ReproduceOptions {
    ReproduceOptions {
        scenarios: scenarios.iter().map(|s| s.to_string()).collect(),
        // The study has its own tests (controllers/tests/convergence.rs, python/tests).
        convergence: false,
        ..Default::default()
    }
}

/// Same JSON up to a relative 1e-14 on numbers.
fn close(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value::*;
    match (a, b) {
        (Number(x), Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() <= 1e-14 * x.abs().max(y.abs())
        }
        (Array(x), Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| close(p, q)),
        (Object(x), Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, p)| y.get(k).is_some_and(|q| close(p, q)))
        }
        _ => a == b,
    }
}

fn all_flights(t: &ScenarioTable) -> Vec<&FlightResult> {
    t.values().flat_map(|c| c.values()).collect()
}

/// Two scenarios, one on a trajectory that makes the literal cascade tilt hard: every flight of
/// the main section reaches 20 s below 90° of tilt, the candidates flown before it did not, and
/// every section has the documented shape.
#[test]
fn main_section_completes_and_sections_are_named() {
    let rep = run(&opts(&["hover", "input_variation"])).unwrap();
    let r = &rep.results;
    let main_idx = CANDIDATES.iter().position(|c| *c == r.meta.main).unwrap();
    for f in all_flights(&r.scenarios) {
        assert!(f.completed, "{:?}", f.stop);
        assert!((f.time_flown - 20.0).abs() < 1e-9);
        assert!(f.max_tilt < std::f64::consts::FRAC_PI_2);
    }
    for c in &CANDIDATES[..main_idx] {
        let v = r
            .variants
            .get(c)
            .expect("the candidates tried stay as variants");
        assert!(
            all_flights(&v.scenarios).iter().any(|f| !f.completed),
            "{c}"
        );
    }
    assert_eq!(
        r.scenarios.keys().collect::<Vec<_>>(),
        ["hover", "input_variation"]
    );
    for s in r.scenarios.values() {
        assert_eq!(s.keys().collect::<Vec<_>>(), ControllerSpec::NAMES);
    }
    let simplified = r.variants.get("simplified").unwrap();
    assert_eq!(all_flights(&simplified.scenarios).len(), 12);
    let exp = r.variants.get("exp_inv_eps").unwrap();
    assert_eq!(exp.scenarios.keys().collect::<Vec<_>>(), ["hover"]);
    assert_eq!(
        exp.scenarios
            .get("hover")
            .unwrap()
            .keys()
            .collect::<Vec<_>>(),
        ["ssf-smc", "msmc"]
    );
    // The literal cascade's stopped flights are flown again without the stops.
    if let Some(lit) = r.variants.get("literal") {
        let stopped = all_flights(&lit.scenarios)
            .iter()
            .filter(|f| !f.completed)
            .count();
        let again = r.variants.get("literal_no_stop").unwrap();
        assert_eq!(all_flights(&again.scenarios).len(), stopped);
    }
    assert_eq!(rep.series.len(), 12);
    for s in &rep.series {
        assert_eq!(s.t.len(), 2000);
        assert!(s.outputs.iter().chain(&s.targets).all(|v| v.len() == 2000));
        assert_eq!(s.zoom_t.len(), 250);
    }
    // Our Table 3 row is the main section's hover and disturbed-circle flight (not flown here).
    assert!(r.table3_row("msmc").is_none());
    assert_eq!(r.paper.get("msmc").unwrap().cf1, PAPER_TABLE3[3].cf1);
    assert_eq!(r.meta.flights, {
        let mut n = (main_idx + 1) * 12;
        for v in r.variants.values().skip(main_idx) {
            n += all_flights(&v.scenarios).len();
        }
        n
    });
}

/// `results.json` names the documented keys and reads back to the same results.
#[test]
fn results_json_round_trips() {
    let mut o = opts(&["hover", "circle_disturbed"]);
    o.controllers = vec!["msmc".into(), "SMC".into(), "pid".into()];
    o.series = false;
    let rep = run(&o).unwrap();
    let text = rep.to_json();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let f = &v["scenarios"]["hover"]["msmc"];
    for k in [
        "ise",
        "mse",
        "iae",
        "overshoot",
        "settling_time",
        "cf1",
        "cf2",
        "chattering",
        "control_energy",
        "completed",
        "stop",
    ] {
        assert!(f.get(k).is_some(), "{k}");
    }
    let mut keys: Vec<&String> = f["ise"].as_object().unwrap().keys().collect();
    keys.sort();
    assert_eq!(keys, ["phi", "psi", "theta", "x", "y", "z"]);
    // In the text (serde_json::Value sorts its keys): channels and controllers in the paper's
    // order, whatever the order asked.
    let at = |pat: &str| text.find(pat).unwrap();
    let ise = at("\"ise\"");
    let pos: Vec<usize> = ["phi", "theta", "psi", "x", "y", "z"]
        .iter()
        .map(|c| ise + text[ise..].find(&format!("\"{c}\"")).unwrap())
        .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{pos:?}");
    let order: Vec<usize> = ["\"smc\": {", "\"msmc\": {", "\"pid\": {"]
        .iter()
        .map(|k| at(k))
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
    // Reads back (serde_json's default float parsing may differ in the last bit).
    let back: Results = serde_json::from_str(&text).unwrap();
    assert_eq!(back.meta, rep.results.meta);
    let again: serde_json::Value = serde_json::from_str(&back.to_json()).unwrap();
    assert!(close(&again, &v), "results.json does not read back");
    assert!(rep.series.is_empty());
    let (ise, cf1, _, cf2) = rep.results.table3_row("msmc").unwrap();
    let h = rep
        .results
        .scenarios
        .get("hover")
        .unwrap()
        .get("msmc")
        .unwrap();
    assert_eq!((ise, cf1), (h.ise.to_array(), h.cf1));
    assert!(cf2 > 0.0);
    let summary = rep.results.summary();
    assert!(summary.contains("Table 3") && summary.contains("<- main"));
}

#[test]
fn same_options_same_results() {
    let mut o = opts(&["noise"]);
    o.controllers = vec!["ssf-smc".into(), "se3".into()];
    let mut a = run(&o).unwrap();
    let mut b = run(&o).unwrap();
    a.results.meta.wall_time_s = 0.0;
    b.results.meta.wall_time_s = 0.0;
    assert_eq!(a, b);
}

#[test]
fn bad_options_are_named() {
    let err = |o: ReproduceOptions| run(&o).unwrap_err().to_string();
    let mut o = opts(&["hover"]);
    o.controllers = vec!["lqr".into()];
    assert!(err(o).contains("unknown controller `lqr`"));
    assert!(err(opts(&["nope"])).contains("nope"));
    assert!(err(opts(&[])).contains("scenarios"));
    let mut o = opts(&["hover"]);
    o.gains = OrderedMap(vec![("msmc".into(), SmcGains::paper(LawKind::Sign))]);
    assert!(err(o).contains("gains.msmc"));
    let mut o = opts(&["hover"]);
    o.gains = OrderedMap(vec![("pid".into(), SmcGains::paper(LawKind::Sign))]);
    assert!(err(o).contains("takes no SMC gains"));
    let mut o = opts(&["hover"]);
    o.tilt_limit = f64::NAN;
    assert!(err(o).contains("tilt_limit"));
    assert!("rotor".parse::<Actuation>().is_err());
    assert_eq!("rotors".parse::<Actuation>().unwrap(), Actuation::Rotors);
}
