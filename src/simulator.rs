//! The simulator: one vehicle, its configuration, its state, advanced one control period per call
//! (docs/model.md §5.3, §7), and a batch of simulators stepped in parallel.
//!
//! A control step k starts at t_k = k Δt (by multiplication). The command and the shift r(t_k)
//! are sampled there and held over `substeps` RK4 sub-steps (zero-order hold); I_C and I_C⁻¹ are
//! computed once per step. The quaternion is renormalised after every sub-step (docs/model.md §1).
//! The physics of a step is the one source of [`crate::physics::dynamics`], run in one lane of
//! [`crate::lanes`] exactly as every env step runs it, so a `Simulator` and an env given the same
//! start, shift and commands fly bit-identical states. Invalid input is rejected with a
//! `SimError` and leaves the simulator unchanged.

use nalgebra::{Matrix3, Vector3};

use crate::error::SimError;
use crate::lanes::{self, LaneJob, LaneResult};
use crate::physics::actuator::{self, ActuatorHold};
use crate::physics::command::DelayLine;
use crate::physics::dynamics::{
    self, idx, AirData, FlightCondition, HeldInputs, StateVector, Uncertainty,
};
use crate::physics::envelope::{self, TerminationReason};
use crate::physics::fault::{FaultSpec, FaultState};
use crate::physics::shift::{ShiftProcess, ShiftSpec};
use crate::physics::trim;
use crate::physics::vehicle::Vehicle;

const DEG: f64 = std::f64::consts::PI / 180.0;

pub use crate::physics::integrator::CONTROL_PERIOD_S;

/// Smallest shift mass fraction κ accepted (a smaller κ makes the shifted inertia singular in
/// floating point; docs/model.md §5.2 asks κ ∈ (0, 1]).
pub const MIN_KAPPA: f64 = 1e-3;
/// Range of every aerodynamic coefficient factor and of the density factor (a factor of 0
/// removes a force or moment and makes the trim singular).
pub const SCALE_RANGE: std::ops::RangeInclusive<f64> = 0.1..=2.0;

/// Typed, validated configuration of one simulator.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimConfig {
    /// Shift mass fraction κ ∈ (0, 1] (docs/model.md §5.2).
    pub kappa: f64,
    /// RK4 sub-steps per control step (≥ 1; docs/model.md §7 default 2).
    pub substeps: u32,
    /// Product of inertia Ixz (kg·m²) (docs/model.md §2).
    pub ixz_kg_m2: f64,
    /// Constant thrust along body x (N) (docs/model.md §2).
    pub thrust_n: f64,
    /// The centroid-shift scenario (docs/model.md §5.1).
    pub shift: ShiftSpec,
    /// Model errors of the episode.
    pub uncertainty: Uncertainty,
    /// Seed of the shift's random process (`random` profile).
    pub seed: u64,
    /// The actuator fault (docs/model.md §7.1; none by default).
    pub fault: FaultSpec,
    /// The transport delay of the virtual command, in whole control steps (docs/model.md §7.1;
    /// at most [`crate::physics::fault::MAX_DELAY_STEPS`], none by default).
    pub delay_steps: u32,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            kappa: 0.05,
            substeps: 2,
            ixz_kg_m2: 0.0,
            thrust_n: 0.0,
            shift: ShiftSpec::none(),
            uncertainty: Uncertainty::default(),
            seed: 0,
            fault: FaultSpec::none(),
            delay_steps: 0,
        }
    }
}

