//! Rate references of HSVCentroid-v0 (docs/benchmark.md §1) and their excursion caps.
//!
//! Per axis i: `sine` ω_ref,i = A_i sin(2π f_i t + φ_i); `square` is A_i sign(sin(2π f_i t + φ_i))
//! through a first-order filter of time constant 0.3 s whose state starts at 0, discretised exactly
//! over each control period with the sign held (zero-order hold at t_k), so ω_ref is continuous and
//! ω̇_ref = (A_i sign(·) − ω_ref,i)/τ; `zero`: ω_ref = 0. Caps on the integrated excursion
//! (bank, α, β) = (10°, 3°, 2°): A/(π f) for `sine`, A/(2 f) for `square`.
//! Drawn sines start at zero (phase 0 or π, see `scenario::resolve`); explicit phases are free.

use nalgebra::Vector3;

use crate::error::SimError;

const DEG: f64 = std::f64::consts::PI / 180.0;
/// Filter time constant of the `square` reference (s).
pub const SQUARE_FILTER_TAU_S: f64 = 0.3;
/// Excursion caps of the p, q, r references (bank, α, β) (deg).
pub const EXCURSION_CAPS_DEG: [f64; 3] = [10.0, 3.0, 2.0];
/// Smallest reference frequency accepted (Hz): one period is then 100 s, ten episodes.
pub const MIN_FREQUENCY_HZ: f64 = 0.01;
/// Largest reference frequency accepted (Hz).
pub const MAX_FREQUENCY_HZ: f64 = 5.0;

/// Shape of the rate reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum ReferenceKind {
    Sine,
    Square,
    Zero,
}

impl ReferenceKind {
    /// Every kind, in name order of the options.
    pub const ALL: [ReferenceKind; 3] = [
        ReferenceKind::Sine,
        ReferenceKind::Square,
        ReferenceKind::Zero,
    ];

    /// The names used in options, in the order of [`Self::ALL`].
    pub const NAMES: [&'static str; 3] = ["sine", "square", "zero"];

    /// The name used in options.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Parses a name.
    pub fn parse(name: &str) -> Result<Self, SimError> {
        crate::error::parse_named("reference.kind", "kind", name, &Self::ALL, Self::name)
    }
}

/// A fully specified reference.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceSpec {
    /// Shape.
    pub kind: ReferenceKind,
    /// Amplitudes A (deg/s) for p, q, r.
    pub amplitude_deg_s: [f64; 3],
    /// Frequencies f (Hz).
    pub frequency_hz: [f64; 3],
    /// Phases φ (rad).
    pub phase_rad: [f64; 3],
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        Self {
            kind: ReferenceKind::Zero,
            amplitude_deg_s: [0.0; 3],
            frequency_hz: [0.2; 3],
            phase_rad: [0.0; 3],
        }
    }
}

/// The integrated excursion bound of one axis (deg) (docs/benchmark.md §1).
pub fn excursion_deg(kind: ReferenceKind, amplitude_deg_s: f64, frequency_hz: f64) -> f64 {
    match kind {
        ReferenceKind::Sine => amplitude_deg_s / (std::f64::consts::PI * frequency_hz),
        ReferenceKind::Square => amplitude_deg_s / (2.0 * frequency_hz),
        ReferenceKind::Zero => 0.0,
    }
}

/// The largest amplitude (deg/s) a kind may have on `axis` at `frequency_hz` under the caps.
pub fn max_amplitude_deg_s(kind: ReferenceKind, axis: usize, frequency_hz: f64) -> f64 {
    let cap = EXCURSION_CAPS_DEG[axis];
    match kind {
        ReferenceKind::Sine => cap * std::f64::consts::PI * frequency_hz,
        ReferenceKind::Square => cap * 2.0 * frequency_hz,
        ReferenceKind::Zero => 0.0,
    }
}

