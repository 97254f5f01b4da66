//! Condition sets of HSVCentroid-v0 (docs/benchmark.md §2): what the vehicle, its model and its
//! sensors are like in an episode. `realistic` and `ideal` are two values of one type,
//! [`Conditions`], drawn by one code path ([`Conditions::draw`]):
//!
//! | | `realistic` (the default) | `ideal` (the paper's setting) |
//! |---|---|---|
//! | initial altitude h0 | U(26, 42) km | 33 km |
//! | initial airspeed V0 | Mach U(11, 18) at h0, V0 = M·a(h0) (USSA-76) | 4590 m/s |
//! | initial α0, β0, bank μ0 | U(0, 4)°, 0, U(−5, 5)° | 2°, 0, 0 |
//! | aerodynamic error | each of C_L, C_D, C_Y, C_l, C_m, C_n × U(0.9, 1.1) | none |
//! | density error | ρ × U(0.9, 1.1) | none |
//! | rate gyros | white noise σ = 0.02 °/s, bias per axis and episode U(−0.01, 0.01) °/s | perfect |
//! | α, β, μ | white noise σ = 0.05° | perfect |
//! | airspeed, altitude | white noise σ = 1 m/s, 5 m | perfect |
//!
//! A range (lo, hi) with lo = hi is a fixed value: U(lo, lo) = lo exactly. The draw consumes the
//! same number of generator values whatever the set and whichever values the caller gives
//! (15 uniforms), so the stream does not depend on the options. It comes in two parts around
//! the episode seed: [`Conditions::draw`] (h0, M, α0, six aero factors, the density factor: the
//! positions at which version 1 drew its initial-condition offsets and its model error) before
//! it, [`Conditions::draw_late`] (β0, μ0, three gyro biases) after it. So an `ideal` episode
//! drawn from a seed is the version-1 episode of that seed, value for value (the `ideal` suite
//! regenerates the version-1 public suite).
//!
//! **Custom sets and altitude weights** (docs/env.md "Custom training distributions"). A
//! [`ConditionsSpec`] is a named set or a custom [`Conditions`] (same fields, built from a
//! named base by the `conditions` dict of the options, `contract::CONDITION_FIELDS`). A set
//! may weigh regions of its altitude range: `altitude_weights` is a list of bins (lo, hi, w)
//! inside it, a mixture: h0 falls in bin i with probability w_i / Σw and is uniform within
//! it. h0 comes from one uniform u either way (inverse CDF of the mixture: bin i holds u in
//! [C_{i−1}, C_i) of the cumulative masses C, then h0 = lo_i + (hi_i − lo_i)(u − C_{i−1})/(C_i −
//! C_{i−1})), so the generator stream, and every other value of the episode, does not depend on
//! the weights; without bins h0 = lo + (hi − lo)u as before.
//!
//! **Trim across the corridor.** The surfaces start at the trim of the unshifted vehicle at the
//! drawn condition (true aerodynamics and density, r = 0; `trim.rs`). It exists in the whole
//! realistic corridor: the test `trim_exists_on_the_corridor_grid` checks a dense grid over
//! (h0, M, α0, μ0, the 64 corners of the aero factors, the density factor) and finds the trim
//! elevator within ±7°. The corridor is bounded in Mach rather than airspeed because trim fails
//! above about Mach 19.5: the 7th-order Mach polynomial of C_m,δr (docs/model.md §3.2) grows to
//! +4.6e-2 at Mach 24 at δr = 0, more pitching moment than the elevons' full authority
//! (≈ −8.2e-3) can cancel, so q̇ does not change sign over ±20° and trim raises a numerical error.

use rand::Rng;

use crate::error::SimError;
use crate::physics::atmosphere;
use crate::sensors::SensorSpec;

/// The named condition sets.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
pub enum ConditionSet {
    /// The flight corridor with model error and real sensors (the default of HSVCentroid-v0).
    #[default]
    Realistic,
    /// One flight point, exact model, perfect sensors (the paper's setting).
    Ideal,
}

