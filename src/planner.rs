//! The receding-horizon planner of docs/benchmark.md §4: the `oracle` floor when it plans on a
//! copy of the plant it flies.
//!
//! At control step k the planner holds a plan of H normalised actions u_k … u_{k+H−1} (the last
//! plan, shifted by one step) and improves it by damped Gauss–Newton over move-blocked
//! corrections: the horizon is cut into blocks of lengths [`PlannerConfig::blocks`], and the
//! correction Δ_b of block b is added to every action of the block, u_t = clip(ū_t + Δ_{b(t)}).
//! The objective is the benchmark's own, over the horizon (docs/benchmark.md §4):
//!
//! ```text
//! J(u) = Σ_t |ω(t+1) − ω_ref(t+1)|²   (°/s, true rates)
//!      + w_u Σ_t |u_t|² + w_Δu Σ_t |u_t − u_{t−1}|²
//!      + w_env Σ_t [soft margins of α, β and |ω| inside the envelope of docs/model.md §8]²
//! ```
//!
//! Each rollout clones the env ([`HsvEnv`], the whole truth: true state and actuators, the
//! shift's law and its future jumps, the model errors, the fault, the delay line with the
//! commands still in it, the reference's future) and steps it with the one physics source; the
//! clones of one iteration (the base plan, one per correction variable for the forward-difference
//! Jacobian, the line-search candidates) are stepped together in the SIMD lanes of
//! [`crate::lanes`], so a prediction is bit for bit the plant's own next state. A rollout that
//! leaves the envelope stops there and keeps its last residuals (weighted by
//! [`TERMINATION_WEIGHT`]) for the rest of the horizon; steps past the episode's end cost nothing.
//! The first action of the best plan is applied; the plan is then shifted for the next step
//! (warm start). Everything is deterministic: the same env gives the same action.
//!
//! On the attitude task (docs/attitude.md) the objective is that task's own, seen through the
//! kinematics of docs/model.md §6.3 ([`Objective::Angles`], [`AngleLoop`]): ω_ref(t) is the rate
//! command of a proportional outer loop, ω_cmd = M⁻¹(ẋ_ref − k e) clamped to
//! [`PlannerConfig::outer_rate_limit_deg_s`], from the true angles and the true future angle
//! reference at each step of the rollout, inverted at the plant's true γ, q_w and r_w
//! ([`crate::env::HsvEnv::turn_rates`], read at the step's start and held over the horizon), so
//! that driving ω to it drives the angle errors e to zero at the rates k; J gains the weighted
//! angle error itself,
//!
//! ```text
//! J_att(u) = J(u) + w_a Σ_t |w ⊙ e(t+1)|²   (deg, w = 1, 4, 0.25 for α, β, μ)
//! ```
//!
//! over the horizon of [`PlannerConfig::angle_blocks`], and the plans are flown around the rate
//! feedback of [`PlannerConfig::angle_feedback_gain`] (each rollout a two-loop controller on the
//! true plant whose corrections the planner optimises). These settings are read on the
//! attitude task only: the rate task's plans are those of the settings above, bit for bit.

// Rollout loops index the sequences, the clones and their flags by the same step or rollout.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};

use crate::env::HsvEnv;
use crate::error::SimError;
use crate::lanes::{self, LaneJob, LaneResult};
use crate::physics::envelope::{ALPHA_MAX_RAD, ALPHA_MIN_RAD, BETA_MAX_RAD, RATE_MAX_RAD_S};
use crate::physics::vehicle::SURFACE_LIMIT_RAD;
use crate::simulator::CONTROL_PERIOD_S;

/// Name of the planner with privileged information, the `oracle` floor (docs/benchmark.md §4).
pub const ORACLE_NAME: &str = "oracle";

const DEG: f64 = std::f64::consts::PI / 180.0;
/// Residuals per horizon step: rate error (3), effort (3), variation (3), envelope (3).
const RESIDUALS_PER_STEP: usize = 12;
/// Residuals per horizon step on the attitude task: those of the rate task, then the weighted
/// angle error (3).
const ANGLE_RESIDUALS_PER_STEP: usize = RESIDUALS_PER_STEP + 3;
/// Factor on the frozen residuals of a rollout that left the envelope (per remaining step).
pub const TERMINATION_WEIGHT: f64 = 10.0;
/// Largest horizon (control steps).
pub const MAX_HORIZON: usize = 200;
/// What a rollout tracks: the objective of the env's task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// The rate reference ω_ref (the rate task's).
    Rates,
    /// The rate command of a proportional outer loop on the true angles and the true angle
    /// reference ([`AngleLoop`]), and the weighted angle error itself (the attitude task's).
    Angles,
}

