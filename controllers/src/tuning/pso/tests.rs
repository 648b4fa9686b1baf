//! The optimiser's own tests: settings, budget, bounds, boundary rules, clamp, NaN costs,
//! warm start, batch form, observer.

use super::*;
use std::ops::ControlFlow;

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn small(dims: usize, lo: f64, hi: f64) -> PsoConfig {
    PsoConfig {
        particles: 20,
        iterations: 30,
        bounds: vec![[lo, hi]; dims],
        ..PsoConfig::paper(dims)
    }
}

#[test]
fn paper_defaults() {
    let c = PsoConfig::paper(18);
    assert_eq!((c.particles, c.iterations, c.dims()), (200, 50, 18));
    assert_eq!((c.inertia, c.cognitive, c.social), (0.8, 0.8, 1.2));
    assert!(c.bounds.iter().all(|b| *b == [0.0, 500.0]));
    assert_eq!(c.velocity_clamp, None);
    assert_eq!(c.boundary, BoundaryHandling::Absorb);
    c.validate().unwrap();
}

#[test]
fn invalid_fields_are_named() {
    let base = small(3, -1.0, 1.0);
    let cases: Vec<(PsoConfig, &str)> = vec![
        (
            PsoConfig {
                particles: 0,
                ..base.clone()
            },
            "particles",
        ),
        (
            PsoConfig {
                iterations: 0,
                ..base.clone()
            },
            "iterations",
        ),
        (
            PsoConfig {
                bounds: vec![],
                ..base.clone()
            },
            "bounds",
        ),
        (
            PsoConfig {
                bounds: vec![[0.0, 1.0], [2.0, 1.0]],
                ..base.clone()
            },
            "bounds[1]",
        ),
        (
            PsoConfig {
                bounds: vec![[f64::NAN, 1.0]],
                ..base.clone()
            },
            "bounds[0]",
        ),
        (
            PsoConfig {
                bounds: vec![[0.0, f64::INFINITY]],
                ..base.clone()
            },
            "bounds[0]",
        ),
        (
            PsoConfig {
                inertia: f64::NAN,
                ..base.clone()
            },
            "inertia",
        ),
        (
            PsoConfig {
                cognitive: -0.1,
                ..base.clone()
            },
            "cognitive",
        ),
        (
            PsoConfig {
                social: f64::NAN,
                ..base.clone()
            },
            "social",
        ),
        (
            PsoConfig {
                velocity_clamp: Some(0.0),
                ..base.clone()
            },
            "velocity_clamp",
        ),
        (
            PsoConfig {
                initial_velocity: f64::NAN,
                ..base.clone()
            },
            "initial_velocity",
        ),
        (
            PsoConfig {
                initial: vec![vec![0.0; 2]],
                ..base.clone()
            },
            "initial[0]",
        ),
        (
            PsoConfig {
                initial: vec![vec![0.0, 0.0, 3.0]],
                ..base.clone()
            },
            "initial[0][2]",
        ),
    ];
    for (config, field) in cases {
        let e = config.validate().unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(&format!("`{field}`")), "{field}: {msg}");
        // The optimiser refuses it too, without calling the cost.
        let r = minimize(&config, |_: &[f64]| panic!("must not be called"), &mut ());
        assert!(r.is_err());
    }
}

#[test]
fn runs_exactly_particles_times_iterations() {
    let config = small(2, -3.0, 3.0);
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let r = minimize(
        &config,
        |x: &[f64]| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            sphere(x)
        },
        &mut (),
    )
    .unwrap();
    assert_eq!(calls.into_inner(), 600);
    assert_eq!(r.evaluations, 600);
    assert_eq!(r.history.len(), 30);
    assert_eq!(r.history[0].iteration, 1);
    // The best never gets worse.
    for w in r.history.windows(2) {
        assert!(w[1].best_cost <= w[0].best_cost);
    }
    assert_eq!(r.best_cost, r.history.last().unwrap().best_cost);
}

#[test]
fn positions_stay_in_bounds_under_every_rule() {
    for boundary in [
        BoundaryHandling::Absorb,
        BoundaryHandling::Clamp,
        BoundaryHandling::Reflect,
    ] {
        let config = PsoConfig {
            boundary,
            initial_velocity: 3.0, // throws particles far out
            bounds: vec![[1.0, 2.0], [-4.0, 4.0], [0.5, 0.5]],
            ..small(3, 0.0, 0.0)
        };
        let out = std::sync::Mutex::new(0usize);
        minimize(
            &config,
            |x: &[f64]| {
                let ok = (1.0..=2.0).contains(&x[0]) && (-4.0..=4.0).contains(&x[1]) && x[2] == 0.5;
                if !ok {
                    *out.lock().unwrap() += 1;
                }
                // Optimum outside the box: pushes particles against the walls.
                (x[0] - 10.0).powi(2) + (x[1] + 10.0).powi(2)
            },
            &mut (),
        )
        .unwrap();
        assert_eq!(*out.lock().unwrap(), 0, "{boundary:?}");
    }
}