impl ConditionSet {
    /// Every set, in a fixed order.
    pub const ALL: [ConditionSet; 2] = [ConditionSet::Realistic, ConditionSet::Ideal];
    /// Their names, in the order of [`Self::ALL`].
    pub const NAMES: [&'static str; 2] = ["realistic", "ideal"];

    /// The name used in options.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("conditions", "condition set", name, &Self::ALL, Self::name)
    }

    /// The parameters of this set.
    pub fn conditions(self) -> Conditions {
        match self {
            ConditionSet::Realistic => Conditions::realistic(),
            ConditionSet::Ideal => Conditions::ideal(),
        }
    }
}

/// The condition set of an env or an episode: a named one, or custom parameters.
#[allow(
    clippy::large_enum_variant,
    reason = "Copy like the configuration and the scenario that hold it; one per env, copied at a reset"
)]
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ConditionsSpec {
    /// One of the named sets.
    Named(ConditionSet),
    /// Custom parameters (validated by [`Conditions::validate`]).
    Custom(Conditions),
}

impl Default for ConditionsSpec {
    fn default() -> Self {
        ConditionsSpec::Named(ConditionSet::default())
    }
}

impl ConditionsSpec {
    /// The parameters.
    pub fn conditions(&self) -> Conditions {
        match self {
            ConditionsSpec::Named(s) => s.conditions(),
            ConditionsSpec::Custom(c) => *c,
        }
    }

    /// Checks the parameters of a custom set (a named one is valid).
    pub fn validate(&self) -> Result<(), SimError> {
        match self {
            ConditionsSpec::Named(_) => Ok(()),
            ConditionsSpec::Custom(c) => c.validate(),
        }
    }
}

/// Largest number of bins of `altitude_weights`.
pub const MAX_ALTITUDE_BINS: usize = 16;

/// Largest weight of an altitude bin (so that sums stay finite).
pub const MAX_BIN_WEIGHT: f64 = 1e6;

/// How the initial airspeed is drawn.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SpeedRange {
    /// Mach U(lo, hi) at the episode's initial altitude: V0 = M·a(h0), a from USSA-76.
    Mach([f64; 2]),
    /// Airspeed U(lo, hi) (m/s).
    Airspeed([f64; 2]),
}

/// The parameters of a condition set (ranges are (lo, hi); lo = hi is a fixed value).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Conditions {
    /// Initial altitude h0 (m).
    pub altitude_m: [f64; 2],
    /// Initial airspeed.
    pub speed: SpeedRange,
    /// Initial α0 (deg).
    pub alpha_deg: [f64; 2],
    /// Initial β0 (deg).
    pub beta_deg: [f64; 2],
    /// Initial bank μ0 (deg).
    pub bank_deg: [f64; 2],
    /// Range of each of the six aerodynamic factors on (C_L, C_D, C_Y, C_l, C_m, C_n).
    pub aero_factor: [f64; 2],
    /// Range of the density factor.
    pub density_factor: [f64; 2],
    /// The sensors.
    pub sensors: SensorSpec,
    /// Weights over altitude bins: the first `altitude_bin_count` rows (lo (m), hi (m), w) of
    /// this array (a mixture over the bins, see the module doc; none: uniform on `altitude_m`).
    pub altitude_bins: [[f64; 3]; MAX_ALTITUDE_BINS],
    /// How many rows of `altitude_bins` are used.
    pub altitude_bin_count: usize,
}

/// The values one episode draws from a [`Conditions`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DrawnConditions {
    /// h0 (m).
    pub altitude_m: f64,
    /// Mach number M (used when the speed range is in Mach).
    pub mach: f64,
    /// V0 (m/s) when the speed range is an airspeed range.
    pub airspeed_m_s: f64,
    /// α0 (deg).
    pub alpha_deg: f64,
    /// β0 (deg).
    pub beta_deg: f64,
    /// μ0 (deg).
    pub bank_deg: f64,
    /// Aerodynamic factors on (C_L, C_D, C_Y, C_l, C_m, C_n).
    pub aero_scale: [f64; 6],
    /// Density factor.
    pub density_scale: f64,
    /// Gyro bias per axis (deg/s).
    pub rate_bias_deg_s: [f64; 3],
}

