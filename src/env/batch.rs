//! A batch of [`HsvEnv`]s stepped in parallel, with Gymnasium's autoreset modes, for the native
//! vector env and the SB3 adapter. Sub-env i is an ordinary `HsvEnv` seeded with `seed + i`
//! (see [`crate::simulator::batch_seed`]); an autoreset draws its next scenario from that env's
//! own generator exactly as a single env's `reset()` without a seed does. Outputs live in
//! per-env slots (no allocation per step).

use super::scenario::{Scenario, ScenarioOptions};
use super::{EnvConfig, HsvEnv, StepRecord};
use crate::error::SimError;
use crate::lanes::{self, LaneJob, LaneResult};
use crate::observation::OBS_DIM_PRIVILEGED;
use crate::simulator::batch_seed;

/// When a finished sub-env is reset (Gymnasium `AutoresetMode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AutoresetMode {
    /// The step after the last one resets (its action is ignored, reward 0).
    NextStep,
    /// The last step resets at once; its final observation is kept aside.
    SameStep,
}

/// One sub-env and what it keeps between batch steps.
#[derive(Clone, Debug)]
pub struct Slot {
    pub env: HsvEnv,
    pub needs_reset: bool,
    /// SAME_STEP: the final observation of an episode that ended in the last call.
    pub final_obs: [f32; OBS_DIM_PRIVILEGED],
    /// The step's record (for SAME_STEP: of the final step, before the reset).
    pub record: StepRecord,
    error: Option<SimError>,
}

/// A sub-env's outputs of the last call. The batch keeps them in one contiguous array (one
/// 128-byte entry per sub-env), apart from the large per-env state, so that what the Python layer
/// copies every step is read in one sequential pass, whichever thread wrote it.
#[derive(Clone, Copy, Debug)]
#[repr(align(64))]
pub struct StepOutput {
    /// The observation (the first `obs_dim` entries are used).
    pub obs: [f32; OBS_DIM_PRIVILEGED],
    /// The reward of the step.
    pub reward: f64,
    /// The step left the envelope.
    pub terminated: bool,
    /// The step reached `max_episode_steps`.
    pub truncated: bool,
    /// The sub-env was reset in this call.
    pub was_reset: bool,
    /// SAME_STEP: the episode ended in this call and [`Slot::final_obs`] holds its last observation.
    pub has_final: bool,
}

impl Default for StepOutput {
    fn default() -> Self {
        Self {
            obs: [0.0; OBS_DIM_PRIVILEGED],
            reward: 0.0,
            terminated: false,
            truncated: false,
            was_reset: true,
            has_final: false,
        }
    }
}

impl Slot {
    /// Outputs of a freshly reset sub-env: its first observation and record, no reward.
    fn after_reset(&mut self, out: &mut StepOutput) {
        self.env.write_observation(&mut out.obs);
        self.record = self.env.record();
        self.needs_reset = false;
        *out = StepOutput {
            obs: out.obs,
            ..StepOutput::default()
        };
    }
}

/// N environments stepped together.
#[derive(Clone, Debug)]
pub struct HsvEnvBatch {
    slots: Vec<Slot>,
    outputs: Vec<StepOutput>,
    mode: AutoresetMode,
    obs_dim: usize,
}

/// `Ok` if the seeds seed + i of `n` sub-envs are all below 2⁶⁴ (no sub-env's seed wraps to
/// another's), else an `InvalidInput` error for `seed`.
pub fn check_batch_seed(seed: u64, n: usize) -> Result<(), SimError> {
    match seed.checked_add(n.saturating_sub(1) as u64) {
        Some(_) => Ok(()),
        None => Err(SimError::invalid(
            "seed",
            format!(
                "sub-env i is seeded with seed + i, so seed + {} must be at most 2^64 - 1; got {seed}",
                n.saturating_sub(1)
            ),
        )),
    }
}

