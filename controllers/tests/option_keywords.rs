//! The front ends' keyword lists ([`FlyOptions::KEYWORDS`], [`TuneOptions::KEYWORDS`],
//! [`ReproduceOptions::KEYWORDS`]) name exactly the option structs' fields, the simulator's
//! section ([`SimOptions`]) defined once, and the defaults build.

use quadsmc_controllers::reproduce::ReproduceOptions;
use quadsmc_controllers::tuning::TuneOptions;
use quadsmc_controllers::FlyOptions;
use quadsmc_env::named::field_names;
use quadsmc_env::{Scenario, SimOptions};

/// `own` fields (but `sim`) and the `section` keywords, sorted.
fn expected(own: &[&str], section: &[&str]) -> Vec<String> {
    let sim = field_names::<SimOptions>();
    for k in section {
        assert!(sim.contains(k), "{k} is not a SimOptions field");
        assert!(!own.contains(k), "{k} is defined twice");
    }
    let mut v: Vec<String> = own
        .iter()
        .filter(|f| **f != "sim")
        .map(|f| f.to_string())
        .chain(section.iter().map(|s| s.to_string()))
        .collect();
    v.sort_unstable();
    v
}

fn sorted(k: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = k.iter().map(|s| s.to_string()).collect();
    v.sort_unstable();
    v
}

#[test]
fn fly_keywords_are_its_fields() {
    assert_eq!(
        sorted(&FlyOptions::KEYWORDS),
        expected(field_names::<FlyOptions>(), &FlyOptions::SIM_KEYWORDS)
    );
    let job = FlyOptions::default()
        .build(Scenario::preset("hover").unwrap())
        .unwrap();
    assert_eq!(job.sim, SimOptions::default().build().unwrap());
}

#[test]
fn tune_keywords_are_its_fields() {
    // `bound` is the serde name of `bounds` (what the front ends spell); serde lists the old
    // name too, as an alias.
    let fields: Vec<&str> = field_names::<TuneOptions>()
        .iter()
        .copied()
        .filter(|f| *f != "bounds")
        .collect();
    assert_eq!(
        sorted(&TuneOptions::KEYWORDS),
        expected(&fields, &TuneOptions::SIM_KEYWORDS)
    );
    assert!(field_names::<TuneOptions>().contains(&"bound"));
}

#[test]
fn reproduce_keywords_are_its_fields() {
    assert_eq!(
        sorted(&ReproduceOptions::KEYWORDS),
        expected(field_names::<ReproduceOptions>(), &[])
    );
}

#[test]
fn tune_options_take_names_and_the_sim_section() {
    let o: TuneOptions = serde_json::from_str(
        r#"{"controller": "msmc", "cascade": "rotor", "cost": "cf1 + 0.001*energy.u1",
            "sim": {"actuator": "rotor_speeds", "omega_max": 600}}"#,
    )
    .unwrap();
    assert_eq!(o.sim.omega_max, Some(600.0));
    assert_eq!(
        o.cascade,
        Some(quadsmc_controllers::CascadeOptions::rotor())
    );
    let e = serde_json::from_str::<TuneOptions>(r#"{"controller": "nope"}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope"), "{e}");
}