impl SimConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.kappa.is_finite() && (MIN_KAPPA..=1.0).contains(&self.kappa)) {
            return Err(SimError::invalid(
                "kappa",
                format!("must be in [{MIN_KAPPA}, 1], got {}", self.kappa),
            ));
        }
        if self.substeps == 0 || self.substeps > 1000 {
            return Err(SimError::invalid(
                "substeps",
                format!("must be in 1..=1000, got {}", self.substeps),
            ));
        }
        if !self.ixz_kg_m2.is_finite() || self.ixz_kg_m2.abs() >= 0.5 * 637_234.0 {
            return Err(SimError::invalid(
                "ixz",
                "must be finite with |Ixz| < 318 617 kg·m² (half of Ixx: a conservative bound, J0 \
                 itself stays positive definite up to sqrt(Ixx Izz))",
            ));
        }
        if !self.thrust_n.is_finite() || self.thrust_n.abs() > 5.0e6 {
            return Err(SimError::invalid("thrust", "must be finite, |T| ≤ 5e6 N"));
        }
        self.shift.validate()?;
        self.fault.validate()?;
        crate::physics::fault::validate_delay(self.delay_steps)?;
        let u = &self.uncertainty;
        if !u.aero_scale.iter().all(|k| SCALE_RANGE.contains(k)) {
            return Err(SimError::invalid(
                "uncertainty.aero",
                format!(
                    "factors must be in [{}, {}], got {:?}",
                    SCALE_RANGE.start(),
                    SCALE_RANGE.end(),
                    u.aero_scale
                ),
            ));
        }
        if !SCALE_RANGE.contains(&u.density_scale) {
            return Err(SimError::invalid(
                "uncertainty.density",
                format!(
                    "factor must be in [{}, {}], got {}",
                    SCALE_RANGE.start(),
                    SCALE_RANGE.end(),
                    u.density_scale
                ),
            ));
        }
        Ok(())
    }
}

/// Initial flight condition (docs/model.md §7).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InitialCondition {
    /// Altitude h (m).
    pub altitude_m: f64,
    /// Airspeed V (m/s).
    pub airspeed_m_s: f64,
    /// α (rad).
    pub alpha_rad: f64,
    /// β (rad).
    pub beta_rad: f64,
    /// Bank μ (rad).
    pub mu_rad: f64,
    /// Flight-path angle γ (rad).
    pub gamma_rad: f64,
    /// Heading χ (rad).
    pub chi_rad: f64,
    /// Body rates (rad/s).
    pub omega_b: Vector3<f64>,
}

impl Default for InitialCondition {
    fn default() -> Self {
        Self {
            altitude_m: 33_000.0,
            airspeed_m_s: 4590.0,
            alpha_rad: 2.0 * DEG,
            beta_rad: 0.0,
            mu_rad: 0.0,
            gamma_rad: 0.0,
            chi_rad: 0.0,
            omega_b: Vector3::zeros(),
        }
    }
}

impl InitialCondition {
    /// Checks that the condition is finite and physically meaningful (inside the fits' domain).
    pub fn validate(&self) -> Result<(), SimError> {
        let vals = [
            self.altitude_m,
            self.airspeed_m_s,
            self.alpha_rad,
            self.beta_rad,
            self.mu_rad,
            self.gamma_rad,
            self.chi_rad,
        ];
        if !vals
            .iter()
            .chain(self.omega_b.iter())
            .all(|v| v.is_finite())
        {
            return Err(SimError::invalid("initial", "every value must be finite"));
        }
        if !(0.0..=86_000.0).contains(&self.altitude_m) {
            return Err(SimError::invalid(
                "initial.altitude",
                "must be in [0, 86 000] m",
            ));
        }
        if !(100.0..=10_000.0).contains(&self.airspeed_m_s) {
            return Err(SimError::invalid(
                "initial.velocity",
                "must be in [100, 10 000] m/s",
            ));
        }
        if self.alpha_rad.abs() >= 0.5 * std::f64::consts::PI
            || self.beta_rad.abs() >= 0.5 * std::f64::consts::PI
            || self.gamma_rad.abs() >= 0.5 * std::f64::consts::PI
        {
            return Err(SimError::invalid(
                "initial",
                "|alpha|, |beta|, |gamma| must be below 90°",
            ));
        }
        Ok(())
    }

