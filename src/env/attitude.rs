//! The attitude task of HSVCentroidAttitude-v0 (docs/attitude.md): track commanded aerodynamic
//! angles [α_ref, β_ref, μ_ref] (docs/model.md §6.3) for 20 s at 100 Hz with the vehicle, shifts,
//! conditions, faults and action of HSVCentroid-v0. It is a task part of the one env
//! ([`super::HsvEnv`] with [`Task::Attitude`]): the reference, the observation's reference
//! entries and the reward's error are its own; the physics, the sensors and the envelope are
//! the rate task's.
//!
//! References, per episode: α_ref = α0 + ΔA_α ρ_α(t), β_ref = ΔA_β ρ_β(t), μ_ref = μ0 +
//! ΔA_μ ρ_μ(t), with α0 and μ0 the trimmed initial condition and ρ a unit signal of one of the
//! kinds of [`AttitudeKind`]:
//! - `step`: one to three steps at times t_1 ≤ t_2 ≤ t_3 to the levels l_1, l_2, l_3 ∈ [−1, 1]
//!   (l_0 = 0), each through a first-order filter of time constant τ = 0.5 s:
//!   ρ(t) = Σ_j (l_j − l_{j−1}) (1 − exp(−(t − t_j)/τ)) for t ≥ t_j, and
//!   ρ̇(t) = Σ_j (l_j − l_{j−1}) exp(−(t − t_j)/τ)/τ (the same law on every axis);
//! - `sine`: ρ_i(t) = sin(2π f_i t), f_i ∈ [0.05, 0.3] Hz (it starts at zero);
//! - `hold`: ρ = 0.
//!
//! Amplitudes: |ΔA_α| ≤ 3°, |ΔA_β| ≤ 0.5°, |ΔA_μ| ≤ 20° ([`AMPLITUDE_CAPS_DEG`]), with α_ref
//! inside [−2°, 12°] ([`ALPHA_REF_RANGE_DEG`]) and the trim of docs/model.md §7 existing at both
//! ends of the α_ref range (at the episode's condition and model error). Drawn references are
//! feasible by construction: the α amplitude is capped by the range, then halved until the trim
//! exists at both ends; an explicit reference that breaks a bound is rejected.
//!
//! Randomness: the reference is drawn from a generator of its own, seeded from the episode seed
//! (`episode_seed ^` [`ATTITUDE_SEED_MIX`]), never from the env generator, so the episodes of
//! the env generator are those of the rate task, value for value.
//!
//! Angle error e = [α − α_ref, β − β_ref, wrap(μ − μ_ref)] (rad; μ's wrapped to (−π, π]); its
//! weighted form w ⊙ e with w = [1, 4, 0.25] ([`ANGLE_ERROR_WEIGHTS`]: a sideslip degree costs
//! most, a bank degree least) is what the reward's tracking term and the combined metric
//! `angle_rms_after_onset` take.

use nalgebra::Vector3;
use rand::Rng;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::error::SimError;
use crate::observation::{ObsGroup, OBS_DIM_PRIVILEGED, OBS_SCALES};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Episode length of the attitude task in control steps (20 s).
pub const ATTITUDE_EPISODE_STEPS: u32 = 2000;
/// Time constant of the filter of each reference step (s).
pub const STEP_FILTER_TAU_S: f64 = 0.5;
/// Largest |ΔA| per axis [α, β, μ] (deg).
pub const AMPLITUDE_CAPS_DEG: [f64; 3] = [3.0, 0.5, 20.0];
/// Range of the drawn and accepted sine frequencies (Hz).
pub const FREQUENCY_RANGE_HZ: [f64; 2] = [0.05, 0.3];
/// The range α_ref must stay in (deg).
pub const ALPHA_REF_RANGE_DEG: [f64; 2] = [-2.0, 12.0];
/// Weights of the angle errors [α, β, μ] in the combined metric and the reward.
pub const ANGLE_ERROR_WEIGHTS: [f64; 3] = [1.0, 4.0, 0.25];
/// Most steps of a `step` reference.
pub const MAX_STEPS: usize = 3;
/// Latest step time accepted (s) (as the shift's onset bound).
pub const MAX_STEP_TIME_S: f64 = 1e5;
/// Mixed into the episode seed for the generator of the attitude reference.
pub const ATTITUDE_SEED_MIX: u64 = 0xBB67_AE85_84CA_A73B;
/// Default weights of the reference kinds [step, sine, hold].
pub const KIND_WEIGHTS: [f64; 3] = [0.45, 0.35, 0.2];

