//! N environments stepped together into contiguous `f32` buffers.

use rayon::prelude::*;

use crate::autoreset::AutoresetMode;
use crate::cancel::Cancel;
use crate::env::{EnvConfig, EpisodeStats, InnerLoop, QuadEnv, StepInfo, ACT_DIM};
use crate::error::{ConfigError, StepError};
use crate::plant::{RapierWorld, SharedWorld};

/// A vector of [`QuadEnv`]s, by default with same-step auto-reset.
///
/// `step` runs the N environments in parallel (rayon) and writes observations, rewards and flags
/// into contiguous buffers (row `i` belongs to env `i`). With [`AutoresetMode::SameStep`] an env
/// whose episode ends in a step is reset within that step: `obs` row `i` is already the first
/// observation of its next episode, `final_obs` row `i` holds the last observation of the one
/// that ended, and `infos[i]` its final info. [`with_autoreset`](Self::with_autoreset) chooses
/// next-step or no autoreset instead. Env `i` of a vector env reset with seed `s` follows exactly
/// the trajectory of a single [`QuadEnv`] reset with seed `s + i` (auto-resets draw the next
/// episode as `reset(None)` does), in every mode.
///
/// ```
/// use quadsmc_env::{EnvConfig, Scenario, VecEnv};
/// let mut venv = VecEnv::new(EnvConfig::new(Scenario::preset("hover").unwrap()), 4, None).unwrap();
/// venv.reset(Some(7));
/// let actions = vec![0.155f32; 4 * 4];
/// venv.step(&actions).unwrap();
/// assert_eq!(venv.obs().len(), 4 * 24);
/// ```
#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<QuadEnv>,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    /// Length of each env's observation row.
    obs_dim: usize,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    infos: Vec<StepInfo>,
    was_reset: bool,
    autoreset: AutoresetMode,
    /// Envs per chunk: one rapier world holds a chunk's vehicles, and a chunk is stepped by
    /// one thread.
    world_size: usize,
    /// One shared rapier world per chunk (`None` for the analytic backend).
    worlds: Vec<Option<SharedWorld>>,
}

/// The most envs per rapier world unless [`VecEnv::with_world_size`] says otherwise: beyond
/// about 128 vehicles a world's working set outgrows the core's caches (measured:
/// docs/PERFORMANCE.md). Fewer envs are split into at least two chunks per thread.
pub const DEFAULT_WORLD_SIZE: usize = 128;

/// The default world size for `n` envs: at most [`DEFAULT_WORLD_SIZE`], and small enough that
/// every thread of the current rayon pool gets two chunks.
fn default_world_size(n: usize) -> usize {
    let chunks = 2 * rayon::current_num_threads().max(1);
    n.div_ceil(chunks).clamp(1, DEFAULT_WORLD_SIZE)
}

/// One chunk's envs and their rows of the buffers a reset writes, as rayon's zips hand them
/// over.
type ResetRows<'a> = (
    (
        (&'a mut [QuadEnv], &'a mut [f32]),
        (&'a [Option<u64>], &'a [bool]),
    ),
    (
        (&'a mut [f32], &'a mut [StepInfo]),
        (&'a mut [bool], &'a mut [bool]),
    ),
);

/// One chunk's envs and their rows of the buffers.
struct Rows<'a> {
    envs: &'a mut [QuadEnv],
    actions: &'a [f32],
    obs: &'a mut [f32],
    fin: &'a mut [f32],
    rew: &'a mut [f32],
    term: &'a mut [bool],
    trunc: &'a mut [bool],
    infos: &'a mut [StepInfo],
    world: Option<&'a SharedWorld>,
    obs_dim: usize,
}

impl VecEnv {
    /// `n` environments of one configuration; each gets its own copy of `inner` (the loop its
    /// action mode needs, [`QuadEnv::with_inner_loop`]).
    pub fn new(
        config: EnvConfig,
        n: usize,
        inner: Option<&InnerLoop>,
    ) -> Result<Self, ConfigError> {
        crate::limits::count("num_envs", n, crate::limits::MAX_NUM_ENVS)?;
        let d = config.obs_dim();
        let envs = (0..n)
            .map(|_| QuadEnv::with_inner_loop(config.clone(), inner.cloned()))
            .collect::<Result<Vec<_>, _>>()?;
        let mut venv = Self {
            envs,
            obs: vec![0.0; n * d],
            final_obs: vec![0.0; n * d],
            obs_dim: d,
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            infos: vec![StepInfo::default(); n],
            was_reset: false,
            autoreset: AutoresetMode::default(),
            world_size: default_world_size(n),
            worlds: Vec::new(),
        };
        venv.group();
        Ok(venv)
    }

    /// The same vector env with `size` envs per rapier world (the last world holds the rest);
    /// a chunk of `size` envs is stepped by one thread. Every size gives the same results, bit
    /// for bit; only the speed changes (docs/PERFORMANCE.md). Call before the first reset.
    pub fn with_world_size(mut self, size: usize) -> Result<Self, ConfigError> {
        crate::limits::count("world_size", size, crate::limits::MAX_NUM_ENVS)?;
        self.world_size = size;
        self.group();
        Ok(self)
    }

