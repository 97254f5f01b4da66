//! Centroid-shift scenario profiles r(t) (docs/model.md §5.1) and their limits.
//!
//! r(t) = [Δx, Δy, Δz] is the position of the actual centre of mass C relative to the design point
//! O in body axes (m). Profiles of the shift vector r̄ for t ≥ t0 (r = 0 before):
//! `none`: r = 0; `step`: r = r̄; `ramp`: r = r̄ min((t − t0)/T_ramp, 1);
//! `sine`: r = r̄ sin(2π f (t − t0)); `random`: piecewise constant, a fresh uniform draw in the box
//! |r_i| ≤ |r̄_i| at t0 (**choice**: the first draw happens at the onset itself) and then at jump
//! times separated by exponential intervals of mean 1/f, all from the episode's own generator.
//! The profile is sampled at the start of each control step (docs/model.md §5.3), strictly in order.

use nalgebra::Vector3;
use rand::Rng;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::error::SimError;

/// Largest allowed |Δx| (m).
pub const MAX_SHIFT_X_M: f64 = 2.0;
/// Largest allowed |Δy| and |Δz| (m).
pub const MAX_SHIFT_YZ_M: f64 = 0.5;
/// Largest shift frequency (s⁻¹): the sine frequency and the mean jump rate of `random` (the
/// Nyquist frequency of the 100 Hz control loop).
pub const MAX_SHIFT_FREQUENCY_HZ: f64 = 50.0;
/// Largest onset and ramp time (s): 10⁵ s, the length of the longest episode.
pub const MAX_SHIFT_TIME_S: f64 = 1.0e5;
/// Largest number of `random` jumps drawn in one [`ShiftProcess::sample`] (a bound on the loop;
/// at the largest frequency and one 10 ms control step, 0.5 jumps are expected).
pub const MAX_JUMPS_PER_SAMPLE: u32 = 10_000;
/// Default frequency of the `random` profile's jumps (Hz) (docs/model.md §5.1).
pub const DEFAULT_RANDOM_FREQUENCY_HZ: f64 = 0.5;

/// The time law of a shift.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ShiftProfileKind {
    None,
    Step,
    Ramp,
    Sine,
    Random,
}

impl ShiftProfileKind {
    /// All profiles, in the order of their names.
    pub const ALL: [ShiftProfileKind; 5] = [
        ShiftProfileKind::None,
        ShiftProfileKind::Step,
        ShiftProfileKind::Ramp,
        ShiftProfileKind::Sine,
        ShiftProfileKind::Random,
    ];

    /// The names used in options and files, in the order of [`Self::ALL`].
    pub const NAMES: [&'static str; 5] = ["none", "step", "ramp", "sine", "random"];

    /// The profile's name as used in options and files.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Parses a profile name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("shift.profile", "profile", name, &Self::ALL, Self::name)
    }
}

/// A fully specified shift scenario.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShiftSpec {
    /// Time law.
    pub kind: ShiftProfileKind,
    /// Shift vector r̄ in body axes (m).
    pub vector_m: Vector3<f64>,
    /// Onset t0 (s).
    pub onset_s: f64,
    /// Ramp duration T_ramp (s) (`ramp` only).
    pub ramp_time_s: f64,
    /// Frequency f (Hz) (`sine`, and the mean jump rate of `random`).
    pub frequency_hz: f64,
}

impl Default for ShiftSpec {
    fn default() -> Self {
        Self::none()
    }
}

impl ShiftSpec {
    /// No shift.
    pub fn none() -> Self {
        Self {
            kind: ShiftProfileKind::None,
            vector_m: Vector3::zeros(),
            onset_s: 0.0,
            ramp_time_s: 1.0,
            frequency_hz: DEFAULT_RANDOM_FREQUENCY_HZ,
        }
    }

    /// A step of `vector_m` at `onset_s`.
    pub fn step(vector_m: Vector3<f64>, onset_s: f64) -> Self {
        Self {
            kind: ShiftProfileKind::Step,
            vector_m,
            onset_s,
            ..Self::none()
        }
    }