impl DrawnConditions {
    /// V0 (m/s) at the initial altitude `altitude_m` (the drawn one unless the caller gave one).
    pub fn airspeed_at(&self, speed: &SpeedRange, altitude_m: f64) -> f64 {
        match speed {
            SpeedRange::Mach(_) => self.mach * atmosphere::ussa76(altitude_m).speed_of_sound_m_s,
            SpeedRange::Airspeed(_) => self.airspeed_m_s,
        }
    }
}

fn uniform<R: Rng>(rng: &mut R, r: [f64; 2]) -> f64 {
    let u = rng.random::<f64>();
    if r[0] == r[1] {
        r[0] + 0.0 // (+0.0: a zero range (−0, 0) gives 0, not −0)
    } else {
        r[0] + (r[1] - r[0]) * u
    }
}

impl Conditions {
    /// The realistic corridor (see the module doc).
    pub fn realistic() -> Self {
        Self {
            altitude_m: [26_000.0, 42_000.0],
            speed: SpeedRange::Mach([11.0, 18.0]),
            alpha_deg: [0.0, 4.0],
            beta_deg: [0.0, 0.0],
            bank_deg: [-5.0, 5.0],
            aero_factor: [0.9, 1.1],
            density_factor: [0.9, 1.1],
            sensors: SensorSpec::realistic(),
            altitude_bins: [[0.0; 3]; MAX_ALTITUDE_BINS],
            altitude_bin_count: 0,
        }
    }

    /// The paper's point with an exact model and perfect sensors.
    pub fn ideal() -> Self {
        Self {
            altitude_m: [33_000.0, 33_000.0],
            speed: SpeedRange::Airspeed([4590.0, 4590.0]),
            alpha_deg: [2.0, 2.0],
            beta_deg: [0.0, 0.0],
            bank_deg: [0.0, 0.0],
            aero_factor: [1.0, 1.0],
            density_factor: [1.0, 1.0],
            sensors: SensorSpec::perfect(),
            altitude_bins: [[0.0; 3]; MAX_ALTITUDE_BINS],
            altitude_bin_count: 0,
        }
    }

    /// The same set with the aerodynamic factors in 1 ± `u` (an override of the set).
    pub fn with_aero_uncertainty(mut self, u: f64) -> Self {
        self.aero_factor = [1.0 - u, 1.0 + u];
        self
    }

    /// The same set with the density factor in 1 ± `u` (an override of the set).
    pub fn with_density_uncertainty(mut self, u: f64) -> Self {
        self.density_factor = [1.0 - u, 1.0 + u];
        self
    }

    /// The altitude bins in use, (lo (m), hi (m), w) each.
    pub fn altitude_weights(&self) -> &[[f64; 3]] {
        &self.altitude_bins[..self.altitude_bin_count.min(MAX_ALTITUDE_BINS)]
    }

    /// The same set with these altitude bins (at most [`MAX_ALTITUDE_BINS`]; more is an error of
    /// [`Self::validate`]: the count is kept).
    pub fn with_altitude_weights(mut self, bins: &[[f64; 3]]) -> Self {
        self.altitude_bins = [[0.0; 3]; MAX_ALTITUDE_BINS];
        for (row, b) in self.altitude_bins.iter_mut().zip(bins) {
            *row = *b;
        }
        self.altitude_bin_count = bins.len();
        self
    }

    /// h0 (m) of the uniform `u` in [0, 1): `altitude_m` scaled, or the inverse CDF of the bin
    /// mixture (module doc).
    pub fn altitude_of(&self, u: f64) -> f64 {
        let bins = self.altitude_weights();
        if bins.is_empty() {
            let r = self.altitude_m;
            return if r[0] == r[1] {
                r[0] + 0.0
            } else {
                r[0] + (r[1] - r[0]) * u
            };
        }
        let total: f64 = bins.iter().map(|b| b[2]).sum();
        let mut below = 0.0;
        for b in bins {
            let mass = b[2] / total;
            if mass > 0.0 && u < below + mass {
                let f = ((u - below) / mass).clamp(0.0, 1.0);
                return if b[0] == b[1] {
                    b[0] + 0.0
                } else {
                    (b[0] + (b[1] - b[0]) * f).min(b[1])
                };
            }
            below += mass;
        }
        // u within rounding of 1: the top of the last bin that has weight
        let last = bins.iter().rev().find(|b| b[2] > 0.0).unwrap_or(&bins[0]);
        last[1]
    }