/// Draw ranges of the attitude reference (every value U(low, high) of its range, the
/// amplitudes and the levels with a random sign).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeDraws {
    /// |ΔA| as a fraction of the cap ([`AMPLITUDE_CAPS_DEG`]).
    pub amplitude_fraction: [f64; 2],
    /// The first step time t_1 (s).
    pub first_step_s: [f64; 2],
    /// The gap between two steps (s).
    pub step_gap_s: [f64; 2],
    /// |l| of a step's level.
    pub level: [f64; 2],
    /// The sine frequency (Hz).
    pub frequency_hz: [f64; 2],
}

/// The draws of the attitude task (docs/attitude.md): amplitudes 30–100 % of the cap, one to
/// [`MAX_STEPS`] steps, the first at U[1, 6] s, then gaps of U[3, 6] s, levels ±U[0.5, 1], sine
/// frequencies over [`FREQUENCY_RANGE_HZ`].
pub const ATTITUDE_DRAWS: AttitudeDraws = AttitudeDraws {
    amplitude_fraction: [0.3, 1.0],
    first_step_s: [1.0, 6.0],
    step_gap_s: [3.0, 6.0],
    level: [0.5, 1.0],
    frequency_hz: FREQUENCY_RANGE_HZ,
};

/// Which task an env flies: body rates (HSVCentroid-v0) or aerodynamic angles
/// (HSVCentroidAttitude-v0).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum Task {
    /// Track [p_ref, q_ref, r_ref] (docs/benchmark.md §1).
    #[default]
    Rate,
    /// Track [α_ref, β_ref, μ_ref] (docs/attitude.md).
    Attitude,
}

impl Task {
    /// Every task, in name order.
    pub const ALL: [Task; 2] = [Task::Rate, Task::Attitude];
    /// The keyword's values.
    pub const NAMES: [&'static str; 2] = ["rate", "attitude"];

    /// The keyword value.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("task", "task", name, &Self::ALL, Self::name)
    }
}

/// Shape of the unit signal ρ of the attitude reference.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum AttitudeKind {
    /// One to three filtered steps.
    Step,
    /// A sine per axis.
    Sine,
    /// ρ = 0: hold the trimmed initial angles.
    #[default]
    Hold,
}

impl AttitudeKind {
    /// Every kind, in name order.
    pub const ALL: [AttitudeKind; 3] = [AttitudeKind::Step, AttitudeKind::Sine, AttitudeKind::Hold];
    /// The names used in options.
    pub const NAMES: [&'static str; 3] = ["step", "sine", "hold"];

    /// The name used in options.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("reference.kind", "kind", name, &Self::ALL, Self::name)
    }
}

/// A fully specified attitude reference (the base angles α0, μ0 are the scenario's initial ones).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AttitudeSpec {
    pub kind: AttitudeKind,
    /// Signed amplitudes [ΔA_α, ΔA_β, ΔA_μ] (deg).
    pub amplitude_deg: [f64; 3],
    /// Step times t_1 ≤ t_2 ≤ t_3 (s) (`step`).
    pub times_s: [f64; 3],
    /// Levels l_1, l_2, l_3 ∈ [−1, 1] after each step (`step`; a step to the level it
    /// leaves is no step).
    pub levels: [f64; 3],
    /// Frequencies f (Hz) per axis (`sine`).
    pub frequency_hz: [f64; 3],
}