    /// Checks the limits: |Δx| ≤ 2 m, |Δy|, |Δz| ≤ 0.5 m, finite times, positive ramp time and
    /// frequency where they are used.
    pub fn validate(&self) -> Result<(), SimError> {
        let r = &self.vector_m;
        if !r.iter().all(|x| x.is_finite()) {
            return Err(SimError::invalid("shift.vector", "must be finite"));
        }
        if r.x.abs() > MAX_SHIFT_X_M {
            return Err(SimError::invalid(
                "shift.vector",
                format!("|dx| = {} m exceeds {MAX_SHIFT_X_M} m", r.x.abs()),
            ));
        }
        if r.y.abs() > MAX_SHIFT_YZ_M || r.z.abs() > MAX_SHIFT_YZ_M {
            return Err(SimError::invalid(
                "shift.vector",
                format!(
                    "|dy| = {} m and |dz| = {} m must be at most {MAX_SHIFT_YZ_M} m",
                    r.y.abs(),
                    r.z.abs()
                ),
            ));
        }
        if !(0.0..=MAX_SHIFT_TIME_S).contains(&self.onset_s) {
            return Err(SimError::invalid(
                "shift.onset",
                format!("must be in [0, {MAX_SHIFT_TIME_S}] s, got {}", self.onset_s),
            ));
        }
        if !(self.ramp_time_s > 0.0 && self.ramp_time_s <= MAX_SHIFT_TIME_S) {
            return Err(SimError::invalid(
                "shift.ramp_time",
                format!(
                    "must be in (0, {MAX_SHIFT_TIME_S}] s, got {}",
                    self.ramp_time_s
                ),
            ));
        }
        if !(self.frequency_hz > 0.0 && self.frequency_hz <= MAX_SHIFT_FREQUENCY_HZ) {
            return Err(SimError::invalid(
                "shift.frequency",
                format!(
                    "must be in (0, {MAX_SHIFT_FREQUENCY_HZ}] Hz, got {}",
                    self.frequency_hz
                ),
            ));
        }
        Ok(())
    }
}

/// The running shift of one episode: the spec plus the state of the `random` process.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ShiftProcess {
    spec: ShiftSpec,
    rng: Xoshiro256PlusPlus,
    current_m: Vector3<f64>,
    next_jump_s: f64,
}

impl ShiftProcess {
    /// A process for `spec` whose random draws come from `seed`.
    pub fn new(spec: ShiftSpec, seed: u64) -> Self {
        Self {
            spec,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            current_m: Vector3::zeros(),
            next_jump_s: spec.onset_s,
        }
    }

    /// `Ok` if the process is one [`Self::new`] and [`Self::sample`] can produce for `spec`:
    /// the same spec, a held value within its bounds, a next jump time that is not NaN.
    pub fn check_consistent(&self, spec: &ShiftSpec) -> Result<(), SimError> {
        spec.validate()?;
        if self.spec != *spec {
            return Err(SimError::invalid(
                "shift",
                "the process does not follow the configured spec",
            ));
        }
        let within = (0..3).all(|i| self.current_m[i].abs() <= spec.vector_m[i].abs());
        if !within || self.next_jump_s.is_nan() {
            return Err(SimError::invalid(
                "shift",
                "the random process is outside its bounds",
            ));
        }
        Ok(())
    }

    /// The spec this process follows.
    pub fn spec(&self) -> &ShiftSpec {
        &self.spec
    }