impl Objective {
    /// The objective of `env`'s task.
    pub fn of(env: &HsvEnv) -> Self {
        match env.task() {
            crate::env::attitude::Task::Rate => Self::Rates,
            crate::env::attitude::Task::Attitude => Self::Angles,
        }
    }
}

/// The planner's settings (docs/benchmark.md §4; a snapshot without a field reads its default).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct PlannerConfig {
    /// Move blocks: lengths (control steps) whose sum is the horizon H.
    pub blocks: Vec<usize>,
    /// The move blocks while a surface is stuck or weakened below [`Self::weak_effectiveness`]
    /// (the plant's truth): two surfaces (or a weak third) are left for three axes, and only a
    /// horizon that sees the sideslip and α build up can trade the axes.
    pub stuck_blocks: Vec<usize>,
    /// The effectiveness λ (docs/model.md §7.1) below which a damaged surface (the plant's truth)
    /// also gets [`Self::stuck_blocks`]: a badly weakened elevon leaves the same trade of the
    /// axes as a stuck one (0: only a stuck surface does).
    pub weak_effectiveness: f64,
    /// Gauss–Newton iterations per control step.
    pub iterations: u32,
    /// Forward-difference step on a normalised action.
    pub fd_step: f64,
    /// Weight w_u of the effort term (per normalised action squared).
    pub effort_weight: f64,
    /// Weight w_Δu of the variation term.
    pub variation_weight: f64,
    /// Weight w_env of the envelope margins (per degree, or °/s, squared).
    pub envelope_weight: f64,
    /// Margin (deg) kept inside the α and β limits, and (°/s) inside the rate limit.
    pub envelope_margin_deg: f64,
    /// Levenberg–Marquardt damping μ (relative to the diagonal of JᵀJ, plus μ·1e-6 absolute).
    pub damping: f64,
    /// Steps whose tracking error carries its full weight; past them the tracking, effort and
    /// variation terms carry [`Self::tail_weight`] and the envelope margins keep theirs (a
    /// terminal cost that sees the slow modes without chasing far open-loop errors).
    pub tracking_horizon: usize,
    /// Weight of the tracking, effort and variation terms past [`Self::tracking_horizon`].
    pub tail_weight: f64,
    /// Bandwidth k (1/s) of the stabilising rate feedback the plan is flown around:
    /// u_t = clip(ū_t + k G⁻¹ (ω_ref − ω) / 20°), G of the nominal model at the step's start
    /// (0: open-loop plans).
    pub feedback_gain: f64,
    /// Whether the feedback also carries the reference's feedforward G⁻¹ ω̇_ref / 20°.
    pub feedforward: bool,
    /// Dead band (°/s) of the tracking error past [`Self::tracking_horizon`]: there only the
    /// part of |e| beyond it costs, so the tail sees a diverging mode, not the fine tracking.
    pub tail_deadband_deg_s: f64,
    /// Attitude task ([`Objective::Angles`]): gains k (1/s) per axis [α, β, μ] of the outer
    /// loop whose rate command ω_cmd the rollouts track.
    pub outer_gains: [f64; 3],
    /// Attitude task: the largest |p|, |q|, |r| (°/s) that outer loop commands.
    pub outer_rate_limit_deg_s: [f64; 3],
    /// Attitude task: whether that loop inverts the kinematics of docs/model.md §6.3 at the
    /// plant's true γ, q_w and r_w ([`HsvEnv::turn_rates`], privileged) or at zero.
    pub turn_rates: bool,
    /// Attitude task: weight of the weighted angle error |w ⊙ e|² (deg², w of
    /// `crate::env::attitude::ANGLE_ERROR_WEIGHTS`) at each step of the rollout, beside the
    /// rate command's tracking error.
    pub angle_weight: f64,
    /// Attitude task: the move blocks in the place of [`Self::blocks`] (empty: the same).
    pub angle_blocks: Vec<usize>,
    /// Attitude task: the bandwidth (1/s) of the rate feedback in the place of
    /// [`Self::feedback_gain`]: the rollouts fly their plans around it, each a two-loop
    /// controller on the true plant whose corrections the planner optimises.
    pub angle_feedback_gain: f64,
}

fn default_outer_gains() -> [f64; 3] {
    crate::env::attitude::PLANNER_OUTER_GAINS
}

