//! The task of HSVCentroid-v0 (docs/benchmark.md §1): track commanded body rates for 10 s at 100 Hz
//! while the centre of mass moves unseen. [`HsvEnv`] owns a [`Simulator`], the episode's reference
//! and scenario, and computes the observation (see [`crate::observation`]) and the reward; the
//! batch of [`batch::HsvEnvBatch`] steps many of them in parallel for the native vector env.
//!
//! One file per concern: `config.rs` (the configuration), `reward.rs` (the reward, a pure
//! function), `record.rs` (what `info` reports), `contract.rs` (the keyword tables of the env and
//! the `Simulator`, exported to Python), `scenario.rs`, `conditions.rs`, `reference.rs`, and
//! `batch.rs`; this file holds the env itself.
//!
//! The reward and everything that judges the episode (envelope, `info`'s true values) use the
//! TRUE state; the observation is built from the measured state of the sensor model
//! (`sensors.rs`, docs/benchmark.md §2), which `info["measured"]` reports.
//!
//! Randomness: the env generator (seeded by `seed`) draws every scenario value not given in the
//! options (the condition set's draws included, `conditions.rs`), then a 64-bit episode seed;
//! the episode seed drives the `random` shift profile, the sensor noise and the observation
//! noise (three generators seeded from it), so a resolved scenario replays bit for bit; the
//! actuator fault and the delay come from a fourth generator seeded from it (`scenario.rs`).
//!
//! Transport delay (docs/model.md §7.1): with a delay of d control steps the virtual command
//! applied over step k is the action of step k − d, and the trim command of the reset
//! (δa = δr = 0, δe = the trim) over steps 0 … d − 1. The delay line is the simulator's
//! ([`crate::physics::command`]: delay, mixing, a stuck surface's override): the env sends it the clipped
//! action times the surface limit, and its fill command is the trim action's. The reward's
//! effort and variation terms and the observation's previous action are the action the agent
//! sent.

pub mod attitude;
pub mod batch;
pub mod conditions;
pub mod config;
pub mod contract;
pub mod record;
pub mod reference;
pub mod reward;
pub mod scenario;

pub use config::{EnvConfig, RewardWeights, MAX_EPISODE_STEPS};
pub use record::{MeasuredRecord, StepRecord};
pub use reward::{reward_terms, RewardTerms, REWARD_TERM_NAMES};

use nalgebra::Vector3;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::error::SimError;
use crate::lanes::{self, LaneJob, LaneResult};
use crate::observation::Observation;
use crate::physics::dynamics::{self, idx, StateVector};
use crate::physics::envelope::TerminationReason;
use crate::physics::vehicle::SURFACE_LIMIT_RAD;
use crate::sensors::{normal, Measured};
use crate::simulator::{SimConfig, Simulator, CONTROL_PERIOD_S};
use conditions::ConditionsSpec;
use reference::Reference;
use scenario::{Scenario, ScenarioOptions};

/// A normalised action clipped to [−1, 1] per axis (finite values outside it are clipped).
fn clipped(action: &[f64; 3]) -> Vector3<f64> {
    Vector3::from(*action).map(|x| x.clamp(-1.0, 1.0))
}

/// One HSVCentroid-v0 environment.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct HsvEnv {
    config: EnvConfig,
    rng: Xoshiro256PlusPlus,
    /// Seed of `rng` and the number of scenarios drawn from it since (each draw consumes a fixed
    /// number of values), which together pin down the generator's position.
    rng_seed: u64,
    rng_resets: u64,
    noise_rng: Xoshiro256PlusPlus,
    /// Generator of the sensor noise (seeded from the episode seed).
    sensor_rng: Xoshiro256PlusPlus,
    sim: Simulator,
    scenario: Scenario,
    reference: Reference,
    action: Vector3<f64>,
    prev_action: Vector3<f64>,
    steps: u32,
    terms: RewardTerms,
    termination: Option<TerminationReason>,
    truncated: bool,
    /// Air data and bank angle of the current state, computed once per step.
    snapshot: Snapshot,
    /// The measured state of the current step (sensor model).
    measured: Measured,
}

/// Quantities of the current state that the envelope check, the observation and the record
/// share (computed once per step).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct Snapshot {
    air: crate::physics::dynamics::AirData,
    mu_rad: f64,
}

/// Most resets [`HsvEnv::set_rng_position`] replays.
pub const MAX_RNG_REPLAY: u64 = 1 << 20;

/// Mixed into the episode seed for the observation-noise generator.
const OBS_NOISE_SEED_MIX: u64 = 0x9E37_79B9_7F4A_7C15;
/// Mixed into the episode seed for the sensor-noise generator.
const SENSOR_SEED_MIX: u64 = 0xD1B5_4A32_D192_ED03;

