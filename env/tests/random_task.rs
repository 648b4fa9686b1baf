//! Random start and set-point tasks, the continuous-yaw reward and the physics-rate recording.

use quadsmc_env::*;

fn hover_task(task: RandomTask) -> EnvConfig {
    let mut c = EnvConfig::new(Scenario::preset("hover").unwrap());
    c.task = task;
    c
}

const TASK: RandomTask = RandomTask {
    start: 1.0,
    start_yaw: 0.5,
    setpoint: 1.5,
    setpoint_yaw: 3.0,
};

#[test]
fn random_tasks_draw_in_their_boxes_from_the_seed() {
    let mut env = QuadEnv::new(hover_task(TASK)).unwrap();
    let mut draws = Vec::new();
    for seed in 0..50 {
        env.reset(Some(seed));
        let s = env.simulator().state();
        let r = env.simulator().reference();
        let p = s.position;
        assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0 && (0.0..=1.0).contains(&p.z));
        for (i, c) in [1.0, 2.0, 2.0].iter().enumerate() {
            assert!((r.position[i] - c).abs() <= 1.5, "{r:?}");
        }
        assert!((r.yaw[0] - 5.0).abs() <= 3.0);
        assert_eq!(r.velocity, [0.0; 3], "a constant set-point");
        draws.push((p.x, r.position[0]));
    }
    // Seeded: the same seed draws the same task (draws do not accumulate), others differ.
    env.reset(Some(7));
    let a = (
        env.simulator().state().position.x,
        env.simulator().reference().position,
    );
    env.reset(Some(3));
    env.reset(Some(7));
    let b = (
        env.simulator().state().position.x,
        env.simulator().reference().position,
    );
    assert_eq!(a, b);
    draws.sort_by(|x, y| x.partial_cmp(y).unwrap());
    draws.dedup();
    assert_eq!(draws.len(), 50);
}

#[test]
fn a_start_only_task_keeps_the_reference() {
    let task = RandomTask {
        start: 0.3,
        ..RandomTask::default()
    };
    let mut c = EnvConfig::new(Scenario::preset("circle").unwrap());
    c.task = task;
    let mut env = QuadEnv::new(c.clone()).unwrap();
    env.reset(Some(1));
    let reference = Scenario::preset("circle").unwrap().reference;
    assert_eq!(env.simulator().scenario().reference, reference);
    assert_ne!(env.simulator().state().position.x, 0.0);
    // Off (the default): the scenario as written.
    c.task = RandomTask::default();
    let mut env = QuadEnv::new(c).unwrap();
    env.reset(Some(1));
    assert_eq!(env.simulator().state().position.x, 0.0);
}

#[test]
fn bad_tasks_name_the_field() {
    let mut c = hover_task(RandomTask {
        setpoint: -1.0,
        ..RandomTask::default()
    });
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("task.setpoint"), "{e}");
    c.task.setpoint = f64::NAN;
    assert!(c
        .validate()
        .unwrap_err()
        .to_string()
        .contains("task.setpoint"));
}

/// The reward of the paper's hover's first step at the hover action, with `weights`.
fn first_hover_reward(weights: RewardWeights) -> f64 {
    let mut c = hover_task(RandomTask::default());
    c.reward = weights;
    let mut env = QuadEnv::new(c).unwrap();
    env.reset(Some(0));
    let hover = env.hover_action();
    env.step(&hover).unwrap().reward
}

#[test]
fn continuous_yaw_reward_counts_the_long_turn() {
    // Hover starts at ψ = 0 against ψd = 5 rad: wrapped, the error is 5 − 2π ≈ −1.28 rad.
    let first_reward = |wrap_yaw: bool| {
        first_hover_reward(RewardWeights {
            position: 0.0,
            velocity: 0.0,
            control: 0.0,
            yaw: 1.0,
            wrap_yaw,
            ..RewardWeights::default()
        })
    };
    let dt = 0.01;
    let (wrapped, continuous) = (first_reward(true), first_reward(false));
    assert!(
        (wrapped + dt * (5.0 - std::f64::consts::TAU).powi(2)).abs() < 1e-3,
        "{wrapped}"
    );
    assert!((continuous + dt * 25.0).abs() < 1e-2, "{continuous}");
}

#[test]
fn distance_reward_is_linear_in_the_position_error() {
    // The paper's hover starts 3 m from its set-point (1, 2, 2): the distance term alone costs
    // 3 per second, the squared term 9 per second.
    let first_reward = |position: f64, distance: f64| {
        first_hover_reward(RewardWeights {
            position,
            distance,
            velocity: 0.0,
            control: 0.0,
            yaw: 0.0,
            ..RewardWeights::default()
        })
    };
    let dt = 0.01;
    assert!((first_reward(0.0, 1.0) + dt * 3.0).abs() < 1e-4);
    assert!((first_reward(1.0, 0.0) + dt * 9.0).abs() < 1e-3);
    assert_eq!(first_reward(0.0, 0.0), 0.0);
}

#[test]
fn precision_reward_is_steep_near_the_goal_and_bounded_far_from_it() {
    // 3 m from the set-point, a scale of 5 cm: the term costs nearly its weight (1 − e⁻⁶⁰);
    // a scale of 3 m costs (1 − e⁻¹) of it; with a zero weight it is gone.
    let first_reward = |precision: f64, precision_scale: f64| {
        first_hover_reward(RewardWeights {
            position: 0.0,
            velocity: 0.0,
            control: 0.0,
            yaw: 0.0,
            precision,
            precision_scale,
            ..RewardWeights::default()
        })
    };
    let dt = 0.01;
    assert!((first_reward(2.0, 0.05) + dt * 2.0).abs() < 1e-4);
    let e = (-1.0f64).exp();
    assert!((first_reward(2.0, 3.0) + dt * 2.0 * (1.0 - e)).abs() < 1e-4);
    assert_eq!(first_reward(0.0, 0.05), 0.0);
}

#[test]
fn precision_scale_must_be_positive() {
    let mut c = hover_task(TASK);
    c.reward.precision_scale = 0.0;
    let Err(err) = QuadEnv::new(c) else {
        panic!("a zero scale is refused")
    };
    let err = err.to_string();
    assert!(err.contains("reward.precision_scale"), "{err}");
}

#[test]
fn recording_holds_every_physics_step_of_the_episode() {
    let mut c = hover_task(TASK);
    c.action_mode = ActionMode::Wrench;
    let mut env = QuadEnv::new(c).unwrap();
    assert!(env.recording().is_none());
    env.set_recording(true);
    env.reset(Some(2));
    let hover = env.hover_action();
    for _ in 0..5 {
        env.step(&hover).unwrap();
    }
    let rec = env.recording().unwrap();
    assert_eq!(rec.len(), 5 * env.config().substeps);
    assert_eq!(rec.dt, env.config().sim.physics_dt);
    let p = env.simulator().nominal_params();
    // The applied wrench is the hover thrust; the channels end at the true state.
    assert!((rec.wrench[0][0] - p.m * p.g).abs() < 1e-9);
    let truth = env.simulator().truth();
    let r = env.simulator().reference();
    assert_eq!(*rec.errors[0].last().unwrap(), truth.euler[0]);
    assert_eq!(
        *rec.errors[3].last().unwrap(),
        truth.position[0] - r.position[0]
    );
    assert_eq!(*rec.errors[2].last().unwrap(), truth.euler[2] - r.yaw[0]);
    env.reset(Some(2));
    assert!(
        env.recording().unwrap().is_empty(),
        "a reset clears the record"
    );
}