    /// The state vector of this condition with the surfaces at `surfaces` (rad) (docs/model.md §7):
    /// C_bn = C_wbᵀ(α, β) R1(μ) R2(γ) R3(χ), V_b = C_wbᵀ [V, 0, 0], position [0, 0, −h].
    pub fn state(&self, surfaces: &Vector3<f64>) -> StateVector {
        let c_bw = dynamics::dcm_wb(self.alpha_rad, self.beta_rad).transpose();
        let c_bn = c_bw
            * dynamics::rot1(self.mu_rad)
            * dynamics::rot2(self.gamma_rad)
            * dynamics::rot3(self.chi_rad);
        let q = dynamics::quaternion_from_dcm(&c_bn.transpose());
        let vel_b = c_bw * Vector3::new(self.airspeed_m_s, 0.0, 0.0);
        let mut x = StateVector::zeros();
        x[idx::POS + 2] = -self.altitude_m;
        x.fixed_rows_mut::<3>(idx::VEL).copy_from(&vel_b);
        for i in 0..4 {
            x[idx::QUAT + i] = q[i];
        }
        x.fixed_rows_mut::<3>(idx::OMEGA).copy_from(&self.omega_b);
        x.fixed_rows_mut::<3>(idx::DELTA).copy_from(surfaces);
        x
    }
}

/// One simulated vehicle.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Simulator {
    config: SimConfig,
    vehicle: Vehicle,
    j0_inv: Matrix3<f64>,
    shift: ShiftProcess,
    x: StateVector,
    step_index: u64,
    /// Inputs held over the coming step: r(t_k) and the last command.
    held: HeldInputs,
    /// Last virtual command [δa, δe, δr] (rad).
    command_rad: Vector3<f64>,
    trim_elevator_rad: f64,
    /// The actuator fault, sampled with the shift at the start of each step (§7.1).
    fault: FaultState,
    /// The transport delay line of the virtual command (§7.1).
    delay: DelayLine,
}

impl Simulator {
    /// A simulator at the trimmed default initial condition. The first one fixes the lane
    /// kernels' instruction set ([`lane_path`]): an unknown `HSV_ENV_SIMD` is refused here.
    pub fn new(config: SimConfig) -> Result<Self, SimError> {
        lane_path()?;
        let mut sim = Self::unreset(config)?;
        sim.reset(&InitialCondition::default(), true)?;
        Ok(sim)
    }

    /// A validated simulator whose state is not yet set: callers reset it before use.
    fn unreset(config: SimConfig) -> Result<Self, SimError> {
        config.validate()?;
        let vehicle = Vehicle::new(config.ixz_kg_m2, config.thrust_n);
        let j0_inv = vehicle
            .j0
            .try_inverse()
            .ok_or_else(|| SimError::invalid("ixz", "J0 is singular"))?;
        Ok(Self {
            config,
            vehicle,
            j0_inv,
            shift: ShiftProcess::new(config.shift, config.seed),
            x: StateVector::zeros(),
            step_index: 0,
            held: HeldInputs::new(&vehicle, Vector3::zeros(), config.kappa, Vector3::zeros()),
            command_rad: Vector3::zeros(),
            trim_elevator_rad: 0.0,
            fault: FaultState::new(config.fault),
            delay: DelayLine::new(Vector3::zeros()),
        })
    }

    /// Replaces the configuration (validated first) and resets to `initial`.
    pub fn reconfigure(
        &mut self,
        config: SimConfig,
        initial: &InitialCondition,
        trim: bool,
    ) -> Result<(), SimError> {
        initial.validate()?;
        // One trim, at `initial` (not first at the default condition as `new` would).
        let mut next = Simulator::unreset(config)?;
        next.reset(initial, trim)?;
        *self = next;
        Ok(())
    }