    /// Checks that every range is finite, ordered and physically meaningful, the sensors and
    /// the altitude bins; an error names the key of the `conditions` dict (`conditions.…`).
    pub fn validate(&self) -> Result<(), SimError> {
        let speed = match self.speed {
            SpeedRange::Mach(r) => ("conditions.mach", r, 4.0, 24.0),
            SpeedRange::Airspeed(r) => ("conditions.airspeed", r, 100.0, 10_000.0),
        };
        for (name, r, lo, hi) in [
            ("conditions.altitude", self.altitude_m, 20_000.0, 60_000.0),
            speed,
            ("conditions.alpha", self.alpha_deg, -2.0, 12.0),
            ("conditions.beta", self.beta_deg, -5.0, 5.0),
            ("conditions.bank", self.bank_deg, -80.0, 80.0),
            ("conditions.aero_factor", self.aero_factor, 0.5, 1.5),
            ("conditions.density_factor", self.density_factor, 0.5, 1.5),
        ] {
            if !(r[0].is_finite() && r[1].is_finite() && lo <= r[0] && r[0] <= r[1] && r[1] <= hi) {
                return Err(SimError::invalid(
                    name,
                    format!("must be (lo, hi) with {lo} <= lo <= hi <= {hi}, got {r:?}"),
                ));
            }
        }
        let b = self.sensors.rate_bias_max_deg_s;
        if b.is_nan() || b < 0.0 {
            return Err(SimError::invalid(
                "conditions.rate_bias",
                format!("the largest gyro bias must be >= 0 deg/s, got {b}"),
            ));
        }
        self.sensors.validate().map_err(|e| match e {
            SimError::InvalidInput { field, message } => {
                SimError::invalid(field.replace("sensors.", "conditions."), message)
            }
            other => other,
        })?;
        self.validate_altitude_weights()
    }

    fn validate_altitude_weights(&self) -> Result<(), SimError> {
        let key = "conditions.altitude_weights";
        let n = self.altitude_bin_count;
        if n > MAX_ALTITUDE_BINS {
            return Err(SimError::invalid(
                key,
                format!("at most {MAX_ALTITUDE_BINS} bins, got {n}"),
            ));
        }
        let [lo, hi] = self.altitude_m;
        for (i, b) in self.altitude_weights().iter().enumerate() {
            let inside = b[0].is_finite() && b[1].is_finite() && lo <= b[0] && b[0] <= b[1];
            if !(inside && b[1] <= hi) {
                return Err(SimError::invalid(
                    key,
                    format!(
                        "bin {i} must be (lo, hi, weight) with {lo} <= lo <= hi <= {hi} m (inside \
                         conditions.altitude), got {b:?}"
                    ),
                ));
            }
            if !(b[2].is_finite() && (0.0..=MAX_BIN_WEIGHT).contains(&b[2])) {
                return Err(SimError::invalid(
                    key,
                    format!(
                        "bin {i}: the weight must be in [0, {MAX_BIN_WEIGHT:e}], got {}",
                        b[2]
                    ),
                ));
            }
        }
        if n > 0 && self.altitude_weights().iter().map(|b| b[2]).sum::<f64>() <= 0.0 {
            return Err(SimError::invalid(
                key,
                "the weights must have a positive sum",
            ));
        }
        Ok(())
    }

