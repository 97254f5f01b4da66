//! What `info` reports of a step (docs/benchmark.md §1): the true rates, reference, error, shift,
//! air data ([`AirState`]) and deflections, the reward terms, the termination reason, and the
//! measured state the observation was built from (docs/benchmark.md §2), in SI units.

use super::HsvEnv;
use crate::dynamics::{self, idx, AirState};
use crate::envelope::TerminationReason;

/// What `info` reports after a step (or at reset), in SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepRecord {
    /// t (s).
    pub t: f64,
    /// ω (rad/s).
    pub rate: [f64; 3],
    /// ω_ref (rad/s).
    pub rate_ref: [f64; 3],
    /// ω − ω_ref (rad/s).
    pub rate_error: [f64; 3],
    /// True current shift r (m).
    pub shift: [f64; 3],
    /// True α, β, μ, M, h, V, q̄.
    pub air: AirState,
    /// True surface positions [δR, δL, δr] (rad).
    pub deflection: [f64; 3],
    /// The episode's actuator fault (docs/model.md §7.1).
    pub fault_kind: crate::fault::FaultKind,
    /// Its surface.
    pub fault_surface: crate::fault::Surface,
    /// Whether it acts over the coming step.
    pub fault_active: bool,
    /// Reward terms in [`super::REWARD_TERM_NAMES`] order.
    pub reward_terms: [f64; 5],
    /// Termination reason, if any.
    pub termination: Option<TerminationReason>,
    /// The measured state (what the observation is built from).
    pub measured: MeasuredRecord,
}

/// The measured values of a step for `info["measured"]`, in SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeasuredRecord {
    /// ω_m (rad/s).
    pub rate: [f64; 3],
    /// ω_m − ω_ref (rad/s).
    pub rate_error: [f64; 3],
    /// α_m, β_m, μ_m, M_m, h_m, V_m, q̄_m.
    pub air: AirState,
}

impl HsvEnv {
    /// The record of the current state for `info`.
    pub fn record(&self) -> StepRecord {
        let x = self.sim.state();
        let rate = dynamics::block3(x, idx::OMEGA);
        let r = self.reference.value();
        let m = &self.measured;
        StepRecord {
            t: self.time(),
            rate: rate.into(),
            rate_ref: r.into(),
            rate_error: (rate - r).into(),
            shift: self.sim.shift_b().into(),
            air: AirState::new(&self.snapshot.air, self.snapshot.mu_rad),
            deflection: dynamics::block3(x, idx::DELTA).into(),
            fault_kind: self.scenario.fault.kind,
            fault_surface: self.scenario.fault.surface,
            fault_active: self.sim.fault().active(),
            reward_terms: self.terms.as_array(),
            termination: self.termination,
            measured: MeasuredRecord {
                rate: m.omega_b.into(),
                rate_error: (m.omega_b - r).into(),
                air: m.air,
            },
        }
    }
}

impl StepRecord {
    /// The termination code of `info["termination_code"]`: the index into the termination
    /// reasons, or −1.
    pub fn termination_code(&self) -> i8 {
        self.termination.map_or(-1, |t| t.code() as i8)
    }
}

/// Row of t in the scalar block of [`RecordColumns`].
pub const COLUMN_T: usize = 0;
/// First of the 7 rows of the true air data ([`AirState::values`] order).
pub const COLUMN_AIR: usize = 1;
/// First of the 7 rows of the measured air data.
pub const COLUMN_MEASURED_AIR: usize = COLUMN_AIR + 7;
/// First of the 5 rows of the reward terms.
pub const COLUMN_TERMS: usize = COLUMN_MEASURED_AIR + 7;
/// Rows of the scalar block.
pub const COLUMN_SCALARS: usize = COLUMN_TERMS + 5;
/// Blocks of three of the triple block: rate, rate_ref, rate_error, shift, deflection, measured
/// rate, measured rate_error.
pub const COLUMN_TRIPLES: usize = 7;