fn default_outer_rate_limit() -> [f64; 3] {
    crate::env::attitude::PLANNER_RATE_LIMIT_RAD_S.map(|v| v / DEG)
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            blocks: vec![1, 2, 3, 5, 9],
            stuck_blocks: vec![1, 2, 3, 5, 9, 15, 25, 40, 50],
            weak_effectiveness: 0.5,
            iterations: 3,
            fd_step: 1e-3,
            effort_weight: 1e-2,
            variation_weight: 1e-1,
            envelope_weight: 100.0,
            envelope_margin_deg: 2.0,
            damping: 1e-3,
            tracking_horizon: 20,
            tail_weight: 1.0,
            feedback_gain: 0.0,
            feedforward: false,
            tail_deadband_deg_s: 0.0,
            outer_gains: default_outer_gains(),
            outer_rate_limit_deg_s: default_outer_rate_limit(),
            turn_rates: true,
            angle_weight: 4.0,
            angle_blocks: vec![1, 2, 3, 5, 9, 20],
            angle_feedback_gain: 10.0,
        }
    }
}

impl PlannerConfig {
    /// The horizon H (control steps) of the blocks in use.
    pub fn horizon(&self) -> usize {
        self.blocks.iter().sum()
    }

    /// The longest horizon (control steps) the planner may use.
    pub fn max_horizon(&self) -> usize {
        let angle: usize = self.angle_blocks.iter().sum();
        self.horizon()
            .max(self.stuck_blocks.iter().sum())
            .max(angle)
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SimError> {
        for (key, blocks) in [
            ("blocks", &self.blocks),
            ("stuck_blocks", &self.stuck_blocks),
            ("angle_blocks", &self.angle_blocks),
        ] {
            let empty_ok = key == "angle_blocks" && blocks.is_empty();
            if !empty_ok && (blocks.is_empty() || blocks.contains(&0) || blocks.len() > MAX_HORIZON)
            {
                return Err(SimError::invalid(
                    key,
                    "expected a non-empty list of block lengths >= 1",
                ));
            }
            let h: usize = blocks.iter().sum();
            if h > MAX_HORIZON {
                return Err(SimError::invalid(
                    key,
                    format!("the horizon {h} exceeds {MAX_HORIZON} steps"),
                ));
            }
        }
        if !(1..=50).contains(&self.iterations) {
            return Err(SimError::invalid("iterations", "expected 1..=50"));
        }
        let positive = [
            ("fd_step", self.fd_step),
            ("envelope_margin_deg", self.envelope_margin_deg),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0 && v <= 1.0e3) {
                return Err(SimError::invalid(
                    k,
                    format!("expected a number in (0, 1e3], got {v}"),
                ));
            }
        }
        let weights = [
            ("effort_weight", self.effort_weight),
            ("variation_weight", self.variation_weight),
            ("envelope_weight", self.envelope_weight),
            ("damping", self.damping),
            ("tail_weight", self.tail_weight),
            ("feedback_gain", self.feedback_gain),
            ("tail_deadband_deg_s", self.tail_deadband_deg_s),
            ("angle_weight", self.angle_weight),
            ("angle_feedback_gain", self.angle_feedback_gain),
        ];
        if !(self.weak_effectiveness.is_finite() && (0.0..=1.0).contains(&self.weak_effectiveness))
        {
            return Err(SimError::invalid(
                "weak_effectiveness",
                format!(
                    "expected a number in [0, 1], got {}",
                    self.weak_effectiveness
                ),
            ));
        }
        for (k, v) in weights {
            if !(v.is_finite() && (0.0..=1.0e6).contains(&v)) {
                return Err(SimError::invalid(
                    k,
                    format!("expected a number in [0, 1e6], got {v}"),
                ));
            }
        }
        self.validate_attitude()
    }

    /// The checks of the attitude task's outer-loop settings (`outer_gains`,
    /// `outer_rate_limit_deg_s`).
    fn validate_attitude(&self) -> Result<(), SimError> {
        if !self
            .outer_gains
            .iter()
            .all(|v| v.is_finite() && (0.0..=50.0).contains(v))
        {
            return Err(SimError::invalid(
                "outer_gains",
                format!("expected 3 numbers in [0, 50], got {:?}", self.outer_gains),
            ));
        }
        if !self
            .outer_rate_limit_deg_s
            .iter()
            .all(|v| v.is_finite() && *v > 0.0 && *v <= 30.0)
        {
            return Err(SimError::invalid(
                "outer_rate_limit_deg_s",
                format!(
                    "expected 3 numbers in (0, 30], got {:?}",
                    self.outer_rate_limit_deg_s
                ),
            ));
        }
        Ok(())
    }
}

