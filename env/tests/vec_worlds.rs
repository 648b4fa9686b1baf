//! The vector env's shared rapier worlds: a vehicle flies bit for bit the same whether its world
//! holds it alone (the single env) or a chunk of other vehicles, through ground contacts,
//! terminations and auto-resets, whatever the world size.

use quadsmc_env::*;

const N: usize = 11;

/// The RL workload in miniature: the hover scenario from rest on the ground, uniform random
/// rotor-speed actions, short episodes so that resets happen often.
fn config() -> EnvConfig {
    let mut cfg = EnvConfig::new(Scenario::preset("hover").unwrap());
    cfg.episode_seconds = Some(0.4);
    cfg.randomize = 0.05;
    cfg
}

/// A deterministic action in [-1, 1] for step `k`, env `i`, rotor `j`.
fn action(k: u64, i: usize, j: u64) -> f32 {
    let x = (k * 7919 + i as u64 * 104_729 + j * 31 + (k * k) % 977) % 2001;
    x as f32 / 1000.0 - 1.0
}

/// Per env and step: observation bits, reward bits, terminated, truncated.
type Trace = Vec<Vec<(Vec<u32>, u32, bool, bool)>>;

fn vector_trace(world_size: usize, steps: u64) -> Trace {
    let mut venv = VecEnv::new(config(), N, None)
        .unwrap()
        .with_world_size(world_size)
        .unwrap();
    assert_eq!(venv.world_size(), world_size);
    venv.reset(Some(5));
    let mut trace = vec![Vec::new(); N];
    for k in 0..steps {
        let a: Vec<f32> = (0..N)
            .flat_map(|i| (0..4).map(move |j| action(k, i, j)))
            .collect();
        venv.step(&a).unwrap();
        for (i, t) in trace.iter_mut().enumerate() {
            let obs = venv.obs()[i * OBS_DIM..(i + 1) * OBS_DIM]
                .iter()
                .map(|v| v.to_bits())
                .collect();
            t.push((
                obs,
                venv.rewards()[i].to_bits(),
                venv.terminated()[i],
                venv.truncated()[i],
            ));
        }
    }
    trace
}

fn single_trace(steps: u64) -> Trace {
    (0..N)
        .map(|i| {
            let mut env = QuadEnv::new(config()).unwrap();
            env.reset(Some(5 + i as u64));
            (0..steps)
                .map(|k| {
                    let a: Vec<f64> = (0..4).map(|j| action(k, i, j) as f64).collect();
                    let r = env.step(&a).unwrap();
                    let obs = if r.terminated || r.truncated {
                        env.reset(None)
                    } else {
                        r.obs
                    };
                    (
                        obs.iter().map(|v| v.to_bits()).collect(),
                        (r.reward as f32).to_bits(),
                        r.terminated,
                        r.truncated,
                    )
                })
                .collect()
        })
        .collect()
}

#[test]
fn every_world_size_flies_the_single_envs_bit_for_bit() {
    let steps = 120;
    let single = single_trace(steps);
    let ends: usize = single
        .iter()
        .flatten()
        .filter(|(_, _, term, trunc)| *term || *trunc)
        .count();
    let touching = single
        .iter()
        .flatten()
        .filter(|(obs, ..)| f32::from_bits(obs[2]) < -0.99)
        .count();
    // The trace must exercise what sharing a world could break: resets and ground contact
    // (the hover set-point is 1 m up: a vehicle on the ground has a z error near -1).
    assert!(ends >= N, "only {ends} episode ends");
    assert!(touching >= N, "only {touching} steps on the ground");
    for size in [1, 2, 4, N, 64] {
        let trace = vector_trace(size, steps);
        for i in 0..N {
            for k in 0..steps as usize {
                assert_eq!(
                    trace[i][k], single[i][k],
                    "world size {size}: env {i} step {k}"
                );
            }
        }
    }
}

#[test]
fn a_world_size_of_zero_is_refused() {
    let e = VecEnv::new(config(), 2, None)
        .unwrap()
        .with_world_size(0)
        .unwrap_err();
    assert!(e.to_string().contains("world_size"), "{e}");
}