/// The records of `n` sub-envs column by column, the layout of the vector env's `info` arrays:
/// a scalar block of [`COLUMN_SCALARS`] rows of `n` (element `row·n + i`), a triple block of
/// [`COLUMN_TRIPLES`] blocks of `n × 3` (element `(block·n + i)·3 + axis`), and one entry per
/// sub-env of the fault kind and surface (the enums' indices), whether the fault acts and the
/// termination code. It points into buffers borrowed for `'a`, so that the threads of a batch
/// step can each write the records of their own sub-envs ([`Self::write`]).
#[derive(Clone, Copy, Debug)]
pub struct RecordColumns<'a> {
    scalars: *mut f64,
    triples: *mut f64,
    fault_kind: *mut u8,
    fault_surface: *mut u8,
    fault_active: *mut bool,
    termination_code: *mut i8,
    n: usize,
    _buffers: std::marker::PhantomData<&'a mut [f64]>,
}

// SAFETY: the pointers are only written through `write`, whose contract keeps threads to
// distinct sub-envs.
unsafe impl Send for RecordColumns<'_> {}
unsafe impl Sync for RecordColumns<'_> {}

impl<'a> RecordColumns<'a> {
    /// Over the buffers of `n = fault_kind.len()` records; `None` if a length does not match.
    pub fn new(
        scalars: &'a mut [f64],
        triples: &'a mut [f64],
        fault_kind: &'a mut [u8],
        fault_surface: &'a mut [u8],
        fault_active: &'a mut [bool],
        termination_code: &'a mut [i8],
    ) -> Option<Self> {
        let n = fault_kind.len();
        let fits = scalars.len() == COLUMN_SCALARS * n
            && triples.len() == COLUMN_TRIPLES * n * 3
            && [
                fault_surface.len(),
                fault_active.len(),
                termination_code.len(),
            ] == [n; 3];
        fits.then_some(Self {
            scalars: scalars.as_mut_ptr(),
            triples: triples.as_mut_ptr(),
            fault_kind: fault_kind.as_mut_ptr(),
            fault_surface: fault_surface.as_mut_ptr(),
            fault_active: fault_active.as_mut_ptr(),
            termination_code: termination_code.as_mut_ptr(),
            n,
            _buffers: std::marker::PhantomData,
        })
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Never true for a batch's columns.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Writes record `i` (panics if `i` is not below [`Self::len`]).
    ///
    /// # Safety
    /// No other thread may write record `i` at the same time (distinct records touch distinct
    /// elements).
    pub unsafe fn write(&self, i: usize, r: &StepRecord) {
        assert!(i < self.n, "record {i} of {}", self.n);
        let n = self.n;
        let m = &r.measured;
        let triples = [
            r.rate,
            r.rate_ref,
            r.rate_error,
            r.shift,
            r.deflection,
            m.rate,
            m.rate_error,
        ];
        // SAFETY: every offset is below the buffer's length checked in `new` (i < n), the
        // buffers live for 'a, and the caller keeps other threads off record i.
        unsafe {
            for (k, v) in triples.iter().enumerate() {
                std::ptr::copy_nonoverlapping(v.as_ptr(), self.triples.add((k * n + i) * 3), 3);
            }
            let s = |row: usize| self.scalars.add(row * n + i);
            *s(COLUMN_T) = r.t;
            for (k, v) in r.air.values().into_iter().enumerate() {
                *s(COLUMN_AIR + k) = v;
            }
            for (k, v) in m.air.values().into_iter().enumerate() {
                *s(COLUMN_MEASURED_AIR + k) = v;
            }
            for (k, v) in r.reward_terms.into_iter().enumerate() {
                *s(COLUMN_TERMS + k) = v;
            }
            *self.fault_kind.add(i) = r.fault_kind as u8;
            *self.fault_surface.add(i) = r.fault_surface as u8;
            *self.fault_active.add(i) = r.fault_active;
            *self.termination_code.add(i) = r.termination_code();
        }
    }
}