/// The receding-horizon planner of one episode: its settings and its warm-start plan.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Planner {
    config: PlannerConfig,
    /// The plan ū (normalised actions, length H), empty before the first step of an episode.
    plan: Vec<Vector3<f64>>,
    /// Rollouts and planning steps since the last reset (the cost record).
    rollouts: u64,
    steps: u64,
    /// The plant's step count at the last action (a lower count is a new episode).
    last_elapsed: u32,
}

/// Statistics of the planner since its last reset.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlannerStats {
    /// Planning steps (actions chosen).
    pub steps: u64,
    /// Rollouts of H steps simulated.
    pub rollouts: u64,
}

impl Planner {
    /// A planner with `config` (checked).
    pub fn new(config: PlannerConfig) -> Result<Self, SimError> {
        config.validate()?;
        Ok(Self {
            config,
            plan: Vec::new(),
            rollouts: 0,
            steps: 0,
            last_elapsed: 0,
        })
    }

    /// Replaces its settings (checked), keeping the plan and the record.
    pub fn set_config(&mut self, config: PlannerConfig) -> Result<(), SimError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    /// Its settings.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The current plan (normalised actions; empty before the first step).
    pub fn plan(&self) -> &[Vector3<f64>] {
        &self.plan
    }

    /// Rollouts and planning steps since the last reset.
    pub fn stats(&self) -> PlannerStats {
        PlannerStats {
            steps: self.steps,
            rollouts: self.rollouts,
        }
    }

    /// Starts a new episode: the next plan starts from the env's current action (the trim).
    pub fn reset(&mut self) {
        self.plan.clear();
        self.rollouts = 0;
        self.steps = 0;
        self.last_elapsed = 0;
    }

    /// The next normalised action for the plant `env` (its whole truth): the first action of
    /// the improved plan. `env` is not changed.
    pub fn act(&mut self, env: &HsvEnv) -> [f64; 3] {
        self.act_with(env, ReferenceSource::Plant)
    }

    /// [`Self::act`] with the reference taken from `reference`.
    pub fn act_with(&mut self, env: &HsvEnv, reference: ReferenceSource) -> [f64; 3] {
        let blocks = self.blocks_for(env);
        let base = self.start_plan(env, blocks.iter().sum());
        let feedback = self.feedback(env);
        let nvar = 3 * blocks.len();
        let block_of = block_index(&blocks);
        // The base and one forward difference per variable, in one batch of rollouts: the
        // residuals r(ū) and the Jacobian J of the corrections, once per control step.
        let zero = vec![0.0; nvar];
        let steps: Vec<f64> = (0..nvar)
            .map(|j| {
                // Step away from the upper bound so that the difference sees the plant.
                if base_component(&base, &block_of, j) > 1.0 - self.config.fd_step {
                    -self.config.fd_step
                } else {
                    self.config.fd_step
                }
            })
            .collect();
        let mut seqs = Vec::with_capacity(nvar + 1);
        seqs.push(sequence_with(&base, &zero, &block_of));
        for (j, &step) in steps.iter().enumerate() {
            let mut d = zero.clone();
            d[j] = step;
            seqs.push(sequence_with(&base, &d, &block_of));
        }
        let res = self.rollouts(env, &feedback, reference, &seqs);
        let (jac, jtj) = jacobian(&res, &steps);
        let chord = Chord {
            base: &base,
            block_of: &block_of,
            jac: &jac,
            jtj: &jtj,
        };
        let total = self.gauss_newton(env, &feedback, reference, &chord, res[0].clone());
        let mut base = sequence_with(&base, &total, &block_of);
        self.steps += 1;
        let first = feedback_action(
            &feedback,
            env,
            &base[0],
            reference.at(&AngleLoop::new(&self.config, env), env, 0),
        );
        // Warm start: the plan shifted by one step, its last action held.
        base.remove(0);
        let last = *base.last().unwrap_or(&first);
        base.push(last);
        self.plan = base;
        [first.x, first.y, first.z]
    }

    /// The blocks of the horizon for the plant `env`: the stuck ones when a surface is stuck or
    /// weaker than `weak_effectiveness`, else the normal ones.
    fn blocks_for(&self, env: &HsvEnv) -> Vec<usize> {
        let truth = env.truth();
        let weak = truth
            .effectiveness
            .iter()
            .any(|&l| l < self.config.weak_effectiveness);
        let stuck = truth.stuck.iter().any(|&s| s) || weak;
        if stuck {
            self.config.stuck_blocks.clone()
        } else if Objective::of(env) == Objective::Angles && !self.config.angle_blocks.is_empty() {
            self.config.angle_blocks.clone()
        } else {
            self.config.blocks.clone()
        }
    }