impl ReferenceSpec {
    /// Checks finiteness, ranges and the excursion caps of docs/benchmark.md §1.
    pub fn validate(&self) -> Result<(), SimError> {
        const AXES: [&str; 3] = ["p", "q", "r"];
        for i in 0..3 {
            let (a, f, ph) = (
                self.amplitude_deg_s[i],
                self.frequency_hz[i],
                self.phase_rad[i],
            );
            if !(a.is_finite() && a >= 0.0) {
                return Err(SimError::invalid(
                    "reference.amplitude",
                    format!(
                        "{} amplitude must be finite and >= 0 deg/s, got {a}",
                        AXES[i]
                    ),
                ));
            }
            if !(MIN_FREQUENCY_HZ..=MAX_FREQUENCY_HZ).contains(&f) {
                return Err(SimError::invalid(
                    "reference.frequency",
                    format!(
                        "{} frequency must be in [{MIN_FREQUENCY_HZ}, {MAX_FREQUENCY_HZ}] Hz, got {f}",
                        AXES[i]
                    ),
                ));
            }
            if !ph.is_finite() {
                return Err(SimError::invalid("reference.phase", "must be finite"));
            }
            let exc = excursion_deg(self.kind, a, f);
            if exc > EXCURSION_CAPS_DEG[i] * (1.0 + 1e-9) {
                return Err(SimError::invalid(
                    "reference.amplitude",
                    format!(
                        "{} reference moves its angle by {exc:.3} deg > cap {} deg \
                         (A/(pi f) for sine, A/(2 f) for square; caps bank 10, alpha 3, beta 2 deg)",
                        AXES[i], EXCURSION_CAPS_DEG[i]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The running reference of one episode.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reference {
    spec: ReferenceSpec,
    /// Filter state of `square` (rad/s).
    filter_rad_s: Vector3<f64>,
    value_rad_s: Vector3<f64>,
    rate_rad_s2: Vector3<f64>,
}

impl Reference {
    /// The reference at t = 0.
    pub fn new(spec: ReferenceSpec) -> Self {
        let mut r = Self {
            spec,
            filter_rad_s: Vector3::zeros(),
            value_rad_s: Vector3::zeros(),
            rate_rad_s2: Vector3::zeros(),
        };
        r.evaluate(0.0);
        r
    }

    /// `Ok` if the spec is valid and the running values are finite.
    pub fn check_consistent(&self) -> Result<(), SimError> {
        self.spec.validate()?;
        crate::snapshot::check_finite(
            "reference",
            self.filter_rad_s
                .iter()
                .chain(self.value_rad_s.iter())
                .chain(self.rate_rad_s2.iter()),
        )
    }

    /// The spec.
    pub fn spec(&self) -> &ReferenceSpec {
        &self.spec
    }

    fn square_target(&self, t: f64) -> Vector3<f64> {
        let s = &self.spec;
        Vector3::from_fn(|i, _| {
            let x = (2.0 * std::f64::consts::PI * s.frequency_hz[i] * t + s.phase_rad[i]).sin();
            let sign = if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            };
            s.amplitude_deg_s[i] * DEG * sign
        })
    }

    fn evaluate(&mut self, t: f64) {
        let s = &self.spec;
        match s.kind {
            ReferenceKind::Zero => {
                self.value_rad_s = Vector3::zeros();
                self.rate_rad_s2 = Vector3::zeros();
            }
            ReferenceKind::Sine => {
                for i in 0..3 {
                    let w = 2.0 * std::f64::consts::PI * s.frequency_hz[i];
                    let (sn, cs) = (w * t + s.phase_rad[i]).sin_cos();
                    let a = s.amplitude_deg_s[i] * DEG;
                    self.value_rad_s[i] = a * sn;
                    self.rate_rad_s2[i] = a * w * cs;
                }
            }
            ReferenceKind::Square => {
                let target = self.square_target(t);
                self.value_rad_s = self.filter_rad_s;
                self.rate_rad_s2 = (target - self.filter_rad_s) / SQUARE_FILTER_TAU_S;
            }
        }
    }

    /// Moves from t_k to t_{k+1} = t_k + dt (`t_next` computed by the caller as (k+1) Δt).
    pub fn advance(&mut self, t_prev: f64, t_next: f64) {
        if self.spec.kind == ReferenceKind::Square {
            let target = self.square_target(t_prev);
            let decay = (-(t_next - t_prev) / SQUARE_FILTER_TAU_S).exp();
            self.filter_rad_s = target + (self.filter_rad_s - target) * decay;
        }
        self.evaluate(t_next);
    }

    /// ω_ref (rad/s).
    pub fn value(&self) -> Vector3<f64> {
        self.value_rad_s
    }

    /// ω̇_ref (rad/s²).
    pub fn rate(&self) -> Vector3<f64> {
        self.rate_rad_s2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps() {
        let ok = ReferenceSpec {
            kind: ReferenceKind::Sine,
            amplitude_deg_s: [3.0, 0.9, 0.6],
            frequency_hz: [0.1, 0.1, 0.1],
            phase_rad: [0.0; 3],
        };
        assert!(ok.validate().is_ok());
        let bad = ReferenceSpec {
            amplitude_deg_s: [3.0, 3.0, 0.6],
            ..ok
        };
        assert!(bad.validate().is_err());
        let sq = ReferenceSpec {
            kind: ReferenceKind::Square,
            amplitude_deg_s: [2.0, 0.6, 0.4],
            ..ok
        };
        assert!(sq.validate().is_ok());
        let sq_bad = ReferenceSpec {
            amplitude_deg_s: [2.1, 0.6, 0.4],
            ..sq
        };
        assert!(sq_bad.validate().is_err());
    }

    #[test]
    fn square_filter_is_continuous_and_converges() {
        let spec = ReferenceSpec {
            kind: ReferenceKind::Square,
            amplitude_deg_s: [1.0, 0.5, 0.2],
            frequency_hz: [0.1, 0.2, 0.3],
            phase_rad: [0.5, 0.5, 0.5],
        };
        let mut r = Reference::new(spec);
        assert_eq!(r.value(), Vector3::zeros());
        let mut prev = r.value();
        for k in 0..300 {
            r.advance(k as f64 * 0.01, (k + 1) as f64 * 0.01);
            // A jump of the sign moves the filter target by at most 2A: |Δω_ref| ≤ Δt 2A/τ.
            for i in 0..3 {
                let bound = 0.01 * 2.0 * spec.amplitude_deg_s[i] * DEG / 0.3;
                assert!((r.value()[i] - prev[i]).abs() <= bound * (1.0 + 1e-9));
            }
            prev = r.value();
        }
        // after 3 s (10 τ) at constant sign the state is at the amplitude
        assert!((r.value()[0] - 1.0 * DEG).abs() < 1e-4 * DEG);
    }

    #[test]
    fn sine_derivative() {
        let spec = ReferenceSpec {
            kind: ReferenceKind::Sine,
            amplitude_deg_s: [1.0, 0.5, 0.2],
            frequency_hz: [0.3, 0.2, 0.4],
            phase_rad: [0.1, 0.2, 0.3],
        };
        let mut a = Reference::new(spec);
        a.advance(0.0, 1.0);
        let mut b = Reference::new(spec);
        b.advance(0.0, 1.0 + 1e-6);
        let fd = (b.value() - a.value()) / 1e-6;
        assert!((fd - a.rate()).norm() < 1e-7);
    }
}