    /// r(t) (m), body axes. Calls must come with non-decreasing t (the `random` profile is a
    /// sequential process).
    pub fn sample(&mut self, t_s: f64) -> Vector3<f64> {
        let s = &self.spec;
        if s.kind == ShiftProfileKind::None || t_s < s.onset_s {
            return Vector3::zeros();
        }
        let tau = t_s - s.onset_s;
        match s.kind {
            ShiftProfileKind::None => Vector3::zeros(),
            ShiftProfileKind::Step => s.vector_m,
            ShiftProfileKind::Ramp => s.vector_m * (tau / s.ramp_time_s).min(1.0),
            ShiftProfileKind::Sine => {
                s.vector_m * (2.0 * std::f64::consts::PI * s.frequency_hz * tau).sin()
            }
            ShiftProfileKind::Random => {
                let mut jumps = 0;
                while t_s >= self.next_jump_s {
                    jumps += 1;
                    if jumps > MAX_JUMPS_PER_SAMPLE {
                        // Bounded: skip the jumps that cannot be resolved (only reachable for
                        // specs that bypass `validate`).
                        self.next_jump_s = t_s + 1.0 / MAX_SHIFT_FREQUENCY_HZ;
                        break;
                    }
                    let bound = s.vector_m;
                    let rng = &mut self.rng;
                    self.current_m =
                        Vector3::from_fn(|i, _| bound[i].abs() * (2.0 * rng.random::<f64>() - 1.0));
                    // Exponential interval of mean 1/f by inversion; 1 − U ∈ (0, 1].
                    let u: f64 = self.rng.random();
                    self.next_jump_s += -(1.0 - u).ln() / s.frequency_hz;
                }
                self.current_m
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles() {
        let r = Vector3::new(0.5, -0.1, 0.2);
        let mut step = ShiftProcess::new(ShiftSpec::step(r, 1.0), 0);
        assert_eq!(step.sample(0.99), Vector3::zeros());
        assert_eq!(step.sample(1.0), r);
        let ramp = ShiftSpec {
            kind: ShiftProfileKind::Ramp,
            ramp_time_s: 2.0,
            ..ShiftSpec::step(r, 1.0)
        };
        let mut p = ShiftProcess::new(ramp, 0);
        assert!((p.sample(2.0) - r * 0.5).norm() < 1e-15);
        assert_eq!(p.sample(5.0), r);
        let sine = ShiftSpec {
            kind: ShiftProfileKind::Sine,
            frequency_hz: 0.25,
            ..ShiftSpec::step(r, 1.0)
        };
        let mut p = ShiftProcess::new(sine, 0);
        assert!((p.sample(2.0) - r).norm() < 1e-12);
    }

    #[test]
    fn random_profile_in_box_and_reproducible() {
        let spec = ShiftSpec {
            kind: ShiftProfileKind::Random,
            frequency_hz: 2.0,
            ..ShiftSpec::step(Vector3::new(0.6, 0.15, 0.1), 0.5)
        };
        let mut a = ShiftProcess::new(spec, 42);
        let mut b = ShiftProcess::new(spec, 42);
        let mut c = ShiftProcess::new(spec, 43);
        let mut distinct = 0;
        let mut last = Vector3::zeros();
        let mut differs = false;
        for k in 0..2000 {
            let t = k as f64 * 0.01;
            let ra = a.sample(t);
            assert_eq!(ra, b.sample(t));
            differs |= ra != c.sample(t);
            assert!(ra.x.abs() <= 0.6 && ra.y.abs() <= 0.15 && ra.z.abs() <= 0.1);
            if t < 0.5 {
                assert_eq!(ra, Vector3::zeros());
            } else if ra != last {
                distinct += 1;
            }
            last = ra;
        }
        // 19.5 s at 2 Hz: about 40 jumps expected.
        assert!((20..70).contains(&distinct), "{distinct}");
        assert!(differs);
    }

    #[test]
    fn random_jump_loop_is_bounded_even_for_unvalidated_frequencies() {
        for f in [1e9, 1e17, 1e308] {
            let spec = ShiftSpec {
                kind: ShiftProfileKind::Random,
                frequency_hz: f,
                ..ShiftSpec::step(Vector3::new(0.5, 0.1, 0.1), 2.0)
            };
            assert!(spec.validate().is_err());
            let mut p = ShiftProcess::new(spec, 1);
            let t0 = std::time::Instant::now();
            for k in 0..500 {
                let r = p.sample(2.0 + k as f64 * 0.01);
                assert!(r.iter().all(|x| x.is_finite()));
            }
            assert!(t0.elapsed().as_secs_f64() < 5.0);
        }
    }

    #[test]
    fn limits() {
        assert!(ShiftSpec::step(Vector3::new(2.01, 0.0, 0.0), 0.0)
            .validate()
            .is_err());
        assert!(ShiftSpec::step(Vector3::new(0.0, 0.51, 0.0), 0.0)
            .validate()
            .is_err());
        assert!(ShiftSpec::step(Vector3::new(0.0, 0.0, -0.51), 0.0)
            .validate()
            .is_err());
        assert!(ShiftSpec::step(Vector3::new(f64::NAN, 0.0, 0.0), 0.0)
            .validate()
            .is_err());
        assert!(ShiftSpec::step(Vector3::new(2.0, 0.5, -0.5), 0.0)
            .validate()
            .is_ok());
        assert!(ShiftProfileKind::parse("wobble").is_err());
        assert_eq!(
            ShiftProfileKind::parse("ramp").unwrap(),
            ShiftProfileKind::Ramp
        );
    }
}