impl HsvEnvBatch {
    /// `n` sub-envs; sub-env i seeded with `seed + i`, truncating at `max_episode_steps`.
    pub fn new(
        config: EnvConfig,
        n: usize,
        seed: u64,
        max_episode_steps: u32,
        mode: AutoresetMode,
    ) -> Result<Self, SimError> {
        let max = super::contract::MAX_BATCH_SIZE;
        if n == 0 || n as u64 > max {
            return Err(SimError::invalid(
                "num_envs",
                format!("must be in [1, {max}], got {n}"),
            ));
        }
        let config = EnvConfig {
            max_episode_steps: Some(max_episode_steps),
            ..config
        };
        config.validate()?;
        check_batch_seed(seed, n)?;
        let slots = (0..n)
            .map(|i| {
                HsvEnv::new(config, batch_seed(seed, i)).map(|env| Slot {
                    env,
                    needs_reset: false,
                    final_obs: [0.0; OBS_DIM_PRIVILEGED],
                    record: StepRecord::default(),
                    error: None,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut b = Self {
            outputs: vec![StepOutput::default(); slots.len()],
            slots,
            mode,
            obs_dim: config.obs_dim(),
        };
        for (s, o) in b.slots.iter_mut().zip(b.outputs.iter_mut()) {
            s.env.write_observation(&mut o.obs);
            s.record = s.env.record();
        }
        Ok(b)
    }

    /// Number of sub-envs.
    pub fn len(&self) -> usize {
        self.slots.len()
    }
    /// Never true.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Autoreset mode.
    pub fn mode(&self) -> AutoresetMode {
        self.mode
    }
    /// The sub-envs (with each one's record of the last call).
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }
    /// The outputs of the last call, one per sub-env.
    pub fn outputs(&self) -> &[StepOutput] {
        &self.outputs
    }
    /// The scenario of sub-env `i`.
    pub fn scenario(&self, i: usize) -> Option<&Scenario> {
        self.slots.get(i).map(|s| s.env.scenario())
    }

    /// Resets every sub-env (sub-env i re-seeded with `seed + i` if a seed is given) with the
    /// same options. On error nothing changes.
    pub fn reset(&mut self, seed: Option<u64>, opts: &ScenarioOptions) -> Result<(), SimError> {
        if let Some(seed) = seed {
            check_batch_seed(seed, self.slots.len())?;
        }
        let mut next = self.slots.clone();
        let mut outs = self.outputs.clone();
        for (i, (s, o)) in next.iter_mut().zip(outs.iter_mut()).enumerate() {
            if let Some(seed) = seed {
                s.env.seed(batch_seed(seed, i));
            }
            s.env.reset(opts)?;
            s.after_reset(o);
        }
        self.slots = next;
        self.outputs = outs;
        Ok(())
    }

    /// Sets the condition set that every sub-env draws from at its next reset, autoresets
    /// included ([`HsvEnv::set_conditions`]). On error nothing changes.
    pub fn set_conditions(
        &mut self,
        conditions: super::conditions::ConditionsSpec,
    ) -> Result<(), SimError> {
        // the sub-envs share one configuration: if the first accepts it, every one does
        for s in self.slots.iter_mut() {
            s.env.set_conditions(conditions)?;
        }
        Ok(())
    }

    /// Resets sub-env i with `opts[i]` (one entry per sub-env). On error nothing changes.
    pub fn reset_each(&mut self, opts: &[ScenarioOptions]) -> Result<(), SimError> {
        if opts.len() != self.slots.len() {
            return Err(SimError::invalid(
                "options",
                format!(
                    "expected {} option sets, got {}",
                    self.slots.len(),
                    opts.len()
                ),
            ));
        }
        let mut next = self.slots.clone();
        let mut outs = self.outputs.clone();
        for ((s, out), o) in next.iter_mut().zip(outs.iter_mut()).zip(opts) {
            s.env.reset(o)?;
            s.after_reset(out);
        }
        self.slots = next;
        self.outputs = outs;
        Ok(())
    }

    /// Steps every sub-env with its row of `actions` (n×3, row-major). All actions are checked
    /// before any is applied.
    pub fn step(&mut self, actions: &[f64]) -> Result<(), SimError> {
        if actions.len() != 3 * self.slots.len() {
            return Err(SimError::invalid(
                "actions",
                format!(
                    "expected shape ({}, 3), got {} values",
                    self.slots.len(),
                    actions.len()
                ),
            ));
        }
        if let Some(k) = actions.iter().position(|a| !a.is_finite()) {
            return Err(SimError::invalid(
                "actions",
                format!("must be finite; sub-env {} has {}", k / 3, actions[k]),
            ));
        }
        let mode = self.mode;
        crate::parallel::for_each_chunk2(
            &mut self.slots,
            &mut self.outputs,
            1,
            actions,
            3,
            LANE_GROUP,
            |slots, outs, acts| {
                for ((g, o), a) in slots
                    .chunks_mut(LANE_GROUP)
                    .zip(outs.chunks_mut(LANE_GROUP))
                    .zip(acts.chunks(3 * LANE_GROUP))
                {
                    step_group(g, o, a, mode);
                }
            },
        );
        if let Some(e) = self.slots.iter_mut().find_map(|s| s.error.take()) {
            return Err(e);
        }
        Ok(())
    }
}

/// Sub-envs whose physics one call of the lane kernel advances together (a multiple of every
/// lane width of [`crate::num::SimdPath`]).
const LANE_GROUP: usize = 8;

/// One batch step of up to [`LANE_GROUP`] sub-envs: resets and checks first, then the physics of
/// every stepping sub-env in one lane call, the measured Mach and q̄ of the group in one 8-lane
/// atmosphere, then each sub-env's outputs and autoreset.
fn step_group(slots: &mut [Slot], outs: &mut [StepOutput], actions: &[f64], mode: AutoresetMode) {
    let mut jobs = [LaneJob::default(); LANE_GROUP];
    let mut which = [0usize; LANE_GROUP];
    let mut n = 0;
    for (i, (s, o)) in slots.iter_mut().zip(outs.iter_mut()).enumerate() {
        s.error = None;
        o.has_final = false;
        o.was_reset = false;
        if s.needs_reset && mode == AutoresetMode::NextStep {
            if let Err(e) = s.env.reset(&ScenarioOptions::default()) {
                s.error = Some(e);
                continue;
            }
            s.after_reset(o);
            continue;
        }
        let action = [actions[3 * i], actions[3 * i + 1], actions[3 * i + 2]];
        match s.env.write_lane_job(&action, &mut jobs[n]) {
            Ok(()) => {
                which[n] = i;
                n += 1;
            }
            Err(e) => s.error = Some(e),
        }
    }
    if n == 0 {
        return;
    }
    let mut lane_out = [LaneResult::default(); LANE_GROUP];
    lanes::step(&jobs[..n], &mut lane_out[..n]);
    // The measured Mach and q̄ of the group in one 8-lane atmosphere (padding: sub-env 0's).
    let mut airspeed = [0.0; LANE_GROUP];
    let mut altitude = [0.0; LANE_GROUP];
    for (k, (&i, lane)) in which[..n].iter().zip(&lane_out[..n]).enumerate() {
        let env = &mut slots[i].env;
        let action = [actions[3 * i], actions[3 * i + 1], actions[3 * i + 2]];
        env.finish_step_without_air_data(&action, lane);
        let air = &env.measured().air;
        (airspeed[k], altitude[k]) = (air.airspeed_m_s, air.altitude_m);
    }
    for k in n..LANE_GROUP {
        (airspeed[k], altitude[k]) = (airspeed[0], altitude[0]);
    }
    let (mach, qbar) = crate::sensors::mach_and_qbar8(airspeed, altitude);
    for (k, &i) in which[..n].iter().enumerate() {
        let s = &mut slots[i];
        let o = &mut outs[i];
        s.env.set_measured_air_data(mach[k], qbar[k]);
        s.env.write_observation(&mut o.obs);
        s.record = s.env.record();
        o.reward = s.env.reward();
        o.terminated = s.env.termination().is_some();
        o.truncated = s.env.truncated();
        let done = o.terminated || o.truncated;
        if done && mode == AutoresetMode::SameStep {
            s.final_obs = o.obs;
            o.has_final = true;
            if let Err(e) = s.env.reset(&ScenarioOptions::default()) {
                s.error = Some(e);
                continue;
            }
            s.env.write_observation(&mut o.obs);
            o.was_reset = true;
        } else {
            s.needs_reset = done;
        }
    }
}