impl Default for AttitudeSpec {
    fn default() -> Self {
        Self {
            kind: AttitudeKind::Hold,
            amplitude_deg: [0.0; 3],
            times_s: [5.0, 10.0, 15.0],
            levels: [1.0; 3],
            frequency_hz: [0.1; 3],
        }
    }
}

/// Explicit attitude reference options, the attitude task's `reference` section (`None`: draw
/// it).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct AttitudeOptions {
    pub kind: Option<AttitudeKind>,
    /// (deg)
    pub amplitude_deg: Option<[f64; 3]>,
    /// (s)
    pub times_s: Option<[f64; 3]>,
    pub levels: Option<[f64; 3]>,
    /// (Hz)
    pub frequency_hz: Option<[f64; 3]>,
}

impl AttitudeOptions {
    /// Whether any option is given.
    pub fn any(&self) -> bool {
        *self != Self::default()
    }
}

impl AttitudeSpec {
    /// The options that replay this reference exactly.
    pub fn to_options(&self) -> AttitudeOptions {
        AttitudeOptions {
            kind: Some(self.kind),
            amplitude_deg: Some(self.amplitude_deg),
            times_s: Some(self.times_s),
            levels: Some(self.levels),
            frequency_hz: Some(self.frequency_hz),
        }
    }

    /// Checks the bounds of the module doc that do not depend on the episode: finite values,
    /// the amplitude caps, ordered step times in [0, 1e5] s, levels in [−1, 1], frequencies in
    /// [0.05, 0.3] Hz.
    pub fn validate(&self) -> Result<(), SimError> {
        for (a, cap) in self.amplitude_deg.iter().zip(AMPLITUDE_CAPS_DEG) {
            if !(a.is_finite() && a.abs() <= cap) {
                return Err(SimError::invalid(
                    "reference.amplitude",
                    format!(
                        "each |amplitude| must be at most [3, 0.5, 20] deg (alpha, beta, bank), got {:?}",
                        self.amplitude_deg
                    ),
                ));
            }
        }
        let t = self.times_s;
        if !t
            .iter()
            .all(|x| x.is_finite() && (0.0..=MAX_STEP_TIME_S).contains(x))
            || t[0] > t[1]
            || t[1] > t[2]
        {
            return Err(SimError::invalid(
                "reference.times",
                format!("step times must be ordered, in [0, 1e5] s, got {t:?}"),
            ));
        }
        if !self.levels.iter().all(|l| l.is_finite() && l.abs() <= 1.0) {
            return Err(SimError::invalid(
                "reference.levels",
                format!("levels must be in [-1, 1], got {:?}", self.levels),
            ));
        }
        let [f0, f1] = FREQUENCY_RANGE_HZ;
        if !self.frequency_hz.iter().all(|f| (f0..=f1).contains(f)) {
            return Err(SimError::invalid(
                "reference.frequency",
                format!(
                    "each frequency must be in [0.05, 0.3] Hz, got {:?}",
                    self.frequency_hz
                ),
            ));
        }
        Ok(())
    }

    /// `Ok` if α_ref stays inside [−2°, 12°] from the base α0 (deg).
    pub fn check_alpha_range(&self, alpha0_deg: f64) -> Result<(), SimError> {
        let a = self.amplitude_deg[0].abs();
        let [lo, hi] = ALPHA_REF_RANGE_DEG;
        if alpha0_deg - a < lo || alpha0_deg + a > hi {
            return Err(SimError::invalid(
                "reference.amplitude",
                format!(
                    "alpha_ref = {alpha0_deg}° ± {a}° leaves [-2, 12] deg; give a smaller alpha amplitude"
                ),
            ));
        }
        Ok(())
    }