    /// Resets time to 0 and the state to `initial`; with `trim`, the surfaces start at the trim of
    /// the unshifted vehicle (docs/model.md §7), otherwise at zero. The command is held there.
    pub fn reset(&mut self, initial: &InitialCondition, trim: bool) -> Result<(), SimError> {
        initial.validate()?;
        let x0 = initial.state(&Vector3::zeros());
        let de = if trim {
            trim::trim_elevator(&x0, &self.vehicle, &self.config.uncertainty)?
        } else {
            0.0
        };
        let surfaces = Vector3::new(de, de, 0.0);
        self.x = initial.state(&surfaces);
        self.trim_elevator_rad = de;
        self.step_index = 0;
        self.shift = ShiftProcess::new(self.config.shift, self.config.seed);
        self.fault = FaultState::new(self.config.fault);
        self.command_rad = Vector3::new(0.0, de, 0.0);
        self.delay = DelayLine::new(crate::physics::command::on_action_grid(&self.command_rad));
        self.resample_held();
        // Inputs inside their ranges can still make the model singular (e.g. a coefficient
        // factor that removes the pitch moment): never start from a non-finite trim or state.
        if !de.is_finite() || !self.derivative().iter().all(|v| v.is_finite()) {
            return Err(SimError::numerical(
                "reset",
                "the model is not finite at the initial state (trim or derivative); check the \
                 uncertainty factors, kappa and the initial condition",
            ));
        }
        Ok(())
    }

    fn resample_held(&mut self) {
        let r = self.shift.sample(self.time());
        // docs/model.md §7.1: the fault is sampled with the shift, at t_k, from the state there.
        self.fault
            .sample(self.time(), &dynamics::block3(&self.x, idx::DELTA));
        if !(r == self.held.shift_b && self.step_index > 0) {
            // A new shift: I_C and I_C⁻¹ (with the same shift they are unchanged, and identical
            // inputs give identical bits).
            self.held = HeldInputs::new(&self.vehicle, r, self.config.kappa, Vector3::zeros());
        }
        self.held.actuators = self.held_actuators();
    }

    /// The actuators' hold of the coming step: the surface commands of the last command, with
    /// the fault of the step written in (§7.1).
    fn held_actuators(&self) -> ActuatorHold {
        let mut actuators = ActuatorHold::nominal(self.surface_commands(&self.command_rad));
        self.fault.apply(&mut actuators);
        actuators
    }

    /// The virtual command (rad) applied over the coming step when `sent_rad` is sent: the
    /// delay line's ([`DelayLine::applied`], §7.1).
    pub fn applied_command(&self, sent_rad: &Vector3<f64>) -> Vector3<f64> {
        self.delay
            .applied(self.config.delay_steps, self.step_index, sent_rad)
    }

    /// The surface commands [δR, δL, δr] (rad) held over the coming step for the applied virtual
    /// command `command_rad`: the mixing of §2, then a stuck surface's frozen command in its
    /// place (§7.1).
    fn surface_commands(&self, command_rad: &Vector3<f64>) -> [f64; 3] {
        self.fault
            .override_commands(actuator::surface_commands(command_rad).into())
    }

    /// Advances one control period Δt with the virtual command [δa, δe, δr] (rad) sent: the
    /// command path of [`crate::physics::command`] (delay, mixing, fault), then the lane step of
    /// [`crate::lanes::step`] with one vehicle.
    pub fn step(&mut self, command_rad: &Vector3<f64>) -> Result<(), SimError> {
        let job = self.lane_job(command_rad)?;
        let mut out = [LaneResult::default()];
        lanes::step(std::slice::from_ref(&job), &mut out);
        self.finish_lane_step(command_rad, &out[0].x);
        Ok(())
    }

    /// The lane job of a step with the virtual command `command_rad` (rad) sent, for
    /// [`crate::lanes::step`]: the state, the held inputs with the surface commands of the
    /// applied command ([`Self::applied_command`]) and the model errors. Checks the command as [`Self::step`] does and changes nothing;
    /// [`Self::finish_lane_step`] completes the step.
    pub fn lane_job(&self, command_rad: &Vector3<f64>) -> Result<LaneJob, SimError> {
        let mut job = LaneJob::default();
        self.write_lane_job(command_rad, &mut job)?;
        Ok(job)
    }