impl HsvEnv {
    /// A new environment whose generator is seeded with `seed`. It is reset once with no options
    /// (so that it holds a valid state), then re-seeded: its first `reset` draws exactly what a
    /// `reset` right after `seed(seed)` draws (an env never seeded flies what `reset(seed=0)`
    /// flies, and sub-env i of a batch what `reset(seed=seed + i)` flies).
    pub fn new(config: EnvConfig, seed: u64) -> Result<Self, SimError> {
        config.validate()?;
        if let ConditionsSpec::Custom(_) = config.distribution.conditions {
            let c = config
                .distribution
                .conditions_of(&config.distribution.conditions);
            scenario::check_conditions_feasible(&c)?;
        }
        let sim = Simulator::new(SimConfig {
            kappa: config.kappa,
            substeps: config.substeps,
            ..SimConfig::default()
        })?;
        let mut env = Self {
            config,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            rng_seed: seed,
            rng_resets: 0,
            noise_rng: Xoshiro256PlusPlus::seed_from_u64(0),
            sensor_rng: Xoshiro256PlusPlus::seed_from_u64(0),
            sim,
            scenario: Scenario::default(),
            reference: Reference::new(Default::default()),
            action: Vector3::zeros(),
            prev_action: Vector3::zeros(),
            steps: 0,
            terms: RewardTerms::default(),
            termination: None,
            truncated: false,
            snapshot: Snapshot::default(),
            measured: Measured::default(),
        };
        env.reset(&ScenarioOptions::default())?;
        env.seed(seed);
        Ok(env)
    }

    /// Re-seeds the env generator (the next reset draws from the new stream).
    pub fn seed(&mut self, seed: u64) {
        self.rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        self.rng_seed = seed;
        self.rng_resets = 0;
    }

    /// (seed, scenarios drawn since seeding): the position of the env generator.
    pub fn rng_position(&self) -> (u64, u64) {
        (self.rng_seed, self.rng_resets)
    }