    /// The unit signal ρ and its rate ρ̇ (1/s) per axis at t (s).
    pub fn unit(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        match self.kind {
            AttitudeKind::Hold => ([0.0; 3], [0.0; 3]),
            AttitudeKind::Sine => {
                let mut v = [0.0; 3];
                let mut d = [0.0; 3];
                for i in 0..3 {
                    let w = 2.0 * std::f64::consts::PI * self.frequency_hz[i];
                    let (s, c) = (w * t).sin_cos();
                    v[i] = s;
                    d[i] = w * c;
                }
                (v, d)
            }
            AttitudeKind::Step => {
                let (mut v, mut d) = (0.0, 0.0);
                let mut prev = 0.0;
                for j in 0..MAX_STEPS {
                    let jump = self.levels[j] - prev;
                    prev = self.levels[j];
                    if t >= self.times_s[j] && jump != 0.0 {
                        let e = (-(t - self.times_s[j]) / STEP_FILTER_TAU_S).exp();
                        v += jump * (1.0 - e);
                        d += jump * e / STEP_FILTER_TAU_S;
                    }
                }
                ([v; 3], [d; 3])
            }
        }
    }

    /// The reference [α_ref, β_ref, μ_ref] (rad) and its rate (rad/s) at t (s) from the base
    /// angles `base_deg` = [α0, β0, μ0] (deg; β_ref is about zero, not β0).
    pub fn value(&self, t: f64, base_deg: [f64; 3]) -> (Vector3<f64>, Vector3<f64>) {
        let (u, du) = self.unit(t);
        let base = [base_deg[0], 0.0, base_deg[2]];
        let a = self.amplitude_deg;
        (
            Vector3::from_fn(|i, _| (base[i] + a[i] * u[i]) * DEG),
            Vector3::from_fn(|i, _| a[i] * du[i] * DEG),
        )
    }
}

/// q_w and r_w (rad/s) of docs/model.md §6.3 from the non-gravity force in wind axes
/// `force_w` (N), mass (kg), gravity g (m/s²), airspeed V (m/s), bank μ and flight-path angle γ.
pub fn wind_turn_rates(
    mass_kg: f64,
    gravity_m_s2: f64,
    airspeed_m_s: f64,
    mu: f64,
    gamma: f64,
    force_w: &Vector3<f64>,
) -> (f64, f64) {
    let g = gravity_m_s2;
    let q_w = -(force_w.z / mass_kg + g * gamma.cos() * mu.cos()) / airspeed_m_s;
    let r_w = (force_w.y / mass_kg + g * gamma.cos() * mu.sin()) / airspeed_m_s;
    (q_w, r_w)
}

/// The body rates [p, q, r] (rad/s) that give the angle rates `angle_rate` = [α̇, β̇, μ̇]
/// (rad/s) through docs/model.md §6.3 at α, β, μ, γ (rad) with wind-frame turn rates q_w, r_w
/// (rad/s) (the module doc's inversion; |β| < 90°).
pub fn invert_kinematics(
    alpha: f64,
    beta: f64,
    mu: f64,
    gamma: f64,
    q_w: f64,
    r_w: f64,
    angle_rate: &Vector3<f64>,
) -> Vector3<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (tb, cb) = (beta.tan(), beta.cos());
    let (sm, cm) = mu.sin_cos();
    let tg = gamma.tan();
    let p_s = cb * (angle_rate.z - q_w * (tb + tg * sm) - r_w * tg * cm);
    let q = angle_rate.x + tb * p_s + q_w / cb;
    let r_s = r_w - angle_rate.y;
    Vector3::new(p_s * ca - r_s * sa, q, p_s * sa + r_s * ca)
}

/// Default gains k (1/s) per axis [α, β, μ] of the proportional outer loop whose rate command
/// the planner's rollouts track on the attitude task (`crate::planner`, its `outer_gains`).
pub const PLANNER_OUTER_GAINS: [f64; 3] = [2.0, 2.0, 1.5];
/// Default largest |p|, |q|, |r| (rad/s) that outer loop commands (20, 12, 12 °/s; the
/// planner's `outer_rate_limit_deg_s`).
pub const PLANNER_RATE_LIMIT_RAD_S: [f64; 3] = [20.0 * DEG, 12.0 * DEG, 12.0 * DEG];