    /// [`Self::lane_job`] written into `job` in place (a batch's group of jobs, not a copy of
    /// each); on error `job` is unchanged.
    pub fn write_lane_job(
        &self,
        command_rad: &Vector3<f64>,
        job: &mut LaneJob,
    ) -> Result<(), SimError> {
        if !command_rad.iter().all(|v| v.is_finite()) {
            return Err(SimError::invalid("command", "deflections must be finite"));
        }
        job.x = self.x;
        job.held = self.held;
        job.held.actuators.command_rad = self.surface_commands(&self.applied_command(command_rad));
        job.unc = self.config.uncertainty;
        job.substeps = self.config.substeps;
        Ok(())
    }

    /// Completes a step whose physics ran in lanes: `x` is the state the lane kernel reached from
    /// [`Self::lane_job`] with the same `command_rad` (sent). The delay line records it, time
    /// advances and r(t_k+1) is sampled, as in [`Self::step`].
    pub fn finish_lane_step(&mut self, command_rad: &Vector3<f64>, x: &StateVector) {
        self.command_rad = self.applied_command(command_rad);
        self.delay.push(self.step_index, command_rad);
        self.x = *x;
        self.step_index += 1;
        self.resample_held();
    }

    /// Time t = k Δt (s).
    pub fn time(&self) -> f64 {
        self.step_index as f64 * CONTROL_PERIOD_S
    }

    /// Control steps taken since reset.
    pub fn step_index(&self) -> u64 {
        self.step_index
    }