    /// Envs per rapier world.
    pub fn world_size(&self) -> usize {
        self.world_size
    }

    /// Puts each chunk's vehicles into a rapier world of their own (rapier backend only).
    fn group(&mut self) {
        self.worlds = self
            .envs
            .chunks_mut(self.world_size)
            .map(|chunk| {
                let mut plants: Vec<&mut crate::plant::RapierPlant> = chunk
                    .iter_mut()
                    .filter_map(|env| match env.simulator_mut().plant_mut() {
                        crate::plant::Plant::Rapier(p) => Some(p.as_mut()),
                        crate::plant::Plant::Analytic(_) => None,
                    })
                    .collect();
                RapierWorld::share(&mut plants)
            })
            .collect();
    }

    /// The same vector env with autoreset mode `mode`.
    pub fn with_autoreset(mut self, mode: AutoresetMode) -> Self {
        self.autoreset = mode;
        self
    }

    /// When an ended env starts its next episode.
    pub fn autoreset(&self) -> AutoresetMode {
        self.autoreset
    }

    /// Number of environments N.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// The environments, in row order.
    pub fn envs(&self) -> &[QuadEnv] {
        &self.envs
    }

    /// Resets every env: env `i` with `seed + i`, or each with its next episode when `None`.
    pub fn reset(&mut self, seed: Option<u64>) -> &[f32] {
        let seeds: Vec<Option<u64>> = (0..self.envs.len())
            .map(|i| seed.map(|s| s.wrapping_add(i as u64)))
            .collect();
        self.reset_with_seeds(&seeds).expect("one seed per env")
    }

    /// Resets env `i` with `seeds[i]`.
    pub fn reset_with_seeds(&mut self, seeds: &[Option<u64>]) -> Result<&[f32], ConfigError> {
        self.reset_some(seeds, &vec![true; self.envs.len()])
    }

    /// Resets the envs `i` with `mask[i]` (with `seeds[i]`), leaving the others as they are:
    /// how an env is restarted with [`AutoresetMode::Disabled`]. Every env must have been reset
    /// once before some are.
    pub fn reset_some(
        &mut self,
        seeds: &[Option<u64>],
        mask: &[bool],
    ) -> Result<&[f32], ConfigError> {
        let n = self.envs.len();
        if seeds.len() != n {
            return Err(ConfigError::invalid(
                "seeds",
                format!("got {} seeds for {n} envs", seeds.len()),
            ));
        }
        if mask.len() != n {
            return Err(ConfigError::invalid(
                "reset_mask",
                format!("got {} entries for {n} envs", mask.len()),
            ));
        }
        let all = mask.iter().all(|m| *m);
        if !self.was_reset && !all {
            return Err(ConfigError::invalid(
                "reset_mask",
                "reset every env once before resetting some",
            ));
        }
        let c = self.world_size;
        let d = self.obs_dim;
        let reset_chunk =
            |(((envs, obs), (seeds, mask)), ((rew, infos), (term, trunc))): ResetRows<'_>| {
                // In order within a chunk: the shared world's bodies are replaced one by one.
                for (i, env) in envs.iter_mut().enumerate() {
                    if mask[i] {
                        obs[i * d..(i + 1) * d].copy_from_slice(&env.reset(seeds[i]));
                        rew[i] = 0.0;
                        infos[i] = StepInfo::default();
                        term[i] = false;
                        trunc[i] = false;
                    }
                }
            };
        self.envs
            .par_chunks_mut(c)
            .zip(self.obs.par_chunks_mut(c * d))
            .zip(seeds.par_chunks(c).zip(mask.par_chunks(c)))
            .zip(
                (self
                    .rewards
                    .par_chunks_mut(c)
                    .zip(self.infos.par_chunks_mut(c)))
                .zip(
                    self.terminated
                        .par_chunks_mut(c)
                        .zip(self.truncated.par_chunks_mut(c)),
                ),
            )
            .for_each(reset_chunk);
        self.was_reset |= all;
        Ok(&self.obs)
    }

    /// Steps every env with its row of `actions` (`num_envs × 4`, row-major). All actions are
    /// checked before any env moves.
    pub fn step(&mut self, actions: &[f32]) -> Result<(), StepError> {
        self.step_cancellable(actions, Cancel::never())
    }

    /// [`step`](Self::step) that stops early when `cancel` is cancelled: envs not yet stepped
    /// are skipped and the call returns [`StepError::Interrupted`]; the vector env is then in
    /// a mixed state and must be reset.
    pub fn step_cancellable(&mut self, actions: &[f32], cancel: Cancel) -> Result<(), StepError> {
        let n = self.envs.len();
        if actions.len() != n * ACT_DIM {
            return Err(StepError::ActionShape {
                expected: n * ACT_DIM,
                got: actions.len(),
            });
        }
        if let Some((index, &v)) = actions.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StepError::NonFiniteAction {
                index,
                value: v as f64,
            });
        }
        if !self.was_reset {
            return Err(StepError::NotReset);
        }
        let mode = self.autoreset;
        if mode == AutoresetMode::Disabled {
            if let Some((index, reason)) = self
                .envs
                .iter()
                .enumerate()
                .find_map(|(i, e)| e.ended().map(|r| (i, r)))
            {
                return Err(StepError::EnvEnded {
                    index,
                    reason: reason.name().into(),
                });
            }
        }
        let c = self.world_size;
        let d = self.obs_dim;
        let mut rows: Vec<Rows<'_>> = self
            .envs
            .chunks_mut(c)
            .zip(actions.chunks(c * ACT_DIM))
            .zip(self.obs.chunks_mut(c * d))
            .zip(self.final_obs.chunks_mut(c * d))
            .zip(self.rewards.chunks_mut(c))
            .zip(self.terminated.chunks_mut(c))
            .zip(self.truncated.chunks_mut(c))
            .zip(self.infos.chunks_mut(c))
            .zip(self.worlds.iter())
            .map(
                |((((((((envs, actions), obs), fin), rew), term), trunc), infos), world)| Rows {
                    envs,
                    actions,
                    obs,
                    fin,
                    rew,
                    term,
                    trunc,
                    infos,
                    world: world.as_ref(),
                    obs_dim: d,
                },
            )
            .collect();
        let step_rows = |rows: &mut Rows<'_>| {
            if !cancel.is_cancelled() {
                step_chunk(rows, mode);
            }
        };
        if rows.len() == 1 {
            // No thread hand-off for a single chunk.
            step_rows(&mut rows[0]);
        } else {
            rows.par_iter_mut().for_each(step_rows);
        }
        if cancel.is_cancelled() {
            self.was_reset = false;
            return Err(StepError::Interrupted);
        }
        Ok(())
    }

    /// Length of each env's observation ([`OBS_DIM`](crate::OBS_DIM), or
    /// [`OBS_DIM_WIND`](crate::OBS_DIM_WIND) when the config observes the wind).
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Observations, `num_envs × obs_dim`, row-major.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }
    /// Last observations of the episodes that ended in the latest step (rows where
    /// `terminated || truncated`; other rows are stale).
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }
    /// Rewards of the latest step, one per env.
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }
    /// `terminated` flags of the latest step, one per env.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }
    /// `truncated` flags of the latest step, one per env.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }
    /// Info records of the latest step, one per env (final ones for ended episodes).
    pub fn infos(&self) -> &[StepInfo] {
        &self.infos
    }
}