#[test]
fn confine_rules() {
    assert_eq!(
        confine(2.5, 1.0, 0.0, 2.0, BoundaryHandling::Absorb),
        (2.0, 0.0)
    );
    assert_eq!(
        confine(-0.5, -1.0, 0.0, 2.0, BoundaryHandling::Clamp),
        (0.0, -1.0)
    );
    assert_eq!(
        confine(2.5, 1.0, 0.0, 2.0, BoundaryHandling::Reflect),
        (1.5, -1.0)
    );
    assert_eq!(
        confine(-0.5, -1.0, 0.0, 2.0, BoundaryHandling::Reflect),
        (0.5, 1.0)
    );
    // Far out: folded back into the box.
    let (x, _) = confine(7.5, 8.0, 0.0, 2.0, BoundaryHandling::Reflect);
    assert!((x - 0.5).abs() < 1e-12, "{x}");
    assert_eq!(
        confine(
            f64::INFINITY,
            f64::INFINITY,
            0.0,
            2.0,
            BoundaryHandling::Reflect
        ),
        (2.0, 0.0)
    );
    assert_eq!(
        confine(1.0, 0.3, 0.0, 2.0, BoundaryHandling::Reflect),
        (1.0, 0.3)
    );
}

#[test]
fn velocity_clamp_limits_steps() {
    let config = PsoConfig {
        velocity_clamp: Some(0.01),
        initial_velocity: 1.0,
        ..small(1, 0.0, 100.0)
    };
    let seen = std::sync::Mutex::new(Vec::new());
    minimize(
        &PsoConfig {
            particles: 1,
            ..config
        },
        |x: &[f64]| {
            seen.lock().unwrap().push(x[0]);
            (x[0] - 100.0).abs()
        },
        &mut (),
    )
    .unwrap();
    let seen = seen.into_inner().unwrap();
    for w in seen.windows(2) {
        assert!((w[1] - w[0]).abs() <= 1.0 + 1e-12, "{w:?}");
    }
}

#[test]
fn nan_costs_never_win() {
    let config = small(2, -1.0, 1.0);
    let r = minimize(
        &config,
        |x: &[f64]| {
            if x[0] > 0.0 {
                f64::NAN
            } else {
                1.0 + x[0] * x[0]
            }
        },
        &mut (),
    )
    .unwrap();
    assert!(r.best_cost.is_finite());
    assert!(r.best_position[0] <= 0.0);
}

#[test]
fn warm_start_is_used() {
    let config = PsoConfig {
        initial: vec![vec![0.0, 0.0]],
        iterations: 1,
        ..small(2, -5.0, 5.0)
    };
    let r = minimize(&config, sphere, &mut ()).unwrap();
    assert_eq!(r.best_cost, 0.0);
    assert_eq!(r.best_position, vec![0.0, 0.0]);
}

#[test]
fn batch_and_parallel_agree_and_wrong_length_is_an_error() {
    let config = small(3, -2.0, 2.0);
    let a = minimize(&config, sphere, &mut ()).unwrap();
    let b = minimize_batch(
        &config,
        |xs: &[Vec<f64>]| xs.iter().map(|x| sphere(x)).collect(),
        &mut (),
    )
    .unwrap();
    assert_eq!(a.history, b.history);
    let e = minimize_batch(&config, |_: &[Vec<f64>]| vec![0.0], &mut ()).unwrap_err();
    assert!(e.to_string().contains("expected 20"), "{e}");
}

#[test]
fn observer_sees_every_iteration_and_can_stop() {
    struct Stop {
        seen: Vec<usize>,
        evals: std::sync::atomic::AtomicUsize,
    }
    impl Observer for Stop {
        fn on_evaluation(&self, _: usize, _: usize) {
            self.evals
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        fn on_iteration(&mut self, p: &Progress<'_>) -> ControlFlow<()> {
            self.seen.push(p.record.iteration);
            if p.record.iteration == 5 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
    }
    let mut obs = Stop {
        seen: vec![],
        evals: 0.into(),
    };
    let r = minimize(&small(2, -1.0, 1.0), sphere, &mut obs).unwrap();
    assert_eq!(obs.seen, vec![1, 2, 3, 4, 5]);
    assert_eq!(obs.evals.into_inner(), 100);
    assert!(r.stopped_early);
    assert_eq!(r.history.len(), 5);
}
