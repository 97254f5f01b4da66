//! A batch of [`HsvEnv`]s stepped in parallel, with Gymnasium's autoreset modes, for the native
//! vector env and the SB3 adapter. Sub-env i is an ordinary `HsvEnv` seeded with `seed + i`
//! (see [`crate::simulator::batch_seed`]); an autoreset draws its next scenario from that env's
//! own generator exactly as a single env's `reset()` without a seed does. Outputs live in
//! per-env slots (no allocation per step).
//!
//! A sub-env's [`StepRecord`] (what the full `info` reports) is built in the step only with
//! `info = "full"`; with `"minimal"` it is built on demand from the sub-env's state, which does
//! not change until its next step, except for a SAME_STEP episode end, whose record is built
//! before the autoreset replaces that state. Either way [`Slot::record`] is the same value.

use super::contract::InfoLevel;
use super::scenario::{Scenario, ScenarioOptions};
use super::{EnvConfig, HsvEnv, StepRecord};
use crate::error::SimError;
use crate::lanes::{self, LaneJob, LaneResult};
use crate::observation::OBS_DIM_PRIVILEGED;
use crate::physics::envelope::TerminationReason;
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
    /// The step's record (for SAME_STEP: of the final step, before the reset), when
    /// `record_kept`; else the env's current state gives it ([`Slot::record`]).
    record: StepRecord,
    record_kept: bool,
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
    fn new(env: HsvEnv, records: Records) -> Self {
        let mut s = Self {
            env,
            needs_reset: false,
            final_obs: [0.0; OBS_DIM_PRIVILEGED],
            record: StepRecord::default(),
            record_kept: false,
            error: None,
        };
        s.keep_record(records);
        s
    }

    /// The record of the last call (for SAME_STEP: of the episode's final step, before the
    /// autoreset).
    pub fn record(&self) -> StepRecord {
        if self.record_kept {
            self.record
        } else {
            self.env.record()
        }
    }

    /// The termination reason of [`Self::record`], without building the record.
    pub fn termination(&self) -> Option<TerminationReason> {
        if self.record_kept {
            self.record.termination
        } else {
            self.env.termination()
        }
    }

    /// ω − ω_ref (rad/s) of [`Self::record`], without building the record.
    pub fn rate_error(&self) -> [f64; 3] {
        if self.record_kept {
            self.record.rate_error
        } else {
            self.env.rate_error().into()
        }
    }

    /// The true angle error (rad) of [`Self::record`] (the attitude task), without building
    /// the record.
    pub fn angle_error(&self) -> [f64; 3] {
        if self.record_kept {
            self.record.angle_error
        } else {
            self.env.angle_error().into()
        }
    }

    /// After a step or a reset: builds the record now if `records` is [`Records::EveryStep`].
    fn keep_record(&mut self, records: Records) {
        self.record_kept = records == Records::EveryStep;
        if self.record_kept {
            self.record = self.env.record();
        }
    }

    /// Outputs of a freshly reset sub-env: its first observation and record, no reward.
    fn after_reset(&mut self, out: &mut StepOutput, records: Records) {
        self.env.write_observation(&mut out.obs);
        self.keep_record(records);
        self.needs_reset = false;
        *out = StepOutput {
            obs: out.obs,
            ..StepOutput::default()
        };
    }
}

/// When the batch builds its sub-envs' records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Records {
    /// In every step (`info = "full"`: the info dict reads all of them).
    EveryStep,
    /// On demand (`info = "minimal"`), apart from a SAME_STEP episode end's.
    OnDemand,
}

impl Records {
    fn of(level: InfoLevel) -> Self {
        match level {
            InfoLevel::Full => Records::EveryStep,
            InfoLevel::Minimal => Records::OnDemand,
        }
    }
}