    /// Draws the first part of one episode's values (10 generator values: h0, M, α0, the aero
    /// factors, the density factor); β0, μ0 and the gyro biases are NaN until
    /// [`Self::draw_late`].
    pub fn draw<R: Rng>(&self, rng: &mut R) -> DrawnConditions {
        let altitude_m = self.altitude_of(rng.random::<f64>());
        let speed = uniform(
            rng,
            match self.speed {
                SpeedRange::Mach(r) | SpeedRange::Airspeed(r) => r,
            },
        );
        let alpha_deg = uniform(rng, self.alpha_deg);
        let aero_scale: [f64; 6] = std::array::from_fn(|_| uniform(rng, self.aero_factor));
        let density_scale = uniform(rng, self.density_factor);
        let (beta_deg, bank_deg, rate_bias_deg_s) = (f64::NAN, f64::NAN, [f64::NAN; 3]);
        let (mach, airspeed_m_s) = match self.speed {
            SpeedRange::Mach(_) => (speed, f64::NAN),
            SpeedRange::Airspeed(_) => (f64::NAN, speed),
        };
        DrawnConditions {
            altitude_m,
            mach,
            airspeed_m_s,
            alpha_deg,
            beta_deg,
            bank_deg,
            aero_scale,
            density_scale,
            rate_bias_deg_s,
        }
    }

    /// Draws the second part (5 generator values: β0, μ0, the three gyro biases) into `d`.
    pub fn draw_late<R: Rng>(&self, rng: &mut R, d: &mut DrawnConditions) {
        d.beta_deg = uniform(rng, self.beta_deg);
        d.bank_deg = uniform(rng, self.bank_deg);
        let b = self.sensors.rate_bias_max_deg_s;
        d.rate_bias_deg_s = std::array::from_fn(|_| uniform(rng, [-b, b]));
    }

    /// Both parts at once (15 values; what a caller without an episode seed in between uses).
    pub fn draw_all<R: Rng>(&self, rng: &mut R) -> DrawnConditions {
        let mut d = self.draw(rng);
        self.draw_late(rng, &mut d);
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::dynamics::Uncertainty;
    use crate::physics::trim;
    use crate::physics::vehicle::Vehicle;
    use crate::simulator::InitialCondition;
    use rand_xoshiro::rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    #[test]
    fn names_and_validation() {
        for s in ConditionSet::ALL {
            assert_eq!(ConditionSet::parse(s.name()).unwrap(), s);
            s.conditions().validate().unwrap();
        }
        assert!(ConditionSet::parse("nice").is_err());
        let mut c = Conditions::realistic();
        c.altitude_m = [42_000.0, 26_000.0];
        assert!(c.validate().is_err());
        assert!(Conditions::realistic()
            .with_aero_uncertainty(0.7)
            .validate()
            .is_err());
    }

    #[test]
    fn draws_stay_in_their_ranges_and_ideal_is_the_paper_point() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let c = Conditions::realistic();
        for _ in 0..2000 {
            let d = c.draw_all(&mut rng);
            assert!((26_000.0..=42_000.0).contains(&d.altitude_m));
            assert!((11.0..=18.0).contains(&d.mach));
            assert!((0.0..=4.0).contains(&d.alpha_deg) && d.beta_deg == 0.0);
            assert!((-5.0..=5.0).contains(&d.bank_deg));
            assert!(d.aero_scale.iter().all(|f| (0.9..=1.1).contains(f)));
            assert!((0.9..=1.1).contains(&d.density_scale));
            assert!(d.rate_bias_deg_s.iter().all(|b| b.abs() <= 0.01));
            let v = d.airspeed_at(&c.speed, d.altitude_m);
            assert!((3200.0..=5800.0).contains(&v), "{v}");
        }
        let i = Conditions::ideal();
        let d = i.draw_all(&mut rng);
        assert_eq!(d.altitude_m, 33_000.0);
        assert_eq!(d.airspeed_at(&i.speed, 33_000.0), 4590.0);
        assert_eq!((d.alpha_deg, d.beta_deg, d.bank_deg), (2.0, 0.0, 0.0));
        assert_eq!(d.aero_scale, [1.0; 6]);
        assert_eq!((d.density_scale, d.rate_bias_deg_s), (1.0, [0.0; 3]));
    }