    /// Moves the env generator to a position returned by [`Self::rng_position`] (the draws are
    /// replayed: at most [`MAX_RNG_REPLAY`] of them, about a third of a second).
    pub fn set_rng_position(&mut self, seed: u64, resets: u64) -> Result<(), SimError> {
        if resets > MAX_RNG_REPLAY {
            return Err(SimError::invalid(
                "resets",
                format!("must be at most {MAX_RNG_REPLAY} (each is replayed), got {resets}"),
            ));
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for _ in 0..resets {
            scenario::resolve(
                &ScenarioOptions::default(),
                &self.config.distribution,
                &mut rng,
            )?;
        }
        self.rng = rng;
        self.rng_seed = seed;
        self.rng_resets = resets;
        Ok(())
    }

    /// Sets the condition set that later resets draw from (when their options name none);
    /// the current episode and the generator's position are unchanged, so the episodes drawn
    /// after the change are a function of the seed, the number of resets since seeding and the
    /// new set. On error nothing changes.
    /// The set is checked as the constructor checks it: its ranges, and a trim inside the
    /// envelope at each of its corners ([`scenario::check_conditions_feasible`]).
    pub fn set_conditions(&mut self, conditions: ConditionsSpec) -> Result<(), SimError> {
        self.check_conditions(&conditions)?;
        self.set_checked_conditions(conditions)
    }

    /// `Ok` if `conditions` can replace the set of this env (see [`Self::set_conditions`]).
    pub fn check_conditions(&self, conditions: &ConditionsSpec) -> Result<(), SimError> {
        if let ConditionsSpec::Custom(_) = conditions {
            // the named sets are feasible (conditions.rs, trim_exists_on_the_corridor_grid)
            scenario::check_conditions_feasible(
                &self.config.distribution.conditions_of(conditions),
            )?;
        }
        Ok(())
    }

    /// [`Self::set_conditions`] of a set that [`Self::check_conditions`] accepted.
    pub(crate) fn set_checked_conditions(
        &mut self,
        conditions: ConditionsSpec,
    ) -> Result<(), SimError> {
        let mut config = self.config;
        config.distribution.conditions = conditions;
        config.validate()?;
        self.config = config;
        Ok(())
    }

    /// Starts an episode; values absent from `opts` are drawn. On error nothing changes.
    pub fn reset(&mut self, opts: &ScenarioOptions) -> Result<(), SimError> {
        let mut rng = self.rng.clone();
        let scenario = scenario::resolve(opts, &self.config.distribution, &mut rng)?;
        self.start(scenario)?;
        self.rng = rng;
        self.rng_resets += 1;
        Ok(())
    }

    /// Starts the episode `scenario` without touching the env generator.
    pub fn start(&mut self, scenario: Scenario) -> Result<(), SimError> {
        let cfg = SimConfig {
            kappa: self.config.kappa,
            substeps: self.config.substeps,
            shift: scenario.shift,
            uncertainty: scenario.uncertainty,
            seed: scenario.episode_seed,
            fault: scenario.fault,
            delay_steps: scenario.delay_steps,
            ..SimConfig::default()
        };
        scenario.reference.validate()?;
        self.sim.reconfigure(cfg, &scenario.initial, true)?;
        self.scenario = scenario;
        self.noise_rng =
            Xoshiro256PlusPlus::seed_from_u64(scenario.episode_seed ^ OBS_NOISE_SEED_MIX);
        self.sensor_rng =
            Xoshiro256PlusPlus::seed_from_u64(scenario.episode_seed ^ SENSOR_SEED_MIX);
        self.reference = Reference::new(scenario.reference);
        self.action = self.sim.command_rad() / SURFACE_LIMIT_RAD;
        self.prev_action = self.action;
        self.steps = 0;
        self.terms = RewardTerms::default();
        self.termination = None;
        self.truncated = false;
        self.snapshot = self.take_snapshot();
        self.measured = self.measure();
        Ok(())
    }

    /// Overwrites the plant's state with `x` and the last action with `action` (normalised), as
    /// if the episode had reached them: the model a planner builds from what it measures
    /// (the `mpc` controller). The step count, the time and the reference stay; the delay line
    /// holds `action`. On error nothing changes.
    pub fn set_plant_state(
        &mut self,
        x: StateVector,
        action: Vector3<f64>,
    ) -> Result<(), SimError> {
        if !action.iter().all(|a| a.is_finite()) {
            return Err(SimError::invalid("action", "must be finite"));
        }
        self.sim.set_state(x)?;
        let a = action.map(|v| v.clamp(-1.0, 1.0));
        self.sim.hold_delay_line(&(a * SURFACE_LIMIT_RAD))?;
        self.action = a;
        self.prev_action = a;
        self.snapshot = self.take_snapshot();
        self.termination = crate::physics::envelope::check(self.sim.state(), &self.snapshot.air);
        Ok(())
    }

    /// Checks an action without applying it.
    pub fn check_action(action: &[f64; 3]) -> Result<(), SimError> {
        if !action.iter().all(|a| a.is_finite()) {
            return Err(SimError::invalid(
                "action",
                format!("must be finite, got {action:?}"),
            ));
        }
        Ok(())
    }

    /// One control step with the normalised action [δa, δe, δr]/20° (finite values outside
    /// [-1, 1] are clipped). On error nothing changes. The physics runs in the lane kernel of
    /// [`crate::lanes`] with one active lane, exactly as a sub-env of [`batch::HsvEnvBatch`] does.
    pub fn step(&mut self, action: &[f64; 3]) -> Result<(), SimError> {
        let job = self.lane_job(action)?;
        let mut out = [LaneResult::default()];
        lanes::step(std::slice::from_ref(&job), &mut out);
        self.finish_step(action, &out[0]);
        Ok(())
    }

    /// The physics of the step with `action` as a lane job (checked, nothing changes).
    pub fn lane_job(&self, action: &[f64; 3]) -> Result<LaneJob, SimError> {
        let mut job = LaneJob::default();
        self.write_lane_job(action, &mut job)?;
        Ok(job)
    }

    /// [`Self::lane_job`] written into `job` in place; on error `job` is unchanged.
    pub fn write_lane_job(&self, action: &[f64; 3], job: &mut LaneJob) -> Result<(), SimError> {
        Self::check_action(action)?;
        self.sim
            .write_lane_job(&(clipped(action) * SURFACE_LIMIT_RAD), job)
    }

    /// Completes the step with `action` whose physics the lane kernel ran from
    /// [`Self::lane_job`]: time, reference, measured state, envelope, reward.
    pub fn finish_step(&mut self, action: &[f64; 3], lane: &LaneResult) {
        self.finish_step_without_air_data(action, lane);
        self.measured.fill_air_data();
    }

    /// [`Self::finish_step`] with the measured Mach and q̄ left zero: a batch computes those of
    /// its sub-envs in lanes ([`crate::sensors::mach_and_qbar8`]) and sets them with
    /// [`Self::set_measured_air_data`] before it reads the observation.
    pub fn finish_step_without_air_data(&mut self, action: &[f64; 3], lane: &LaneResult) {
        self.finish_plant_step(action, lane);
        self.measured = self.measure_without_air_data();
        self.terms = self.reward_terms();
    }

    /// The part of [`Self::finish_step`] that the plant's future depends on: the simulator, the
    /// delay line, the step count, the reference, the actions, the air data, the envelope and
    /// the time limit. The measured state (and its noise generator) and the reward terms are
    /// left as they were: a copy of the plant stepped this way (the planner of
    /// [`crate::planner`]) flies the true states that [`Self::step`] would, bit for bit.
    pub fn finish_plant_step(&mut self, action: &[f64; 3], lane: &LaneResult) {
        let a = clipped(action);
        let t_prev = self.sim.time();
        self.sim.finish_lane_step(&(a * SURFACE_LIMIT_RAD), &lane.x);
        self.steps += 1;
        self.reference.advance(t_prev, self.sim.time());
        self.prev_action = self.action;
        self.action = a;
        self.snapshot = Snapshot {
            air: lane.air,
            mu_rad: lane.mu_rad,
        };
        self.termination = crate::physics::envelope::check(self.sim.state(), &self.snapshot.air);
        // Like Gymnasium's TimeLimit: the step that reaches the limit is truncated, whether or
        // not it also left the envelope.
        self.truncated = self
            .config
            .max_episode_steps
            .is_some_and(|m| self.steps >= m);
    }

    fn reward_terms(&self) -> RewardTerms {
        let error = match self.task() {
            attitude::Task::Rate => self.rate_error(),
            // the weighted angle error (rad) in the place of the rate error (docs/attitude.md)
            attitude::Task::Attitude => attitude::weighted(&self.angle_error()),
        };
        reward_terms(
            &self.config.reward,
            &error,
            &self.action,
            &self.prev_action,
            self.termination.is_some(),
        )
    }

    fn take_snapshot(&self) -> Snapshot {
        let (air, mu_rad) = self.sim.air_data_and_bank();
        Snapshot { air, mu_rad }
    }

    /// The measured state of the current state (draws the step's sensor noise).
    fn measure(&mut self) -> Measured {
        let mut m = self.measure_without_air_data();
        m.fill_air_data();
        m
    }

    /// [`Self::measure`] with M_m and q̄_m left zero.
    fn measure_without_air_data(&mut self) -> Measured {
        let omega = dynamics::block3(self.sim.state(), idx::OMEGA);
        self.scenario.sensors.measure_without_air_data(
            &omega,
            &self.snapshot.air,
            self.snapshot.mu_rad,
            &mut self.sensor_rng,
        )
    }

    /// Sets the measured Mach and q̄ (Pa) of the current step (those
    /// [`crate::sensors::mach_and_qbar8`] gives for the measured V and h), after
    /// [`Self::finish_step_without_air_data`].
    pub fn set_measured_air_data(&mut self, mach: f64, qbar_pa: f64) {
        self.measured.air.mach = mach;
        self.measured.air.qbar_pa = qbar_pa;
    }

    /// The measured state of the current step.
    pub fn measured(&self) -> &Measured {
        &self.measured
    }

    /// The observation (physical units, from the measured state, without `obs_noise`). On the
    /// attitude task the reference entries hold the angle reference, its rate and the measured
    /// angle error (docs/attitude.md).
    pub fn observation(&self) -> Observation {
        let shift = self.config.observe_shift.then(|| self.sim.shift_b());
        let delta = dynamics::block3(self.sim.state(), idx::DELTA);
        match self.task() {
            attitude::Task::Rate => Observation::from_measured(
                &self.measured,
                delta,
                self.reference.value(),
                self.reference.rate(),
                self.action,
                shift,
            ),
            attitude::Task::Attitude => {
                let (angle_ref, angle_ref_dot) = self.angle_reference();
                let mut o = Observation::from_measured(
                    &self.measured,
                    delta,
                    angle_ref,
                    angle_ref_dot,
                    self.action,
                    shift,
                );
                o.rate_error = self.measured_angle_error();
                o
            }
        }
    }

    /// The task of this env.
    pub fn task(&self) -> attitude::Task {
        self.config.distribution.task
    }

    /// [α_ref, β_ref, μ_ref] (rad) and their rates (rad/s) now (zeros on the rate task).
    pub fn angle_reference(&self) -> (Vector3<f64>, Vector3<f64>) {
        match self.scenario.attitude {
            Some(a) => a.value(self.time(), self.scenario.initial_angles_deg),
            None => (Vector3::zeros(), Vector3::zeros()),
        }
    }

    /// The true [α, β, μ] (rad).
    pub fn angles(&self) -> Vector3<f64> {
        let a = &self.snapshot.air;
        Vector3::new(a.alpha_rad, a.beta_rad, self.snapshot.mu_rad)
    }

    /// The plant's true flight-path angle γ and wind-frame turn rates q_w, r_w (docs/model.md
    /// §6.3) at its current state: γ of the state, and the q_w, r_w for which §6.3's
    /// α̇ = q − tanβ p_s − q_w/cosβ and β̇ = −r_s + r_w are the plant's own α̇ and β̇
    /// (`dynamics::wind_axis_rates_chain_rule` of the true ẋ: the true forces, shift, model
    /// errors and fault), q_w = cosβ (q − tanβ p_s − α̇), r_w = β̇ + r_s. Privileged: the
    /// attitude oracle's kinematic inversion reads them (`crate::planner`).
    pub fn turn_rates(&self) -> attitude::TurnRates {
        use crate::physics::dynamics::{self, idx};
        let x = self.sim.state();
        let rates = dynamics::wind_axis_rates_chain_rule(x, &self.sim.derivative());
        let (_, alpha, beta, _, gamma, _) = dynamics::wind_axis_angles(x);
        let w = dynamics::block3(x, idx::OMEGA);
        let (sa, ca) = alpha.sin_cos();
        let p_s = w.x * ca + w.z * sa;
        let r_s = -w.x * sa + w.z * ca;
        attitude::TurnRates {
            gamma,
            q_w: beta.cos() * (w.y - beta.tan() * p_s - rates.alpha_dot),
            r_w: rates.beta_dot + r_s,
        }
    }

    /// The true angle error [α − α_ref, β − β_ref, wrap(μ − μ_ref)] (rad) (the attitude task's
    /// metrics and reward).
    pub fn angle_error(&self) -> Vector3<f64> {
        attitude::angle_error(&self.angles(), &self.angle_reference().0)
    }

    /// The measured angle error (rad) (the observation's).
    pub fn measured_angle_error(&self) -> Vector3<f64> {
        let a = &self.measured.air;
        let m = Vector3::new(a.alpha_rad, a.beta_rad, a.mu_rad);
        attitude::angle_error(&m, &self.angle_reference().0)
    }

    /// Writes the float32 observation (with noise, if configured) into `out` (length obs_dim).
    /// Draws noise from the episode generator: call once per step.
    pub fn write_observation(&mut self, out: &mut [f32]) {
        match self.task() {
            attitude::Task::Rate => self.observation().encode(out),
            attitude::Task::Attitude => self
                .observation()
                .encode_by(&attitude::ATTITUDE_OBS_SCALES, out),
        }
        let n = self.config.obs_dim();
        if self.config.obs_noise.iter().take(n).any(|s| *s > 0.0) {
            for (i, o) in out.iter_mut().enumerate().take(n) {
                let s = self.config.obs_noise[i];
                if s > 0.0 {
                    let v = *o as f64 + s * normal(&mut self.noise_rng);
                    let b = crate::observation::OBS_BOUND as f64;
                    *o = v.clamp(-b, b) as f32;
                }
            }
        }
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }
    /// The simulator.
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }
    /// The resolved scenario of the current episode.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// Steps since reset.
    pub fn elapsed_steps(&self) -> u32 {
        self.steps
    }
    /// t (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * CONTROL_PERIOD_S
    }
    /// The last step's reward terms.
    pub fn terms(&self) -> &RewardTerms {
        &self.terms
    }
    /// The last step's reward.
    pub fn reward(&self) -> f64 {
        self.terms.total()
    }
    /// Why the episode ended, if it left the envelope.
    pub fn termination(&self) -> Option<TerminationReason> {
        self.termination
    }
    /// Whether the episode hit `max_episode_steps` (also when it terminated on that step).
    pub fn truncated(&self) -> bool {
        self.truncated
    }
    /// ω (rad/s).
    pub fn rate(&self) -> Vector3<f64> {
        dynamics::block3(self.sim.state(), idx::OMEGA)
    }
    /// ω_ref (rad/s).
    pub fn rate_ref(&self) -> Vector3<f64> {
        self.reference.value()
    }
    /// ω̇_ref (rad/s²).
    pub fn rate_ref_derivative(&self) -> Vector3<f64> {
        self.reference.rate()
    }
    /// ω − ω_ref (rad/s).
    pub fn rate_error(&self) -> Vector3<f64> {
        self.rate() - self.reference.value()
    }
    /// Applied (clipped) action of the last step, or the trim at reset.
    pub fn action(&self) -> Vector3<f64> {
        self.action
    }
    /// The truth of the plant for the coming step (the shift and I_C it will hold, the
    /// episode's model errors, mass and thrust): the one accessor the oracle of
    /// docs/benchmark.md §4 reads; no controller sees it through the observation.
    pub fn truth(&self) -> crate::truth::PlantTruth {
        let v = self.sim.vehicle();
        crate::truth::PlantTruth {
            shift_b: self.sim.shift_b(),
            inertia_c: self.sim.inertia_c(),
            uncertainty: self.sim.config().uncertainty,
            mass_kg: v.mass_kg,
            thrust_n: v.thrust_n,
            effectiveness: self.sim.actuator_hold().effectiveness,
            stuck: {
                let f = self.sim.fault();
                let mut stuck = [false; 3];
                if f.active() && f.spec().kind == crate::physics::fault::FaultKind::Stuck {
                    stuck[f.spec().surface.index()] = true;
                }
                stuck
            },
        }
    }
}