    /// The plan of `h` steps to improve: the warm start (cleared at a new episode, started at
    /// the env's action), its last action held over a longer horizon.
    fn start_plan(&mut self, env: &HsvEnv, h: usize) -> Vec<Vector3<f64>> {
        if env.elapsed_steps() < self.last_elapsed {
            // A new episode: the warm start of the last one means nothing here.
            self.plan.clear();
        }
        self.last_elapsed = env.elapsed_steps();
        if self.plan.is_empty() {
            self.plan.push(env.action());
        }
        // A change of horizon keeps the plan's start and holds its last action.
        let last = *self.plan.last().unwrap_or(&env.action());
        self.plan.resize(h, last);
        self.plan.clone()
    }

    /// Damped Gauss–Newton steps on the Jacobian of `chord` (a chord method) from the base
    /// residuals `r`, each with a line search over three candidates flown in one batch; the
    /// plan moves only when the cost falls. The total correction of the blocks.
    fn gauss_newton(
        &mut self,
        env: &HsvEnv,
        feedback: &Feedback,
        reference: ReferenceSource,
        chord: &Chord<'_>,
        mut r: Vec<f64>,
    ) -> Vec<f64> {
        let (jac, jtj) = (chord.jac, chord.jtj);
        let nvar = jac.len();
        let mut mu = self.config.damping;
        let mut cost = sum_of_squares(&r);
        let mut total = vec![0.0; nvar];
        for _ in 0..self.config.iterations {
            let neg_jtr: Vec<f64> = jac.iter().map(|c| -dot(c, &r)).collect();
            let mut cands = Vec::new();
            let mut deltas = Vec::new();
            for (scale, damp) in [(1.0, mu), (1.0, mu * 10.0), (0.5, mu)] {
                let mut a = jtj.to_vec();
                for i in 0..nvar {
                    a[i * nvar + i] += damp * jtj[i * nvar + i] + damp * 1e-6 + 1e-12;
                }
                let Some(step) = cholesky_solve(&mut a, nvar, &neg_jtr) else {
                    continue;
                };
                let delta: Vec<f64> = total
                    .iter()
                    .zip(&step)
                    .map(|(t, d)| t + d * scale)
                    .collect();
                if !delta.iter().all(|v| v.is_finite()) {
                    continue;
                }
                cands.push(sequence_with(chord.base, &delta, chord.block_of));
                deltas.push(delta);
            }
            if cands.is_empty() {
                break;
            }
            let res = self.rollouts(env, feedback, reference, &cands);
            let best = res.iter().map(|r| sum_of_squares(r)).enumerate().fold(
                None,
                |acc: Option<(usize, f64)>, (i, c)| match acc {
                    Some((_, cb)) if cb <= c => acc,
                    _ if c < cost => Some((i, c)),
                    _ => acc,
                },
            );
            match best {
                Some((i, c)) => {
                    cost = c;
                    r = res[i].clone();
                    total = deltas.swap_remove(i);
                    mu = (mu * 0.3).max(1e-9);
                }
                None => mu *= 10.0,
            }
        }
        total
    }

    /// The residual vectors of the action sequences `seqs` flown from `env` (each of length
    /// H × [`RESIDUALS_PER_STEP`]), stepped together in lanes.
    fn rollouts(
        &mut self,
        env: &HsvEnv,
        feedback: &Feedback,
        reference: ReferenceSource,
        seqs: &[Vec<Vector3<f64>>],
    ) -> Vec<Vec<f64>> {
        self.rollouts += seqs.len() as u64;
        rollout_residuals(&self.config, env, feedback, reference, seqs)
    }

    /// The stabilising feedback u = ū + K (ω_ref − ω) + F ω̇_ref of this step: K = k G⁻¹ / 20°
    /// and F = G⁻¹ / 20° with G of the nominal model at the env's current state (zero where G
    /// is singular).
    fn feedback(&self, env: &HsvEnv) -> Feedback {
        let none = Feedback {
            gain: Matrix3::zeros(),
            feedforward: Matrix3::zeros(),
        };
        let k = match Objective::of(env) {
            Objective::Rates => self.config.feedback_gain,
            Objective::Angles => self.config.angle_feedback_gain,
        };
        if k == 0.0 && !self.config.feedforward {
            return none; // the rate task's default: open-loop plans, nothing to evaluate
        }
        let (_, g) = env.simulator().nominal_model();
        match g.try_inverse() {
            Some(gi) if gi.iter().all(|v| v.is_finite()) => Feedback {
                gain: gi * (k / SURFACE_LIMIT_RAD),
                feedforward: if self.config.feedforward {
                    gi / SURFACE_LIMIT_RAD
                } else {
                    Matrix3::zeros()
                },
            },
            _ => none,
        }
    }
}