    #[test]
    fn all_the_weight_on_the_thin_air_band_draws_only_there() {
        let c = Conditions {
            altitude_m: [26_000.0, 43_000.0],
            ..Conditions::realistic()
        }
        .with_altitude_weights(&[[26_000.0, 38_000.0, 0.0], [38_000.0, 43_000.0, 2.5]]);
        c.validate().unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..5000 {
            let h = c.draw_all(&mut rng).altitude_m;
            assert!((38_000.0..=43_000.0).contains(&h), "h0 {h}");
            lo = lo.min(h);
            hi = hi.max(h);
        }
        // uniform within the bin: the draws fill it
        assert!(lo < 38_100.0 && hi > 42_900.0, "{lo} {hi}");
    }

    #[test]
    fn weights_shift_the_mass_of_the_bins() {
        // 3:1 on [38, 42] km against [26, 38] km: 75 % of the draws in the thin air, against
        // 25 % without weights
        let base = Conditions::realistic();
        let c = base.with_altitude_weights(&[[26_000.0, 38_000.0, 1.0], [38_000.0, 42_000.0, 3.0]]);
        let n = 20_000;
        let share = |c: &Conditions| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
            let k = (0..n)
                .filter(|_| c.draw_all(&mut rng).altitude_m >= 38_000.0)
                .count();
            k as f64 / n as f64
        };
        // binomial standard deviations are about 0.003: 0.02 is more than six of them
        assert!((share(&c) - 0.75).abs() < 0.02, "{}", share(&c));
        assert!((share(&base) - 0.25).abs() < 0.02, "{}", share(&base));
    }

    #[test]
    fn weights_consume_the_same_stream_and_leave_the_other_values() {
        let plain = Conditions::realistic();
        let weighted = plain.with_altitude_weights(&[[40_000.0, 41_000.0, 1.0]]);
        let mut a = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut b = a.clone();
        for _ in 0..100 {
            let (da, db) = (plain.draw_all(&mut a), weighted.draw_all(&mut b));
            assert!((40_000.0..=41_000.0).contains(&db.altitude_m));
            assert_eq!(
                DrawnConditions {
                    altitude_m: 0.0,
                    airspeed_m_s: 0.0,
                    ..da
                },
                DrawnConditions {
                    altitude_m: 0.0,
                    airspeed_m_s: 0.0,
                    ..db
                }
            );
        }
        assert_eq!(a.random::<u64>(), b.random::<u64>());
        // without bins h0 is the former uniform draw, value for value
        let mut r1 = Xoshiro256PlusPlus::seed_from_u64(9);
        let mut r2 = r1.clone();
        for _ in 0..100 {
            assert_eq!(
                plain.draw(&mut r1).altitude_m,
                uniform(&mut r2, plain.altitude_m)
            );
            for _ in 0..9 {
                r2.random::<f64>();
            }
        }
    }

    #[test]
    fn inverse_cdf_edges() {
        let c = Conditions::realistic()
            .with_altitude_weights(&[[30_000.0, 30_000.0, 1.0], [40_000.0, 42_000.0, 1.0]]);
        assert_eq!(c.altitude_of(0.0), 30_000.0);
        assert_eq!(c.altitude_of(0.49), 30_000.0);
        assert_eq!(c.altitude_of(0.5), 40_000.0);
        assert!((c.altitude_of(0.75) - 41_000.0).abs() < 1e-9);
        assert!(c.altitude_of(1.0 - f64::EPSILON) <= 42_000.0);
        assert_eq!(c.altitude_of(1.0), 42_000.0);
    }

    #[test]
    fn custom_validation_names_the_key() {
        let key = |c: Conditions| match c.validate() {
            Err(SimError::InvalidInput { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let r = Conditions::realistic();
        let bins = |b: &[[f64; 3]]| r.with_altitude_weights(b);
        assert_eq!(
            key(bins(&[[20_000.0, 30_000.0, 1.0]])),
            "conditions.altitude_weights"
        );
        assert_eq!(
            key(bins(&[[30_000.0, 31_000.0, -1.0]])),
            "conditions.altitude_weights"
        );
        assert_eq!(
            key(bins(&[[30_000.0, 31_000.0, 0.0]])),
            "conditions.altitude_weights"
        );
        assert_eq!(
            key(bins(&[[31_000.0, 30_000.0, 1.0]])),
            "conditions.altitude_weights"
        );
        assert_eq!(
            key(bins(&[[30_000.0, 31_000.0, 1.0]; MAX_ALTITUDE_BINS + 1])),
            "conditions.altitude_weights"
        );
        let mut c = r;
        c.sensors.rate_noise_deg_s = f64::NAN;
        assert_eq!(key(c), "conditions.rate_noise");
        let mut c = r;
        c.sensors.rate_bias_max_deg_s = -0.1;
        assert_eq!(key(c), "conditions.rate_bias");
        let mut c = r;
        c.alpha_deg = [-3.0, 0.0];
        assert_eq!(key(c), "conditions.alpha");
        let mut c = r;
        c.speed = SpeedRange::Mach([11.0, 30.0]);
        assert_eq!(key(c), "conditions.mach");
        bins(&[[26_000.0, 42_000.0, 1.0]; MAX_ALTITUDE_BINS])
            .validate()
            .unwrap();
    }

    #[test]
    fn trim_exists_on_the_corridor_grid() {
        // Dense grid over the realistic corridor: 9 altitudes × 8 Mach × 5 α0 × 3 μ0 × the 64
        // corners of the six aero factors × 2 density factors (138 240 trims).
        let vehicle = Vehicle::default();
        let c = Conditions::realistic();
        let grid = |r: [f64; 2], n: usize| -> Vec<f64> {
            (0..n)
                .map(|k| r[0] + (r[1] - r[0]) * k as f64 / (n - 1) as f64)
                .collect()
        };
        let SpeedRange::Mach(mach_range) = c.speed else {
            panic!("realistic speed is a Mach range")
        };
        let mut worst: f64 = 0.0;
        let mut count = 0;
        for h in grid(c.altitude_m, 9) {
            let a = atmosphere::ussa76(h).speed_of_sound_m_s;
            for m in grid(mach_range, 8) {
                for alpha in grid(c.alpha_deg, 5) {
                    for mu in grid(c.bank_deg, 3) {
                        let ic = InitialCondition {
                            altitude_m: h,
                            airspeed_m_s: m * a,
                            alpha_rad: alpha * DEG,
                            mu_rad: mu * DEG,
                            ..InitialCondition::default()
                        };
                        let x = ic.state(&nalgebra::Vector3::zeros());
                        for corner in 0..64u32 {
                            let aero: [f64; 6] = std::array::from_fn(|k| {
                                c.aero_factor[((corner >> k) & 1) as usize]
                            });
                            for rho in c.density_factor {
                                let unc = Uncertainty {
                                    aero_scale: aero,
                                    density_scale: rho,
                                };
                                let de = trim::trim_elevator(&x, &vehicle, &unc)
                                    .unwrap_or_else(|e| {
                                        panic!("no trim at h {h} M {m} α {alpha} μ {mu} {aero:?} ρ {rho}: {e}")
                                    });
                                let qdot = trim::pitch_acceleration(&x, &vehicle, &unc, de);
                                assert!(qdot.abs() < 1e-9, "q̇ {qdot} at h {h} M {m}");
                                worst = worst.max(de.abs());
                                count += 1;
                            }
                        }
                    }
                }
            }
        }
        assert_eq!(count, 9 * 8 * 5 * 3 * 64 * 2);
        assert!(worst < 7.0 * DEG, "trim elevator up to {}°", worst / DEG);
    }

    #[test]
    fn no_trim_above_mach_19_5() {
        // The documented limit (module doc): at Mach 22, 33 km, α 2°, the C_m,δr fit leaves
        // no trim within ±20°.
        let ic = InitialCondition {
            airspeed_m_s: 22.0 * atmosphere::ussa76(33_000.0).speed_of_sound_m_s,
            ..InitialCondition::default()
        };
        let x = ic.state(&nalgebra::Vector3::zeros());
        assert!(trim::trim_elevator(&x, &Vehicle::default(), &Uncertainty::default()).is_err());
    }
}