/// The flight-path angle γ and the wind-frame turn rates q_w, r_w of docs/model.md §6.3 (rad,
/// rad/s) that an outer loop inverts the kinematics with.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TurnRates {
    /// γ (rad).
    pub gamma: f64,
    /// q_w (rad/s).
    pub q_w: f64,
    /// r_w (rad/s).
    pub r_w: f64,
}

/// The rate command [p, q, r] (rad/s) of a proportional outer loop with gains `gains` (1/s) at
/// the angles [α, β, μ] (rad) with angle error `error` (rad) and reference rate `ref_rate`
/// (rad/s): the inversion of docs/model.md §6.3 of ẋ_ref − k e at `turn` (γ, q_w, r_w; all
/// zero: the kinematics of the body rates alone), clamped to ±`limit` (rad/s) per axis.
pub fn outer_rate_command(
    angles: &Vector3<f64>,
    error: &Vector3<f64>,
    ref_rate: &Vector3<f64>,
    gains: &[f64; 3],
    turn: &TurnRates,
    limit: &[f64; 3],
) -> Vector3<f64> {
    let des = Vector3::from_fn(|i, _| ref_rate[i] - gains[i] * error[i]);
    let w = invert_kinematics(
        angles.x, angles.y, angles.z, turn.gamma, turn.q_w, turn.r_w, &des,
    );
    Vector3::from_fn(|i, _| w[i].clamp(-limit[i], limit[i]))
}

/// Wraps an angle (rad) into (−π, π].
pub fn wrap_angle(x: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let y = x - tau * (x / tau).round();
    if y <= -std::f64::consts::PI {
        y + tau
    } else {
        y
    }
}

/// The angle error [α − α_ref, β − β_ref, wrap(μ − μ_ref)] (rad).
pub fn angle_error(angles: &Vector3<f64>, reference: &Vector3<f64>) -> Vector3<f64> {
    let d = angles - reference;
    Vector3::new(d.x, d.y, wrap_angle(d.z))
}

/// The weighted angle error w ⊙ e (rad) of [`ANGLE_ERROR_WEIGHTS`].
pub fn weighted(e: &Vector3<f64>) -> Vector3<f64> {
    Vector3::from_fn(|i, _| ANGLE_ERROR_WEIGHTS[i] * e[i])
}