/// The stabilising feedback of a control step: u = ū + K (ω_ref − ω) + F ω̇_ref.
#[derive(Clone, Copy, Debug)]
pub struct Feedback {
    /// K (normalised action per rad/s).
    pub gain: Matrix3<f64>,
    /// F (normalised action per rad/s²).
    pub feedforward: Matrix3<f64>,
}

/// clip(ū + K (ω_ref − ω) + F ω̇_ref) at the env's current state, with (ω_ref, ω̇_ref) of `r`.
fn feedback_action(
    k: &Feedback,
    env: &HsvEnv,
    u: &Vector3<f64>,
    r: (Vector3<f64>, Vector3<f64>),
) -> Vector3<f64> {
    let v = u + k.gain * (r.0 - env.rate()) + k.feedforward * r.1;
    v.map(|x| {
        if x.is_finite() {
            x.clamp(-1.0, 1.0)
        } else {
            0.0
        }
    })
}

/// Σ a_i b_i, summed in index order.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (x, y)| s + x * y)
}

/// Σ a_i², summed in index order.
fn sum_of_squares(a: &[f64]) -> f64 {
    dot(a, a)
}

/// x with A x = b for a symmetric positive-definite `a` (n × n, row-major; overwritten by its
/// Cholesky factor), or `None` when it is not positive definite. Plain loops in one order.
fn cholesky_solve(a: &mut [f64], n: usize, b: &[f64]) -> Option<Vec<f64>> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let l = d.sqrt();
        a[j * n + j] = l;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / l;
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= a[i * n + k] * y[k];
        }
        y[i] = v / a[i * n + i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut v = y[i];
        for k in i + 1..n {
            v -= a[k * n + i] * x[k];
        }
        x[i] = v / a[i * n + i];
    }
    Some(x)
}

/// The block of each horizon step.
fn block_index(blocks: &[usize]) -> Vec<usize> {
    blocks
        .iter()
        .enumerate()
        .flat_map(|(b, &n)| std::iter::repeat_n(b, n))
        .collect()
}

/// The base plan, the blocks of its steps and the Jacobian of its residuals (with JᵀJ) that
/// the Gauss–Newton steps of one control step share.
struct Chord<'a> {
    base: &'a [Vector3<f64>],
    block_of: &'a [usize],
    jac: &'a [Vec<f64>],
    jtj: &'a [f64],
}

/// The plan `base` with the block corrections `delta` added (block b of step t moves by
/// delta[3b..3b + 3]), clipped to [−1, 1].
fn sequence_with(base: &[Vector3<f64>], delta: &[f64], block_of: &[usize]) -> Vec<Vector3<f64>> {
    (0..block_of.len())
        .map(|t| {
            let b = block_of[t];
            Vector3::new(
                (base[t].x + delta[3 * b]).clamp(-1.0, 1.0),
                (base[t].y + delta[3 * b + 1]).clamp(-1.0, 1.0),
                (base[t].z + delta[3 * b + 2]).clamp(-1.0, 1.0),
            )
        })
        .collect()
}

/// J column by column (column j = (r_j − r) / step_j, r = `res[0]`, r_j = `res[j + 1]`), then
/// JᵀJ row-major, in one fixed order of summation (the planner's arithmetic is the same on
/// every CPU).
fn jacobian(res: &[Vec<f64>], steps: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let r = &res[0];
    let jac: Vec<Vec<f64>> = steps
        .iter()
        .enumerate()
        .map(|(j, &step)| {
            res[j + 1]
                .iter()
                .zip(r)
                .map(|(a, b)| (a - b) / step)
                .collect()
        })
        .collect();
    let nvar = steps.len();
    let mut jtj = vec![0.0; nvar * nvar];
    for a in 0..nvar {
        for b in 0..=a {
            let v = dot(&jac[a], &jac[b]);
            jtj[a * nvar + b] = v;
            jtj[b * nvar + a] = v;
        }
    }
    (jac, jtj)
}

/// Component j (block j / 3, axis j % 3) of the base plan at the block's first step.
fn base_component(base: &[Vector3<f64>], block_of: &[usize], j: usize) -> f64 {
    let b = j / 3;
    let t = block_of.iter().position(|&x| x == b).unwrap_or(0);
    base[t][j % 3]
}