impl crate::snapshot::Consistent for HsvEnv {
    /// The configuration's bounds (as [`HsvEnv::new`]), a consistent simulator whose
    /// configuration (fault included) is the env's and the scenario's, a valid scenario (delay
    /// included) and reference, a step counter equal to the simulator's (it may pass the episode
    /// limit: an env stepped after truncation), the truncation flag that counter gives, finite
    /// actions in [−1, 1] (the delay line's too) and finite reward terms.
    fn check_consistent(&self) -> Result<(), SimError> {
        use crate::snapshot::check_finite;
        self.config.validate()?;
        self.sim.check_consistent()?;
        let sc = &self.scenario;
        let c = self.sim.config();
        let same = c.kappa.to_bits() == self.config.kappa.to_bits()
            && c.substeps == self.config.substeps
            && c.shift == sc.shift
            && c.uncertainty == sc.uncertainty
            && c.seed == sc.episode_seed
            && c.fault == sc.fault
            && c.delay_steps == sc.delay_steps;
        if !same {
            return Err(SimError::invalid(
                "sim",
                "the simulator's configuration is not the env's and the scenario's",
            ));
        }
        sc.initial.validate()?;
        sc.sensors.validate()?;
        crate::physics::fault::validate_delay(sc.delay_steps)?;
        self.reference.check_consistent()?;
        if *self.reference.spec() != sc.reference {
            return Err(SimError::invalid(
                "reference",
                "does not follow the scenario's reference",
            ));
        }
        if u64::from(self.steps) != self.sim.step_index() {
            return Err(SimError::invalid(
                "steps",
                format!(
                    "{} steps, but the simulator took {}",
                    self.steps,
                    self.sim.step_index()
                ),
            ));
        }
        let truncated = self
            .config
            .max_episode_steps
            .is_some_and(|m| self.steps >= m);
        if self.truncated != truncated {
            return Err(SimError::invalid(
                "truncated",
                "disagrees with the step counter",
            ));
        }
        let actions = self.action.iter().chain(self.prev_action.iter());
        if !actions.clone().all(|a| a.abs() <= 1.0) {
            return Err(SimError::invalid("action", "must be finite, in [-1, 1]"));
        }
        check_finite("action", actions)?;
        // the delay line: every sent action and the trim command, as step() and start() write
        let line = self.sim.delay_line().commands();
        if !line
            .flat_map(|a| a.iter())
            .all(|a| a.abs() <= SURFACE_LIMIT_RAD)
        {
            return Err(SimError::invalid(
                "sent",
                "the delay line's commands must be finite, within the surface limit",
            ));
        }
        check_finite("reward_terms", self.terms.as_array().iter())?;
        if self.rng_resets > 1 << 62 {
            return Err(SimError::invalid("rng_resets", "out of range"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEG: f64 = std::f64::consts::PI / 180.0;
    use crate::physics::atmosphere;
    use conditions::ConditionSet;

    fn env(set: ConditionSet, seed: u64) -> HsvEnv {
        let mut config = EnvConfig::default();
        config.distribution.conditions = ConditionsSpec::Named(set);
        HsvEnv::new(config, seed).unwrap()
    }

    /// The observation agrees with a measurement computed here, independently, from the true
    /// state: the same generator (episode seed ^ SENSOR_SEED_MIX), Box–Muller written out, and
    /// Mach and q̄ from the nominal USSA-76 at the measured altitude.
    #[test]
    fn sensor_model_against_an_independent_computation() {
        let mut e = env(ConditionSet::Realistic, 11);
        let sc = *e.scenario();
        assert_eq!(
            sc.conditions,
            ConditionsSpec::Named(ConditionSet::Realistic)
        );
        assert!(sc.sensors.rate_noise_deg_s == 0.02 && sc.sensors.rate_bias_deg_s != [0.0; 3]);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(sc.episode_seed ^ SENSOR_SEED_MIX);
        let mut draw = || {
            let u1: f64 = 1.0 - rand::Rng::random::<f64>(&mut rng);
            let u2: f64 = rand::Rng::random::<f64>(&mut rng);
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        let s = sc.sensors;
        for k in 0..50 {
            if k > 0 {
                e.step(&[0.01, -0.02, 0.0]).unwrap();
            }
            let x = *e.simulator().state();
            let vel = dynamics::block3(&x, idx::VEL);
            let v = vel.norm();
            let alpha = vel.z.atan2(vel.x);
            let beta = (vel.y / v).asin();
            let h = -x[idx::POS + 2];
            let (_, _, _, mu, _, _) = dynamics::wind_axis_angles(&x);
            let n: Vec<f64> = (0..8).map(|_| draw()).collect();
            let w = dynamics::block3(&x, idx::OMEGA);
            let o = e.observation();
            for i in 0..3 {
                let want = w[i] + s.rate_bias_deg_s[i] * DEG + s.rate_noise_deg_s * DEG * n[i];
                assert!((o.omega_b[i] - want).abs() < 1e-15, "step {k} axis {i}");
                let err = want - e.rate_ref()[i];
                assert!((o.rate_error[i] - err).abs() < 1e-15);
            }
            let sa = s.angle_noise_deg * DEG;
            assert!((o.air.alpha_rad - (alpha + sa * n[3])).abs() < 1e-12);
            assert!((o.air.beta_rad - (beta + sa * n[4])).abs() < 1e-12);
            assert!((o.air.mu_rad - (mu + sa * n[5])).abs() < 1e-12);
            let vm = v + s.airspeed_noise_m_s * n[6];
            let hm = h + s.altitude_noise_m * n[7];
            assert!((o.air.airspeed_m_s - vm).abs() < 1e-9 && (o.air.altitude_m - hm).abs() < 1e-9);
            let atm = atmosphere::ussa76(hm);
            assert!((o.air.mach / (vm / atm.speed_of_sound_m_s) - 1.0).abs() < 1e-12);
            assert!((o.air.qbar_pa / (0.5 * atm.density_kg_m3 * vm * vm) - 1.0).abs() < 1e-12);
            // the record keeps the truth next to the measurement
            let r = e.record();
            assert_eq!(r.rate, <[f64; 3]>::from(w));
            assert_eq!(r.measured.rate, <[f64; 3]>::from(o.omega_b));
            assert_eq!(r.rate_error, <[f64; 3]>::from(w - e.rate_ref()));
        }
    }

    #[test]
    fn ideal_observation_is_the_true_state() {
        let e = env(ConditionSet::Ideal, 5);
        let sc = e.scenario();
        assert_eq!(sc.initial.altitude_m, 33_000.0);
        assert_eq!(sc.initial.airspeed_m_s, 4590.0);
        assert_eq!(
            sc.uncertainty,
            crate::physics::dynamics::Uncertainty::default()
        );
        let o = e.observation();
        let t = Observation::of_state(
            e.simulator().state(),
            &e.simulator().air_data(),
            dynamics::wind_axis_angles(e.simulator().state()).3,
            e.rate_ref(),
            e.reference.rate(),
            e.action(),
            None,
        );
        assert_eq!(o, t);
    }

    fn thin_air() -> ConditionsSpec {
        let c = conditions::Conditions {
            altitude_m: [26_000.0, 43_000.0],
            ..conditions::Conditions::realistic()
        }
        .with_altitude_weights(&[[38_000.0, 43_000.0, 1.0]]);
        ConditionsSpec::Custom(c)
    }

    #[test]
    fn set_conditions_changes_later_episodes_only_and_deterministically() {
        let mut a = env(ConditionSet::Realistic, 4);
        for _ in 0..3 {
            a.reset(&ScenarioOptions::default()).unwrap();
        }
        let current = *a.scenario();
        a.set_conditions(thin_air()).unwrap();
        assert_eq!(*a.scenario(), current);
        assert_eq!(a.rng_position(), (4, 3));
        // an env built on the custom set, at the same generator position, draws the same
        let mut config = EnvConfig::default();
        config.distribution.conditions = thin_air();
        let mut b = HsvEnv::new(config, 4).unwrap();
        b.set_rng_position(4, 3).unwrap();
        for _ in 0..20 {
            a.reset(&ScenarioOptions::default()).unwrap();
            b.reset(&ScenarioOptions::default()).unwrap();
            assert_eq!(a.scenario(), b.scenario());
            let h = a.scenario().initial.altitude_m;
            assert!((38_000.0..=43_000.0).contains(&h), "{h}");
            assert_eq!(a.scenario().conditions, thin_air());
        }
        // a bad set changes nothing
        let mut bad = conditions::Conditions::realistic();
        bad.altitude_m = [1.0, 2.0];
        let before = a.config().distribution;
        assert!(a.set_conditions(ConditionsSpec::Custom(bad)).is_err());
        assert_eq!(a.config().distribution, before);
    }

    #[test]
    fn custom_scenario_replays_bit_for_bit() {
        let mut config = EnvConfig::default();
        config.distribution.conditions = thin_air();
        let mut a = HsvEnv::new(config, 8).unwrap();
        a.reset(&ScenarioOptions::default()).unwrap();
        let opts = a.scenario().to_options();
        let mut b = env(ConditionSet::Ideal, 1);
        b.reset(&opts).unwrap();
        assert_eq!(a.scenario(), b.scenario());
        for _ in 0..100 {
            a.step(&[0.01, 0.0, -0.01]).unwrap();
            b.step(&[0.01, 0.0, -0.01]).unwrap();
            assert_eq!(a.record(), b.record());
        }
    }

    #[test]
    fn realistic_scenario_replays_bit_for_bit() {
        let mut a = env(ConditionSet::Realistic, 21);
        a.reset(&ScenarioOptions::default()).unwrap();
        let opts = a.scenario().to_options();
        let mut b = env(ConditionSet::Ideal, 999);
        b.reset(&opts).unwrap();
        assert_eq!(a.scenario(), b.scenario());
        for _ in 0..200 {
            a.step(&[0.0, 0.01, 0.0]).unwrap();
            b.step(&[0.0, 0.01, 0.0]).unwrap();
            assert_eq!(a.observation(), b.observation());
            assert_eq!(a.record(), b.record());
        }
    }

    fn attitude_env(seed: u64) -> HsvEnv {
        let mut config = EnvConfig::default();
        config.distribution.task = attitude::Task::Attitude;
        HsvEnv::new(config, seed).unwrap()
    }

    /// The attitude task draws the rate task's episodes from the env generator (the same
    /// shift, conditions and episode seed), with a zero rate reference and its own angle
    /// reference, and replays bit for bit from its options.
    #[test]
    fn attitude_task_shares_the_rate_task_stream_and_replays() {
        let mut r = env(ConditionSet::Realistic, 17);
        let mut a = attitude_env(17);
        for _ in 0..20 {
            r.reset(&ScenarioOptions::default()).unwrap();
            a.reset(&ScenarioOptions::default()).unwrap();
            let (sr, sa) = (r.scenario(), a.scenario());
            assert_eq!(sr.shift, sa.shift);
            assert_eq!(sr.initial, sa.initial);
            assert_eq!(sr.episode_seed, sa.episode_seed);
            assert_eq!(sr.sensors, sa.sensors);
            assert!(sr.attitude.is_none());
            assert_eq!(sa.reference.kind, reference::ReferenceKind::Zero);
            let spec = sa.attitude.unwrap();
            spec.check_alpha_range(sa.initial_angles_deg[0]).unwrap();
        }
        let opts = a.scenario().to_options();
        let mut b = attitude_env(999);
        b.reset(&opts).unwrap();
        assert_eq!(a.scenario(), b.scenario());
        let (mut oa, mut ob) = ([0.0f32; 25], [0.0f32; 25]);
        for k in 0..300 {
            let u = [0.01 * (k as f64 * 0.1).sin(), -0.02, 0.005];
            a.step(&u).unwrap();
            b.step(&u).unwrap();
            a.write_observation(&mut oa);
            b.write_observation(&mut ob);
            assert_eq!(oa, ob);
            assert_eq!(a.record(), b.record());
            assert_eq!(a.reward().to_bits(), b.reward().to_bits());
        }
        // an attitude reference on the rate task, a rate reference on the attitude task: refused
        let o = ScenarioOptions {
            attitude: attitude::AttitudeOptions {
                kind: Some(attitude::AttitudeKind::Step),
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(r.reset(&o).is_err());
        let o = ScenarioOptions {
            reference: scenario::ReferenceOptions {
                kind: Some(reference::ReferenceKind::Sine),
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(a.reset(&o).is_err());
    }

    /// The attitude observation holds the angle reference, its rate and the measured angle
    /// error at 3–11, in the attitude scales; the record the true error.
    #[test]
    fn attitude_observation_holds_the_angle_reference_and_error() {
        let mut e = attitude_env(4);
        let o = ScenarioOptions {
            attitude: attitude::AttitudeOptions {
                kind: Some(attitude::AttitudeKind::Step),
                amplitude_deg: Some([1.0, 0.2, 10.0]),
                times_s: Some([0.05, 3.0, 3.0]),
                levels: Some([1.0, 1.0, 1.0]),
                frequency_hz: None,
            },
            ..Default::default()
        };
        e.reset(&o).unwrap();
        let mut out = [0.0f32; 25];
        for _ in 0..20 {
            e.step(&[0.0, 0.0, 0.0]).unwrap();
        }
        e.write_observation(&mut out);
        let d = Observation::decode_by(&out, &attitude::ATTITUDE_OBS_SCALES);
        let (r, rd) = e.angle_reference();
        for i in 0..3 {
            assert!(
                (d.omega_ref[i] - r[i]).abs() < 1e-6 * r[i].abs().max(1e-3),
                "{i}"
            );
            assert!((d.omega_ref_dot[i] - rd[i]).abs() < 1e-6, "{i}");
            let m = e.measured_angle_error()[i];
            assert!(
                (d.rate_error[i] - m).abs() < 1e-6 * m.abs().max(1e-2),
                "{i}"
            );
        }
        let t = e.time();
        let alpha0 = e.scenario().initial_angles_deg[0];
        let want = (alpha0 + 1.0 * (1.0 - (-(t - 0.05) / 0.5f64).exp())) * DEG;
        assert!((r.x - want).abs() < 1e-12);
        let rec = e.record();
        assert_eq!(rec.angle_error, <[f64; 3]>::from(e.angle_error()));
        assert!(rec.angle_error[0] < 0.0, "alpha lags its stepped reference");
    }
}