    /// The state vector (docs/model.md §1).
    pub fn state(&self) -> &StateVector {
        &self.x
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The nominal vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The shift r(t) currently held (m).
    pub fn shift_b(&self) -> Vector3<f64> {
        self.held.shift_b
    }

    /// The actuator fault and whether it acts over the coming step (docs/model.md §7.1).
    pub fn fault(&self) -> &FaultState {
        &self.fault
    }

    /// What the actuators hold over the coming step: commands, 1/τ, δ̇_max, effectiveness
    /// (docs/model.md §7, §7.1).
    pub fn actuator_hold(&self) -> &ActuatorHold {
        &self.held.actuators
    }

    /// The surface commands [δR, δL, δr] (rad) held over the coming step (after the mixing and a
    /// stuck surface's override).
    pub fn surface_command_rad(&self) -> Vector3<f64> {
        Vector3::from(self.held.actuators.command_rad)
    }

    /// Inertia about the actual centre of mass at the current shift (kg·m²).
    pub fn inertia_c(&self) -> Matrix3<f64> {
        self.held.inertia_c
    }

    /// The transport delay line (§7.1).
    pub fn delay_line(&self) -> &DelayLine {
        &self.delay
    }

    /// Fills the delay line with `command_rad`, as if it had been sent at every past step (a
    /// plant set to a state reached under a constant command). Non-finite values are refused and
    /// change nothing.
    pub fn hold_delay_line(&mut self, command_rad: &Vector3<f64>) -> Result<(), SimError> {
        if !command_rad.iter().all(|v| v.is_finite()) {
            return Err(SimError::invalid("command", "deflections must be finite"));
        }
        self.delay.hold(command_rad);
        Ok(())
    }

    /// Last applied virtual command (rad): the sent one after the delay line.
    pub fn command_rad(&self) -> Vector3<f64> {
        self.command_rad
    }

    /// Trim elevon found at the last reset (rad).
    pub fn trim_elevator_rad(&self) -> f64 {
        self.trim_elevator_rad
    }

    /// Air data of the current state.
    pub fn air_data(&self) -> AirData {
        self.air_data_and_bank().0
    }

    /// Air data and bank angle μ (rad) of the current state, as a lane step reports them.
    pub fn air_data_and_bank(&self) -> (AirData, f64) {
        let x = dynamics::state_array(&self.x);
        let (air, wf) = dynamics::air_of_state(&x, self.config.uncertainty.density_scale);
        (air, dynamics::bank(&x, &wf))
    }

    /// ẋ at the current state with the held command and shift r(t).
    pub fn derivative(&self) -> StateVector {
        dynamics::state_derivative(&self.x, &self.config.uncertainty, &self.held)
    }

    /// The first envelope violation of the current state (docs/model.md §8).
    pub fn envelope_violation(&self) -> Option<TerminationReason> {
        envelope::check(&self.x, &self.air_data())
    }

    /// The flight condition of the current state, as a controller would reconstruct it.
    pub fn flight_condition(&self) -> FlightCondition {
        let air = self.air_data();
        FlightCondition {
            altitude_m: air.altitude_m,
            airspeed_m_s: air.airspeed_m_s,
            alpha_rad: air.alpha_rad,
            beta_rad: air.beta_rad,
            omega_b: dynamics::block3(&self.x, idx::OMEGA),
            delta: dynamics::block3(&self.x, idx::DELTA),
        }
    }

    /// (f, G) of the nominal affine rate model at the current state (docs/model.md §6.4).
    pub fn nominal_model(&self) -> (Vector3<f64>, Matrix3<f64>) {
        dynamics::nominal_rate_model(&self.vehicle, &self.j0_inv, &self.flight_condition())
    }

    /// Overwrites the state (e.g. for tests); the quaternion is renormalised.
    pub fn set_state(&mut self, x: StateVector) -> Result<(), SimError> {
        if !x.iter().all(|v| v.is_finite()) {
            return Err(SimError::invalid("state", "must be finite"));
        }
        let qn = x.fixed_rows::<4>(idx::QUAT).norm();
        if qn < 1e-6 {
            return Err(SimError::invalid("state", "quaternion must be non-zero"));
        }
        self.x = x;
        self.x.fixed_rows_mut::<4>(idx::QUAT).unscale_mut(qn);
        Ok(())
    }
}

/// Largest step counter a restored simulator may hold: time k Δt stays an exact product (2⁵³).
pub const MAX_STEP_INDEX: u64 = 1 << 53;

impl crate::snapshot::Consistent for Simulator {
    /// The configuration's bounds (as [`Simulator::new`]), the vehicle, J0⁻¹ and held inputs
    /// (with the fault of the step, itself consistent with the time) equal to what the
    /// configuration gives, a finite state with a unit quaternion, a finite
    /// command and trim, and a step counter at most [`MAX_STEP_INDEX`].
    fn check_consistent(&self) -> Result<(), SimError> {
        self.config.validate()?;
        let fresh = Simulator::unreset(self.config)?;
        if self.vehicle != fresh.vehicle || self.j0_inv != fresh.j0_inv {
            return Err(SimError::invalid(
                "vehicle",
                "mass, inertia or thrust differ from the configuration's vehicle",
            ));
        }
        self.shift.check_consistent(&self.config.shift)?;
        crate::snapshot::check_finite("state", self.x.iter())?;
        let qn = self.x.fixed_rows::<4>(idx::QUAT).norm();
        if (qn - 1.0).abs() > 1e-9 {
            return Err(SimError::invalid("state", "quaternion must have unit norm"));
        }
        crate::snapshot::check_finite(
            "command",
            self.command_rad
                .iter()
                .chain(std::iter::once(&self.trim_elevator_rad)),
        )?;
        let r = self.held.shift_b;
        let bound = self.config.shift.vector_m;
        if !(0..3).all(|i| r[i].abs() <= bound[i].abs()) {
            return Err(SimError::invalid(
                "shift",
                "the held shift exceeds the spec's vector",
            ));
        }
        self.fault
            .check_consistent(&self.config.fault, self.time())?;
        self.delay.check_consistent()?;
        let mut held = HeldInputs::new(&self.vehicle, r, self.config.kappa, Vector3::zeros());
        held.actuators = self.held_actuators();
        if held != self.held {
            return Err(SimError::invalid(
                "held",
                "inertia or surface commands differ from the shift and the command",
            ));
        }
        if self.step_index > MAX_STEP_INDEX {
            return Err(SimError::invalid(
                "step_index",
                format!("must be at most {MAX_STEP_INDEX}"),
            ));
        }
        Ok(())
    }
}

/// A seed for simulator `i` of a batch seeded with `seed` (documented derivation: seed + i).
pub fn batch_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_add(i as u64)
}