/// Steps one chunk of envs: all their physics steps in lockstep (one step of the chunk's world
/// per physics step), then each env's observation and reward; on an episode end in same-step
/// mode keeps the final observation and resets. In next-step mode an env whose episode ended in
/// the previous step is reset instead of stepped (its action ignored, reward 0, info the new
/// episode's time and errors). Each env does exactly what [`QuadEnv::step`] does.
fn step_chunk(rows: &mut Rows<'_>, mode: AutoresetMode) {
    let d = rows.obs_dim;
    for (i, env) in rows.envs.iter_mut().enumerate() {
        let obs = &mut rows.obs[i * d..(i + 1) * d];
        if mode == AutoresetMode::NextStep && env.ended().is_some() {
            obs.copy_from_slice(&env.reset(None));
            rows.rew[i] = 0.0;
            rows.term[i] = false;
            rows.trunc[i] = false;
            rows.infos[i] = StepInfo {
                time: env.simulator().time(),
                errors: env.errors(),
                wind: env.simulator().wind(),
                end: None,
                stats: EpisodeStats::default(),
            };
            // Not stepped in this step: its new body must not move with the others.
            env.park();
            continue;
        }
        let a: [f64; ACT_DIM] = std::array::from_fn(|k| rows.actions[i * ACT_DIM + k] as f64);
        env.begin_step(&a)
            .expect("actions checked, ended envs reset or refused");
    }
    loop {
        let mut any = false;
        for env in rows.envs.iter_mut().filter(|e| e.stepping()) {
            env.apply_substep();
            any = true;
        }
        if !any {
            break;
        }
        if let Some(world) = rows.world {
            world.lock().unwrap_or_else(|e| e.into_inner()).step();
        }
        for env in rows.envs.iter_mut().filter(|e| e.stepping()) {
            env.sync_substep();
        }
    }
    for (i, env) in rows.envs.iter_mut().enumerate() {
        if !env.in_step() {
            continue;
        }
        let r = env.finish_step();
        let obs = &mut rows.obs[i * d..(i + 1) * d];
        rows.rew[i] = r.reward as f32;
        rows.term[i] = r.terminated;
        rows.trunc[i] = r.truncated;
        rows.infos[i] = r.info;
        if (r.terminated || r.truncated) && mode == AutoresetMode::SameStep {
            rows.fin[i * d..(i + 1) * d].copy_from_slice(&r.obs);
            obs.copy_from_slice(&env.reset(None));
        } else {
            obs.copy_from_slice(&r.obs);
        }
    }
}
