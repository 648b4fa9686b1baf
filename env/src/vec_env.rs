//! N environments stepped together into contiguous `f32` buffers.

use rayon::prelude::*;

use crate::autoreset::AutoresetMode;
use crate::cancel::Cancel;
use crate::env::{AttitudeLoop, EnvConfig, EpisodeStats, QuadEnv, StepInfo, ACT_DIM, OBS_DIM};
use crate::error::{ConfigError, StepError};

/// One env's slice of the vector env's buffers, as rayon's zips hand it over.
#[rustfmt::skip]
type Row<'a> = (((((((&'a mut QuadEnv, &'a [f32]), &'a mut [f32]), &'a mut [f32]), &'a mut f32), &'a mut bool), &'a mut bool), &'a mut StepInfo);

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
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    infos: Vec<StepInfo>,
    was_reset: bool,
    autoreset: AutoresetMode,
}

impl VecEnv {
    /// `n` environments of one configuration; each gets its own copy of `attitude_loop`.
    pub fn new(
        config: EnvConfig,
        n: usize,
        attitude_loop: Option<&dyn AttitudeLoop>,
    ) -> Result<Self, ConfigError> {
        crate::limits::count("num_envs", n, crate::limits::MAX_NUM_ENVS)?;
        let envs = (0..n)
            .map(|_| {
                QuadEnv::with_attitude_loop(config.clone(), attitude_loop.map(|l| l.boxed_clone()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            envs,
            obs: vec![0.0; n * OBS_DIM],
            final_obs: vec![0.0; n * OBS_DIM],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            infos: vec![StepInfo::default(); n],
            was_reset: false,
            autoreset: AutoresetMode::default(),
        })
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
        self.envs
            .par_iter_mut()
            .zip(self.obs.par_chunks_mut(OBS_DIM))
            .zip(seeds.par_iter().zip(mask.par_iter()))
            .zip(self.rewards.par_iter_mut().zip(self.infos.par_iter_mut()))
            .zip(
                self.terminated
                    .par_iter_mut()
                    .zip(self.truncated.par_iter_mut()),
            )
            .filter(|(((_, (_, m)), _), _)| **m)
            .for_each(|((((env, obs), (seed, _)), (rew, info)), (term, trunc))| {
                obs.copy_from_slice(&env.reset(*seed));
                *rew = 0.0;
                *info = StepInfo::default();
                *term = false;
                *trunc = false;
            });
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
        #[allow(clippy::type_complexity)]
        let step_one = |(((((((env, a), obs), fin), rew), term), trunc), info): Row<'_>| {
            if !cancel.is_cancelled() {
                step_env(env, mode, a, obs, fin, rew, term, trunc, info)
            }
        };
        if n == 1 {
            // No thread hand-off for a single env.
            self.envs
                .iter_mut()
                .zip(actions.chunks(ACT_DIM))
                .zip(self.obs.chunks_mut(OBS_DIM))
                .zip(self.final_obs.chunks_mut(OBS_DIM))
                .zip(self.rewards.iter_mut())
                .zip(self.terminated.iter_mut())
                .zip(self.truncated.iter_mut())
                .zip(self.infos.iter_mut())
                .for_each(step_one);
        } else {
            self.envs
                .par_iter_mut()
                .zip(actions.par_chunks(ACT_DIM))
                .zip(self.obs.par_chunks_mut(OBS_DIM))
                .zip(self.final_obs.par_chunks_mut(OBS_DIM))
                .zip(self.rewards.par_iter_mut())
                .zip(self.terminated.par_iter_mut())
                .zip(self.truncated.par_iter_mut())
                .zip(self.infos.par_iter_mut())
                .for_each(step_one);
        }
        if cancel.is_cancelled() {
            self.was_reset = false;
            return Err(StepError::Interrupted);
        }
        Ok(())
    }

    /// Observations, `num_envs × 24`.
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

/// Steps one env; on an episode end in same-step mode keeps the final observation and resets.
/// In next-step mode an env whose episode ended in the previous step is reset instead of
/// stepped (its action ignored, reward 0, info the new episode's time and errors).
#[allow(clippy::too_many_arguments)]
#[inline]
fn step_env(
    env: &mut QuadEnv,
    mode: AutoresetMode,
    a: &[f32],
    obs: &mut [f32],
    fin: &mut [f32],
    rew: &mut f32,
    term: &mut bool,
    trunc: &mut bool,
    info: &mut StepInfo,
) {
    if mode == AutoresetMode::NextStep && env.ended().is_some() {
        obs.copy_from_slice(&env.reset(None));
        *rew = 0.0;
        *term = false;
        *trunc = false;
        *info = StepInfo {
            time: env.simulator().time(),
            errors: env.errors(),
            end: None,
            stats: EpisodeStats::default(),
        };
        return;
    }
    let a: [f64; ACT_DIM] = std::array::from_fn(|k| a[k] as f64);
    let r = env
        .step(&a)
        .expect("actions checked, ended envs reset or refused");
    *rew = r.reward as f32;
    *term = r.terminated;
    *trunc = r.truncated;
    *info = r.info;
    if (r.terminated || r.truncated) && mode == AutoresetMode::SameStep {
        fin.copy_from_slice(&r.obs);
        obs.copy_from_slice(&env.reset(None));
    } else {
        obs.copy_from_slice(&r.obs);
    }
}