/// N environments stepped together.
#[derive(Clone, Debug)]
pub struct HsvEnvBatch {
    slots: Vec<Slot>,
    outputs: Vec<StepOutput>,
    mode: AutoresetMode,
    obs_dim: usize,
    records: Records,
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
        let records = Records::of(config.info);
        let slots = (0..n)
            .map(|i| HsvEnv::new(config, batch_seed(seed, i)).map(|env| Slot::new(env, records)))
            .collect::<Result<Vec<_>, _>>()?;
        let mut b = Self {
            outputs: vec![StepOutput::default(); slots.len()],
            slots,
            mode,
            obs_dim: config.obs_dim(),
            records,
        };
        for (s, o) in b.slots.iter_mut().zip(b.outputs.iter_mut()) {
            s.env.write_observation(&mut o.obs);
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
    /// The sub-envs (with each one's record of the last call, [`Slot::record`]).
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }
    /// Every sub-env's record of the last call, borrowed: those left to be built on demand are
    /// built (and kept until the sub-env's next step).
    pub fn records(&mut self) -> Vec<&StepRecord> {
        for s in self.slots.iter_mut().filter(|s| !s.record_kept) {
            s.record = s.env.record();
            s.record_kept = true;
        }
        self.slots.iter().map(|s| &s.record).collect()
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
            s.after_reset(o, self.records);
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
        if let Some(first) = self.slots.first() {
            first.env.check_conditions(&conditions)?;
        }
        for s in self.slots.iter_mut() {
            s.env.set_checked_conditions(conditions)?;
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
            s.after_reset(out, self.records);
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
        let (mode, records) = (self.mode, self.records);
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
                    step_group(g, o, a, mode, records);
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
fn step_group(
    slots: &mut [Slot],
    outs: &mut [StepOutput],
    actions: &[f64],
    mode: AutoresetMode,
    records: Records,
) {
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
            s.after_reset(o, records);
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
        o.reward = s.env.reward();
        o.terminated = s.env.termination().is_some();
        o.truncated = s.env.truncated();
        let done = o.terminated || o.truncated;
        let same_step_end = done && mode == AutoresetMode::SameStep;
        // the reset below replaces the state the record is built from: keep it now
        s.keep_record(if same_step_end {
            Records::EveryStep
        } else {
            records
        });
        if same_step_end {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A batch built with `info = "minimal"` (records on demand) flies the `"full"` batch (records
    /// every step) bit for bit, in both autoreset modes and across episode ends (terminations by
    /// a hard-over action and truncations), and reports the same record of every sub-env after
    /// every call: the final step's for a SAME_STEP end, whether read one at a time, through
    /// [`HsvEnvBatch::records`] or field by field.
    #[test]
    fn records_on_demand_are_the_records_of_every_step() {
        for mode in [AutoresetMode::SameStep, AutoresetMode::NextStep] {
            let make = |info| {
                let cfg = EnvConfig {
                    info,
                    ..EnvConfig::default()
                };
                HsvEnvBatch::new(cfg, 12, 7, 30, mode).unwrap()
            };
            let (mut full, mut lazy) = (make(InfoLevel::Full), make(InfoLevel::Minimal));
            let (mut ends, mut terminations) = (0, 0);
            for k in 0..95 {
                let actions: Vec<f64> = (0..12 * 3)
                    .map(|j| {
                        // sub-envs 0 and 1 go hard over (they leave the envelope)
                        if j < 6 && k % 30 > 4 {
                            1.0
                        } else {
                            0.03 * (((k * 5 + j * 3) % 7) as f64 / 3.0 - 1.0)
                        }
                    })
                    .collect();
                full.step(&actions).unwrap();
                lazy.step(&actions).unwrap();
                for (i, (a, b)) in full.outputs().iter().zip(lazy.outputs()).enumerate() {
                    assert_eq!(a.obs.map(f32::to_bits), b.obs.map(f32::to_bits), "{k} {i}");
                    assert_eq!(a.reward.to_bits(), b.reward.to_bits());
                    assert_eq!(
                        (a.terminated, a.truncated, a.was_reset, a.has_final),
                        (b.terminated, b.truncated, b.was_reset, b.has_final)
                    );
                    ends += usize::from(a.terminated || a.truncated);
                    terminations += usize::from(a.terminated);
                    let (sa, sb) = (&full.slots()[i], &lazy.slots()[i]);
                    assert_eq!(
                        sa.final_obs.map(f32::to_bits),
                        sb.final_obs.map(f32::to_bits)
                    );
                    assert_eq!(sa.record(), sb.record(), "step {k}, sub-env {i}");
                    assert_eq!(sa.termination(), sb.termination());
                    assert_eq!(sa.rate_error(), sb.rate_error());
                    assert_eq!(sb.termination().is_some(), a.terminated);
                }
                if k % 3 == 0 {
                    let want: Vec<StepRecord> = full.records().into_iter().copied().collect();
                    let got: Vec<StepRecord> = lazy.records().into_iter().copied().collect();
                    assert_eq!(want, got, "step {k}");
                }
            }
            assert!(
                ends >= 12 * 3 && terminations >= 2,
                "{ends} ends, {terminations}"
            );
        }
    }
}