fn uniform<R: Rng>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Resolves the attitude reference of an episode: every value is drawn, in a fixed order, from
/// the generator seeded with `episode_seed ^` [`ATTITUDE_SEED_MIX`], the options take
/// precedence, and the result is checked (the amplitude caps, the α_ref range from `alpha0_deg`,
/// and `trims(α)` at both ends of the α_ref range, α in deg). A drawn α amplitude is capped by
/// the range and halved (at most eight times, then zero) until `trims` holds at both ends.
pub fn resolve(
    opts: &AttitudeOptions,
    alpha0_deg: f64,
    episode_seed: u64,
    kind_weights: &[f64; 3],
    trims: impl Fn(f64) -> bool,
) -> Result<AttitudeSpec, SimError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(episode_seed ^ ATTITUDE_SEED_MIX);
    let total: f64 = kind_weights.iter().sum();
    let mut x = rng.random::<f64>() * total;
    let mut drawn_kind = AttitudeKind::Hold;
    for (k, w) in AttitudeKind::ALL.iter().zip(kind_weights) {
        if x < *w {
            drawn_kind = *k;
            break;
        }
        x -= w;
    }
    let kind = opts.kind.unwrap_or(drawn_kind);
    let d = ATTITUDE_DRAWS;
    let [a0, a1] = d.amplitude_fraction;
    // amplitudes: a random sign, a fraction of the cap
    let mut amp: [f64; 3] = std::array::from_fn(|i| {
        let s = if rng.random::<f64>() < 0.5 { -1.0 } else { 1.0 };
        s * uniform(&mut rng, a0, a1) * AMPLITUDE_CAPS_DEG[i]
    });
    // steps: a count of one to MAX_STEPS, the first step time, then the gaps
    let count = 1 + ((rng.random::<f64>() * MAX_STEPS as f64) as usize).min(MAX_STEPS - 1);
    let [g0, g1] = d.step_gap_s;
    let t1 = uniform(&mut rng, d.first_step_s[0], d.first_step_s[1]);
    let t2 = t1 + uniform(&mut rng, g0, g1);
    let t3 = t2 + uniform(&mut rng, g0, g1);
    let mut levels = [0.0; 3];
    for (j, l) in levels.iter_mut().enumerate() {
        let s = if rng.random::<f64>() < 0.5 { -1.0 } else { 1.0 };
        let drawn = s * uniform(&mut rng, d.level[0], d.level[1]);
        *l = if j < count { drawn } else { f64::NAN };
    }
    for j in count..MAX_STEPS {
        levels[j] = levels[j - 1];
    }
    let freq: [f64; 3] =
        std::array::from_fn(|_| uniform(&mut rng, d.frequency_hz[0], d.frequency_hz[1]));
    if kind == AttitudeKind::Hold {
        amp = [0.0; 3];
    }
    // the drawn α amplitude inside the α_ref range and the trim
    let [lo, hi] = ALPHA_REF_RANGE_DEG;
    let room = (alpha0_deg - lo).min(hi - alpha0_deg).max(0.0);
    if amp[0].abs() > room {
        amp[0] = amp[0].signum() * room;
    }
    let mut halvings = 0;
    while amp[0] != 0.0 && !(trims(alpha0_deg + amp[0].abs()) && trims(alpha0_deg - amp[0].abs())) {
        halvings += 1;
        amp[0] = if halvings > 8 { 0.0 } else { amp[0] * 0.5 };
    }
    let spec = AttitudeSpec {
        kind,
        amplitude_deg: opts.amplitude_deg.unwrap_or(amp),
        times_s: opts.times_s.unwrap_or([t1, t2, t3]),
        levels: opts.levels.unwrap_or(levels),
        frequency_hz: opts.frequency_hz.unwrap_or(freq),
    };
    spec.validate()?;
    spec.check_alpha_range(alpha0_deg)?;
    let a = spec.amplitude_deg[0].abs();
    if opts.amplitude_deg.is_some() && a > 0.0 && !(trims(alpha0_deg + a) && trims(alpha0_deg - a))
    {
        return Err(SimError::invalid(
            "reference.amplitude",
            format!(
                "no trim at alpha_ref = {alpha0_deg}° ± {a}° at this condition (docs/model.md §7); give a smaller alpha amplitude"
            ),
        ));
    }
    Ok(spec)
}

/// Names of the observation entries of the attitude task, in order (the rate task's, with the
/// angle references, their rates and the angle errors at 3–11).
pub const ATTITUDE_OBS_NAMES: [&str; OBS_DIM_PRIVILEGED] = [
    "p",
    "q",
    "r",
    "alpha_ref",
    "beta_ref",
    "mu_ref",
    "alpha_ref_dot",
    "beta_ref_dot",
    "mu_ref_dot",
    "e_alpha",
    "e_beta",
    "e_mu",
    "alpha",
    "beta",
    "mu",
    "V",
    "h",
    "mach",
    "qbar",
    "delta_R",
    "delta_L",
    "delta_r",
    "prev_action_a",
    "prev_action_e",
    "prev_action_r",
    "shift_x",
    "shift_y",
    "shift_z",
];