/// The outer loop whose rate command the rollouts of one control step track on the attitude
/// task: the proportional law of [`PlannerConfig::outer_gains`] on the true angles, angle error
/// and reference rate, inverted through docs/model.md §6.3 at the γ, q_w and r_w of the plant
/// at the step's start ([`HsvEnv::turn_rates`], privileged; held over the horizon) when
/// [`PlannerConfig::turn_rates`], else at zero, clamped to
/// [`PlannerConfig::outer_rate_limit_deg_s`].
#[derive(Clone, Copy, Debug)]
pub struct AngleLoop {
    /// k (1/s) per axis [α, β, μ].
    pub gains: [f64; 3],
    /// The largest |p|, |q|, |r| (rad/s).
    pub rate_limit_rad_s: [f64; 3],
    /// γ, q_w and r_w of the inversion.
    pub turn: crate::env::attitude::TurnRates,
}

impl AngleLoop {
    /// The loop of `config` at the plant `env` (the turn rates are read only on the attitude
    /// task with [`PlannerConfig::turn_rates`]).
    pub fn new(config: &PlannerConfig, env: &HsvEnv) -> Self {
        let turn = if config.turn_rates && Objective::of(env) == Objective::Angles {
            env.turn_rates()
        } else {
            crate::env::attitude::TurnRates::default()
        };
        Self {
            gains: config.outer_gains,
            rate_limit_rad_s: config.outer_rate_limit_deg_s.map(|v| v * DEG),
            turn,
        }
    }

    /// ω_cmd (rad/s) at the state of `env` (the plant or a rollout's clone of it).
    pub fn rate_command(&self, env: &HsvEnv) -> Vector3<f64> {
        crate::env::attitude::outer_rate_command(
            &env.angles(),
            &env.angle_error(),
            &env.angle_reference().1,
            &self.gains,
            &self.turn,
            &self.rate_limit_rad_s,
        )
    }
}

/// Where a rollout takes its reference ω_ref(t) from.
#[derive(Clone, Copy, Debug)]
pub enum ReferenceSource {
    /// The plant's own reference: its future, known to the oracle.
    Plant,
    /// ω_ref,k + ω̇_ref,k (t_j − t_k) from the values observed at step k (rad/s, rad/s²): what
    /// a controller that sees only the observation can know.
    Extrapolated {
        value: Vector3<f64>,
        rate: Vector3<f64>,
    },
}

impl ReferenceSource {
    /// (ω_ref, ω̇_ref) at the start of step j of the rollout (j = 0: now) of `env`, with the
    /// attitude task's outer loop `outer`.
    fn at(&self, outer: &AngleLoop, env: &HsvEnv, j: usize) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Self::Plant => match Objective::of(env) {
                Objective::Rates => (env.rate_ref(), env.rate_ref_derivative()),
                // the attitude task: the rates a proportional outer loop commands
                Objective::Angles => (outer.rate_command(env), Vector3::zeros()),
            },
            Self::Extrapolated { value, rate } => {
                (value + rate * (j as f64 * CONTROL_PERIOD_S), *rate)
            }
        }
    }
}

/// Flies every sequence of `seqs` (normalised feedforward actions ū, one per step) from a clone
/// of `env`, all clones stepped together in the lanes, each with the feedback of `feedback`
/// (on the attitude task around the rate command of the [`AngleLoop`] of `config` at `env`);
/// `visit(i, t, env_i, u, u_prev, air, ω_ref)` sees sequence i after its step t (u: the action
/// flown, ω_ref: the reference at the end of the step). A clone stops after the step that
/// ends its episode (envelope or time limit); the returned flags say which left the envelope
/// and when.
pub fn fly(
    config: &PlannerConfig,
    env: &HsvEnv,
    feedback: &Feedback,
    reference: ReferenceSource,
    seqs: &[Vec<Vector3<f64>>],
    mut visit: impl FnMut(
        usize,
        usize,
        &HsvEnv,
        &Vector3<f64>,
        &Vector3<f64>,
        &LaneResult,
        &Vector3<f64>,
    ),
) -> Vec<Option<(usize, bool)>> {
    let n = seqs.len();
    let h = seqs.first().map_or(0, Vec::len);
    let outer = AngleLoop::new(config, env);
    let mut envs: Vec<HsvEnv> = (0..n).map(|_| env.clone()).collect();
    let mut ended: Vec<Option<(usize, bool)>> = vec![None; n];
    let mut jobs: Vec<LaneJob> = Vec::with_capacity(n);
    let mut who: Vec<usize> = Vec::with_capacity(n);
    let mut out: Vec<LaneResult> = Vec::with_capacity(n);
    // The actions flown (feedforward plus feedback), for the variation term.
    let mut flown: Vec<Vector3<f64>> = vec![env.action(); n];
    let mut prev: Vec<Vector3<f64>> = vec![env.action(); n];
    for t in 0..h {
        jobs.clear();
        who.clear();
        for i in 0..n {
            if ended[i].is_some() {
                continue;
            }
            let r = reference.at(&outer, &envs[i], t);
            let a = feedback_action(feedback, &envs[i], &seqs[i][t], r);
            prev[i] = flown[i];
            flown[i] = a;
            match envs[i].lane_job(&[a.x, a.y, a.z]) {
                Ok(job) => {
                    jobs.push(job);
                    who.push(i);
                }
                Err(_) => ended[i] = Some((t, true)),
            }
        }
        out.clear();
        out.resize(jobs.len(), LaneResult::default());
        lanes::step(&jobs, &mut out);
        for (k, &i) in who.iter().enumerate() {
            let a = flown[i];
            let e = &mut envs[i];
            e.finish_plant_step(&[a.x, a.y, a.z], &out[k]);
            let (r, _) = reference.at(&outer, e, t + 1);
            visit(i, t, e, &a, &prev[i], &out[k], &r);
            if e.termination().is_some() {
                ended[i] = Some((t, true));
            } else if e.truncated() {
                ended[i] = Some((t, false));
            }
        }
    }
    ended
}

