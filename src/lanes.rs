//! The batch of vehicles in lanes: the physics of up to W vehicles advanced together, one vehicle
//! per SIMD lane, on the instruction set chosen at run time ([`crate::num::simd_path`]).
//!
//! A control step of a lane is the control step of docs/model.md §5.3 and §7 as
//! [`crate::physics::dynamics::control_step`] writes it, once, over [`crate::num::Real`]: the inputs held,
//! `substeps` RK4 sub-steps of the §6.2 right-hand side [`crate::physics::dynamics::derivative`], the
//! quaternion renormalised after each. [`step`] gathers the vehicles' states and held inputs
//! into lanes of W (8 with AVX-512, 4 with AVX2 + FMA, 1 otherwise), runs that step and scatters
//! the new states back, with the air data and the bank angle of the end of the step for the
//! envelope (§8) and the observation. A last group of fewer than W vehicles is padded with copies
//! of its first one; a single vehicle runs in one lane.
//!
//! Dispatch: the right-hand side is compiled inside `#[target_feature]` functions for x86-64-v3
//! (AVX2, FMA) and x86-64-v4 (AVX-512), so that one build runs on any x86-64. Exactness: every
//! lane operation is an IEEE operation of its own lane and the transcendentals are built from
//! them ([`crate::num::math`]), so a vehicle's trajectory is bit-for-bit the same on every path,
//! at every width and in every lane, alone or in a batch, and the same as the `f64` physics of
//! the `Simulator` (which steps through here).

use crate::num::{simd_path, Real, SimdPath, V};
use crate::physics::dynamics::{self, AirData, Held, HeldInputs, State, StateVector, Uncertainty};

/// One vehicle's control step: its state, what is held over the step, and its model errors.
#[derive(Clone, Copy, Debug)]
pub struct LaneJob {
    /// The state at t_k (docs/model.md §1).
    pub x: StateVector,
    /// r(t_k), I_C, I_C⁻¹, the actuators, mass and thrust (docs/model.md §5.3).
    pub held: HeldInputs,
    /// The episode's model errors.
    pub unc: Uncertainty,
    /// RK4 sub-steps of the control period.
    pub substeps: u32,
}

impl Default for LaneJob {
    /// The nominal vehicle at rest at the origin with no shift, one sub-step (built once, then
    /// copied: a batch step makes a group of these to write its jobs into).
    fn default() -> Self {
        static TEMPLATE: std::sync::OnceLock<LaneJob> = std::sync::OnceLock::new();
        *TEMPLATE.get_or_init(|| {
            let vehicle = crate::physics::vehicle::Vehicle::default();
            LaneJob {
                x: StateVector::zeros(),
                held: HeldInputs::new(
                    &vehicle,
                    nalgebra::Vector3::zeros(),
                    1.0,
                    nalgebra::Vector3::zeros(),
                ),
                unc: Uncertainty::default(),
                substeps: 1,
            }
        })
    }
}

/// A vehicle at the end of its control step.
#[derive(Clone, Copy, Debug, Default)]
pub struct LaneResult {
    /// The state at t_k+1.
    pub x: StateVector,
    /// Its air data.
    pub air: AirData,
    /// Its bank angle μ (rad).
    pub mu_rad: f64,
}

/// Advances every job one control period on [`simd_path`]; `out[i]` receives job i.
pub fn step(jobs: &[LaneJob], out: &mut [LaneResult]) {
    step_with(simd_path(), jobs, out);
}

/// [`step`] on a given path (the best available one at or below it).
pub fn step_with(path: SimdPath, jobs: &[LaneJob], out: &mut [LaneResult]) {
    assert_eq!(jobs.len(), out.len(), "one result per job");
    match path.at_most() {
        // SAFETY (both arms): `at_most` returns only a path whose features pulp found on this CPU.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 => unsafe { isa::run8(jobs, out) },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => unsafe { isa::run4(jobs, out) },
        _ => run::<1>(jobs, out, &|x, h| dynamics::derivative(x, h)),
    }
}

/// The kernels compiled for x86-64-v3 and x86-64-v4 (pulp's `V3` and `V4` feature sets).
#[cfg(target_arch = "x86_64")]
mod isa {
    use super::{dynamics, run, Held, LaneJob, LaneResult, State, V};

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    fn derivative4(x: &State<V<4>>, hd: &Held<V<4>>) -> State<V<4>> {
        dynamics::derivative(x, hd)
    }

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    pub(super) fn run4(jobs: &[LaneJob], out: &mut [LaneResult]) {
        if jobs.len() == 1 {
            return run::<1>(jobs, out, &|x, h| derivative1(x, h));
        }
        run::<4>(jobs, out, &|x, h| derivative4(x, h))
    }

    /// One lane with the x86-64-v3 instructions (FMA in hardware): a single vehicle costs one
    /// lane, not a padded group (the bits are the same at every width).
    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    fn derivative1(x: &State<V<1>>, hd: &Held<V<1>>) -> State<V<1>> {
        dynamics::derivative(x, hd)
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    fn derivative8(x: &State<V<8>>, hd: &Held<V<8>>) -> State<V<8>> {
        dynamics::derivative(x, hd)
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    pub(super) fn run8(jobs: &[LaneJob], out: &mut [LaneResult]) {
        if jobs.len() == 1 {
            return run::<1>(jobs, out, &|x, h| derivative1(x, h));
        }
        run::<8>(jobs, out, &|x, h| derivative8(x, h))
    }
}

/// The right-hand side of one lane group, compiled for the group's instruction set.
type Rhs<'f, const W: usize> = dynamics::Rhs<'f, V<W>>;

#[inline(always)]
fn run<const W: usize>(jobs: &[LaneJob], out: &mut [LaneResult], f: &Rhs<'_, W>) {
    for (jc, oc) in jobs.chunks(W).zip(out.chunks_mut(W)) {
        if jc.iter().all(|j| j.substeps == jc[0].substeps) {
            group::<W>(jc, oc, f);
        } else {
            for (j, o) in jc.iter().zip(oc.iter_mut()) {
                group::<W>(std::slice::from_ref(j), std::slice::from_mut(o), f);
            }
        }
    }
}

#[inline(always)]
fn group<const W: usize>(jobs: &[LaneJob], out: &mut [LaneResult], f: &Rhs<'_, W>) {
    // Gather: lane l holds job l, the padding lanes copies of job 0.
    let job = |l: usize| &jobs[if l < jobs.len() { l } else { 0 }];
    let mut x = [V::splat(0.0); 16];
    for (i, xi) in x.iter_mut().enumerate() {
        *xi = V::from_lanes(|l| job(l).x[i]);
    }
    let held = Held::gather(|l| (&job(l).held, &job(l).unc));
    dynamics::control_step(&mut x, &held, jobs[0].substeps, f);
    let (air, wf) = dynamics::air_of_state(&x, held.density_scale);
    let mu = dynamics::bank(&x, &wf);
    for (l, o) in out.iter_mut().enumerate() {
        for (i, xi) in x.iter().enumerate() {
            o.x[i] = xi.lane(l);
        }
        o.air = air.lane(l);
        o.mu_rad = mu.lane(l);
    }
}