/// Scales of the attitude observation (SI per scaled unit): the rate task's, with
/// 12°, 5°, 180° for the angle references, 30 °/s for their rates and 10°, 5°, 45° for the angle
/// errors.
pub const ATTITUDE_OBS_SCALES: [f64; OBS_DIM_PRIVILEGED] = {
    let mut s = OBS_SCALES;
    let r = [
        12.0 * DEG,
        5.0 * DEG,
        180.0 * DEG,
        30.0 * DEG,
        30.0 * DEG,
        30.0 * DEG,
        10.0 * DEG,
        5.0 * DEG,
        45.0 * DEG,
    ];
    let mut i = 0;
    while i < 9 {
        s[3 + i] = r[i];
        i += 1;
    }
    s
};

/// The attitude observation's groups, in index order (the rate task's groups 0 and 4–13).
pub const ATTITUDE_OBS_LAYOUT: [ObsGroup; 14] = {
    let mut g = crate::observation::OBS_LAYOUT;
    g[1] = ObsGroup {
        name: "angle_ref",
        start: 3,
        stop: 6,
        unit: "rad",
        scale: "12°, 5°, 180°",
    };
    g[2] = ObsGroup {
        name: "angle_ref_dot",
        start: 6,
        stop: 9,
        unit: "rad/s",
        scale: "30 °/s",
    };
    g[3] = ObsGroup {
        name: "angle_error",
        start: 9,
        stop: 12,
        unit: "rad",
        scale: "10°, 5°, 45°",
    };
    g
};

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(kind: AttitudeKind) -> AttitudeSpec {
        AttitudeSpec {
            kind,
            amplitude_deg: [2.0, -0.4, 15.0],
            times_s: [2.0, 6.0, 12.0],
            levels: [1.0, -0.5, -0.5],
            frequency_hz: [0.1, 0.2, 0.3],
        }
    }

    #[test]
    fn step_is_the_filtered_level_sequence() {
        let s = spec(AttitudeKind::Step);
        let tau = STEP_FILTER_TAU_S;
        assert_eq!(s.unit(1.9).0, [0.0; 3]);
        let (v, d) = s.unit(2.0 + tau);
        assert!((v[0] - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
        assert!((d[0] - (-1.0f64).exp() / tau).abs() < 1e-15);
        // long after the second step the level is −0.5; the third step is no step
        let (v, d) = s.unit(11.9);
        assert!((v[1] + 0.5).abs() < 1e-4 && d[1].abs() < 1e-4);
        assert_eq!(s.unit(30.0).0[2], s.unit(30.0).0[0]);
        // ρ̇ is the derivative of ρ (central differences)
        for t in [2.3, 6.1, 7.0, 13.0] {
            let h = 1e-6;
            let fd = (s.unit(t + h).0[0] - s.unit(t - h).0[0]) / (2.0 * h);
            assert!((fd - s.unit(t).1[0]).abs() < 1e-6, "{t}");
        }
    }

    #[test]
    fn sine_and_hold_and_value_about_the_base() {
        let s = spec(AttitudeKind::Sine);
        let (v, d) = s.value(1.25, [3.0, 0.7, -4.0]);
        let w = 2.0 * std::f64::consts::PI * 0.1;
        assert!((v.x - (3.0 + 2.0 * (w * 1.25).sin()) * DEG).abs() < 1e-15);
        assert!(
            (v.y - (-0.4 * (2.0 * std::f64::consts::PI * 0.2 * 1.25).sin()) * DEG).abs() < 1e-15
        );
        assert!((d.x - 2.0 * w * (w * 1.25).cos() * DEG).abs() < 1e-15);
        let h = spec(AttitudeKind::Hold);
        let (v, d) = h.value(7.0, [3.0, 0.7, -4.0]);
        assert_eq!(v, Vector3::new(3.0 * DEG, 0.0, -4.0 * DEG));
        assert_eq!(d, Vector3::zeros());
    }

    #[test]
    fn draws_are_inside_the_bounds_and_replay() {
        for seed in 0..300u64 {
            let a0 = (seed % 9) as f64 * 0.5 - 1.0;
            let s = resolve(&AttitudeOptions::default(), a0, seed, &KIND_WEIGHTS, |_| {
                true
            })
            .unwrap();
            s.validate().unwrap();
            s.check_alpha_range(a0).unwrap();
            let again = resolve(&s.to_options(), a0, 7, &KIND_WEIGHTS, |_| true).unwrap();
            assert_eq!(s, again);
            assert_eq!(
                s,
                resolve(&AttitudeOptions::default(), a0, seed, &KIND_WEIGHTS, |_| {
                    true
                })
                .unwrap()
            );
        }
        // a trim that fails above 5° halves the α amplitude until both ends trim
        let s = resolve(
            &AttitudeOptions {
                kind: Some(AttitudeKind::Step),
                ..Default::default()
            },
            4.0,
            3,
            &KIND_WEIGHTS,
            |a| a <= 5.0,
        )
        .unwrap();
        assert!(s.amplitude_deg[0].abs() <= 1.0);
    }

    #[test]
    fn bad_options_name_their_key() {
        let field = |o: AttitudeOptions| match resolve(&o, 2.0, 1, &KIND_WEIGHTS, |a| a < 6.0) {
            Err(SimError::InvalidInput { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let o = |f: fn(&mut AttitudeOptions)| {
            let mut x = AttitudeOptions::default();
            f(&mut x);
            x
        };
        assert_eq!(
            field(o(|x| x.amplitude_deg = Some([3.5, 0.0, 0.0]))),
            "reference.amplitude"
        );
        assert_eq!(
            field(o(|x| x.amplitude_deg = Some([0.0, 0.6, 0.0]))),
            "reference.amplitude"
        );
        // α_ref = 2 − 3 = −1° is in range, but 2 + 3 = 5 < 6 trims: fine; 3° at α0 = 2 with a
        // trim only below 4.5° is refused
        assert_eq!(
            field(o(|x| x.times_s = Some([3.0, 2.0, 4.0]))),
            "reference.times"
        );
        assert_eq!(
            field(o(|x| x.levels = Some([1.5, 0.0, 0.0]))),
            "reference.levels"
        );
        assert_eq!(
            field(o(|x| x.frequency_hz = Some([0.5, 0.1, 0.1]))),
            "reference.frequency"
        );
        let r = resolve(
            &o(|x| x.amplitude_deg = Some([3.0, 0.0, 0.0])),
            2.0,
            1,
            &KIND_WEIGHTS,
            |a| a < 4.5,
        );
        assert!(r.is_err());
        assert!(resolve(
            &o(|x| x.amplitude_deg = Some([-3.0, 0.0, 0.0])),
            0.0,
            1,
            &KIND_WEIGHTS,
            |_| true
        )
        .is_err());
    }

    #[test]
    fn wrap_and_error() {
        assert!(
            (wrap_angle(3.5 * std::f64::consts::PI) + 0.5 * std::f64::consts::PI).abs() < 1e-12
        );
        assert_eq!(wrap_angle(std::f64::consts::PI), std::f64::consts::PI);
        let e = angle_error(
            &Vector3::new(0.1, 0.0, 3.0),
            &Vector3::new(0.05, 0.01, -3.0),
        );
        assert!((e.z - (6.0 - std::f64::consts::TAU)).abs() < 1e-12);
        assert_eq!(
            weighted(&Vector3::new(1.0, 1.0, 1.0)),
            Vector3::new(1.0, 4.0, 0.25)
        );
    }

    #[test]
    fn layout_covers_every_entry_once() {
        let mut next = 0;
        for g in ATTITUDE_OBS_LAYOUT {
            assert_eq!(g.start, next);
            next = g.stop;
        }
        assert_eq!(next, OBS_DIM_PRIVILEGED);
        assert_eq!(ATTITUDE_OBS_SCALES[0], OBS_SCALES[0]);
        assert_eq!(ATTITUDE_OBS_SCALES[12..], OBS_SCALES[12..]);
    }
}