/// The residuals of each sequence of `seqs` flown from a clone of `env` (docs in the module),
/// each of length H × 12 (H × 15 on the attitude task: the weighted angle error after them).
pub fn rollout_residuals(
    config: &PlannerConfig,
    env: &HsvEnv,
    feedback: &Feedback,
    reference: ReferenceSource,
    seqs: &[Vec<Vector3<f64>>],
) -> Vec<Vec<f64>> {
    let n = seqs.len();
    let h = seqs.first().map_or(0, Vec::len);
    let angles = Objective::of(env) == Objective::Angles;
    let per = if angles {
        ANGLE_RESIDUALS_PER_STEP
    } else {
        RESIDUALS_PER_STEP
    };
    let mut res = vec![vec![0.0; h * per]; n];
    let wa = config.angle_weight.sqrt();
    let we = config.effort_weight.sqrt();
    let wv = config.variation_weight.sqrt();
    let wenv = config.envelope_weight.sqrt();
    let margin = config.envelope_margin_deg;
    let alpha_hi = ALPHA_MAX_RAD / DEG - margin;
    let alpha_lo = ALPHA_MIN_RAD / DEG + margin;
    let beta_hi = BETA_MAX_RAD / DEG - margin;
    let rate_hi = RATE_MAX_RAD_S / DEG - margin;
    let tail = config.tail_weight.sqrt();
    let ended = fly(
        config,
        env,
        feedback,
        reference,
        seqs,
        |i, t, e, a, prev, lane, rref| {
            let (wt, band) = if t < config.tracking_horizon {
                (1.0, 0.0)
            } else {
                (tail, config.tail_deadband_deg_s)
            };
            let w = e.rate() / DEG;
            let err = w - rref / DEG;
            let r = &mut res[i][t * per..(t + 1) * per];
            let dead = |x: f64| x.signum() * (x.abs() - band).max(0.0);
            r[0] = wt * dead(err.x);
            r[1] = wt * dead(err.y);
            r[2] = wt * dead(err.z);
            for ax in 0..3 {
                r[3 + ax] = wt * we * a[ax];
                r[6 + ax] = wt * wv * (a[ax] - prev[ax]);
            }
            let alpha = lane.air.alpha_rad / DEG;
            let beta = lane.air.beta_rad.abs() / DEG;
            r[9] = wenv * ((alpha - alpha_hi).max(0.0) + (alpha_lo - alpha).max(0.0));
            r[10] = wenv * (beta - beta_hi).max(0.0);
            r[11] = wenv * (w.abs().max() - rate_hi).max(0.0);
            if angles {
                let ea = crate::env::attitude::weighted(&e.angle_error()) / DEG;
                for ax in 0..3 {
                    r[RESIDUALS_PER_STEP + ax] = wt * wa * ea[ax];
                }
            }
            if !r.iter().all(|v| v.is_finite()) {
                r.iter_mut().for_each(|v| *v = 1.0e3);
            }
        },
    );
    // A rollout that left the envelope keeps paying its last residuals, weighted.
    for i in 0..n {
        if let Some((t_end, true)) = ended[i] {
            let last = res[i][t_end * per..(t_end + 1) * per].to_vec();
            for t in t_end + 1..h {
                for (k, v) in last.iter().enumerate() {
                    res[i][t * per + k] = TERMINATION_WEIGHT * v;
                }
            }
        }
    }
    res
}