/// N simulators stepped in parallel on the machine's cores; no allocation per step.
#[derive(Clone, Debug)]
pub struct SimulatorBatch {
    sims: Vec<Simulator>,
}

impl SimulatorBatch {
    /// `n` simulators with `config`, simulator i seeded with `batch_seed(config.seed, i)`.
    pub fn new(config: SimConfig, n: usize) -> Result<Self, SimError> {
        if n == 0 {
            return Err(SimError::invalid("num_envs", "must be at least 1"));
        }
        let sims = (0..n)
            .map(|i| {
                Simulator::new(SimConfig {
                    seed: batch_seed(config.seed, i),
                    ..config
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { sims })
    }

    /// Number of simulators.
    pub fn len(&self) -> usize {
        self.sims.len()
    }

    /// Whether the batch is empty (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.sims.is_empty()
    }

    /// The simulators.
    pub fn simulators(&self) -> &[Simulator] {
        &self.sims
    }

    /// Mutable access to the simulators.
    pub fn simulators_mut(&mut self) -> &mut [Simulator] {
        &mut self.sims
    }

    /// Steps every simulator with its command; all commands are checked before any is applied.
    pub fn step(&mut self, commands_rad: &[Vector3<f64>]) -> Result<(), SimError> {
        if commands_rad.len() != self.sims.len() {
            return Err(SimError::invalid(
                "commands",
                format!(
                    "expected {} commands, got {}",
                    self.sims.len(),
                    commands_rad.len()
                ),
            ));
        }
        if !commands_rad.iter().all(|c| c.iter().all(|v| v.is_finite())) {
            return Err(SimError::invalid("commands", "deflections must be finite"));
        }
        crate::parallel::for_each_zip(&mut self.sims, commands_rad, |s, c| {
            s.step(c).expect("commands were validated");
        });
        Ok(())
    }
}

/// Lanes of the calibration step (the vector env's anchor size).
const CALIBRATION_LANES: usize = 64;

/// The instruction set of every lane kernel of this process ([`crate::num::simd_path`]), fixed
/// by the first call: the path `HSV_ENV_SIMD` names, else the fastest available one on this CPU
/// (not the widest: on some CPUs AVX2 steps the lanes faster than AVX-512), timed on
/// 64 trimmed vehicles, each path's best of five rounds of a few control
/// steps (≈ 1 ms in all). Every path gives the same bits, so the choice changes speed only.
/// An unknown `HSV_ENV_SIMD` is an `InvalidInput` error naming the valid values.
pub fn lane_path() -> Result<crate::num::SimdPath, SimError> {
    crate::num::choose_simd_path(fastest_lane_path)
        .map_err(|m| SimError::invalid(crate::num::SIMD_ENV_VAR, m))
}

fn fastest_lane_path(paths: &[crate::num::SimdPath]) -> crate::num::SimdPath {
    let widest = *paths.last().unwrap_or(&crate::num::SimdPath::Scalar);
    if paths.len() < 2 {
        return widest;
    }
    let job = Simulator::unreset(SimConfig::default()).and_then(|mut s| {
        s.reset(&InitialCondition::default(), true)?;
        s.lane_job(&Vector3::zeros())
    });
    let Ok(job) = job else {
        return widest;
    };
    let jobs = vec![job; CALIBRATION_LANES];
    let mut out = vec![LaneResult::default(); CALIBRATION_LANES];
    let mut best = vec![f64::INFINITY; paths.len()];
    for _ in 0..5 {
        for (b, &p) in best.iter_mut().zip(paths) {
            let t0 = std::time::Instant::now();
            for _ in 0..3 {
                lanes::step_with(p, std::hint::black_box(&jobs), &mut out);
            }
            *b = b.min(t0.elapsed().as_secs_f64());
        }
    }
    let mut pick = widest;
    let mut t_pick = f64::INFINITY;
    for (&p, &t) in paths.iter().zip(&best) {
        if t < t_pick {
            (pick, t_pick) = (p, t);
        }
    }
    pick
}
