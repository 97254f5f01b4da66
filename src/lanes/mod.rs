//! A structure-of-arrays batch of vehicles: the physics of up to W vehicles advanced together,
//! one vehicle per SIMD lane.
//!
//! A control step of a lane is exactly the step of [`crate::simulator::Simulator::step`]: the
//! held inputs of docs/model.md §5.3, `substeps` RK4 sub-steps of the §6.2 right-hand side with
//! the quaternion renormalised after each (§7). [`step`] gathers the vehicles' states and held
//! inputs into lanes of W (8 with AVX-512, 4 with AVX2 + FMA, 1 otherwise), runs the lane
//! kernel of [`physics`] and scatters the new states back, with the air data and the bank angle of
//! the end of the step for the envelope (§8) and the observation. A last group of fewer than W
//! vehicles is padded with copies of its first one.
//!
//! Dispatch: the instruction set is detected once at run time ([`simd_path`]) through `pulp`,
//! which compiles the kernel inside `#[target_feature]` functions for x86-64-v3 (AVX2, FMA) and
//! x86-64-v4 (AVX-512); one build runs on any x86-64. `HSV_ENV_SIMD=scalar|avx2|avx512` selects a
//! lower path (for measurements). Exactness: every lane operation is an IEEE operation of its own
//! lane ([`vector`]) and the transcendentals are built from them ([`math`]), so a vehicle's
//! trajectory is bit-for-bit the same on every path, at every width and in every lane, alone or
//! in a batch. Against the scalar reference it differs by the rounding of atan2, exp and ln
//! (≈ 1e-16 relative per call; see `tests/lanes.rs` for the bound over an episode).

// Lane code indexes several arrays by the same lane or component index.
#![allow(clippy::needless_range_loop)]

pub mod math;
pub mod physics;
pub mod vector;

use std::sync::OnceLock;

pub use vector::{Lhs, Real, M, V};

use crate::dynamics::{AirData, HeldInputs, StateVector, Uncertainty};
use crate::simulator::CONTROL_PERIOD_S;
use physics::{Air, Held};

/// The instruction set the lane kernel runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdPath {
    /// One lane, baseline instructions.
    Scalar,
    /// Four lanes, x86-64-v3 (AVX2 + FMA).
    Avx2,
    /// Eight lanes, x86-64-v4 (AVX-512 F/DQ/BW/CD/VL).
    Avx512,
}

impl SimdPath {
    /// Every path, lowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512];

    /// Its name (`"scalar"`, `"avx2"`, `"avx512"`).
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Scalar => "scalar",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }

    /// Lanes per group.
    pub fn lanes(self) -> usize {
        match self {
            SimdPath::Scalar => 1,
            SimdPath::Avx2 => 4,
            SimdPath::Avx512 => 8,
        }
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            SimdPath::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => pulp::x86::V3::try_new().is_some(),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => pulp::x86::V4::try_new().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The best path this CPU can run at or below this one (what a kernel asked for this path
    /// runs on).
    pub fn at_most(self) -> SimdPath {
        SimdPath::ALL
            .into_iter()
            .rev()
            .find(|p| *p <= self && p.available())
            .unwrap_or(SimdPath::Scalar)
    }
}

/// The path every lane step of this process takes: the best available, or the one named by
/// `HSV_ENV_SIMD` if it is available and lower. Chosen once, so that the single env and the
/// batches always agree.
pub fn simd_path() -> SimdPath {
    static PATH: OnceLock<SimdPath> = OnceLock::new();
    *PATH.get_or_init(|| {
        let best = SimdPath::Avx512.at_most();
        match std::env::var("HSV_ENV_SIMD") {
            Ok(name) => SimdPath::ALL
                .into_iter()
                .find(|p| p.name() == name && *p <= best)
                .unwrap_or(best),
            Err(_) => best,
        }
    })
}

/// One vehicle's control step: its state, what is held over the step, and the vehicle.
#[derive(Clone, Copy, Debug)]
pub struct LaneJob {
    /// The state at t_k (docs/model.md §1).
    pub x: StateVector,
    /// r(t_k), I_C, I_C⁻¹ and the surface commands (docs/model.md §5.3).
    pub held: HeldInputs,
    /// The episode's model errors.
    pub unc: Uncertainty,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Thrust (N).
    pub thrust_n: f64,
    /// RK4 sub-steps of the control period.
    pub substeps: u32,
}

impl Default for LaneJob {
    fn default() -> Self {
        let eye = nalgebra::Matrix3::identity();
        Self {
            x: StateVector::zeros(),
            held: HeldInputs {
                shift_b: nalgebra::Vector3::zeros(),
                inertia_c: eye,
                inertia_c_inv: eye,
                surface_cmd: nalgebra::Vector3::zeros(),
                surfaces: crate::fault::SurfaceFactors::intact(),
            },
            unc: Uncertainty::default(),
            mass_kg: 1.0,
            thrust_n: 0.0,
            substeps: 1,
        }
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
        _ => run::<1>(jobs, out, &|x, h| physics::derivative(x, h)),
    }
}

/// Eight standard normal draws from eight pairs (u₁ ∈ (0, 1], u₂ ∈ [0, 1)): [`math::box_muller`]
/// in one 8-lane vector on [`simd_path`] (the sensor noise of a control step). The same bits on
/// every path.
pub fn normals8(u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
    normals8_with(simd_path(), u1, u2)
}

/// [`normals8`] on a given path (the best available one at or below it).
pub fn normals8_with(path: SimdPath, u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
    match path.at_most() {
        // SAFETY (both arms): `at_most` returns only a path whose features pulp found on this CPU.
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 => unsafe { isa::normals8_v4(u1, u2) },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => unsafe { isa::normals8_v3(u1, u2) },
        _ => math::box_muller(V(u1), V(u2)).0,
    }
}

/// The kernels compiled for x86-64-v3 and x86-64-v4 (pulp's `V3` and `V4` feature sets).
#[cfg(target_arch = "x86_64")]
mod isa {
    use super::{math, physics, run, Held, LaneJob, LaneResult, V};

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    pub(super) fn normals8_v3(u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
        math::box_muller(V(u1), V(u2)).0
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    pub(super) fn normals8_v4(u1: [f64; 8], u2: [f64; 8]) -> [f64; 8] {
        math::box_muller(V(u1), V(u2)).0
    }

    #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c")]
    fn derivative4(x: &[V<4>; 16], hd: &Held<4>) -> [V<4>; 16] {
        physics::derivative(x, hd)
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
    fn derivative1(x: &[V<1>; 16], hd: &Held<1>) -> [V<1>; 16] {
        physics::derivative(x, hd)
    }

    #[target_feature(
        enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt,f16c,avx512f,avx512dq,avx512bw,avx512cd,avx512vl"
    )]
    fn derivative8(x: &[V<8>; 16], hd: &Held<8>) -> [V<8>; 16] {
        physics::derivative(x, hd)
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
type Rhs<'f, const W: usize> = dyn Fn(&[V<W>; 16], &Held<W>) -> [V<W>; 16] + 'f;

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
    let z = V::splat(0.0);
    let mut x = [z; 16];
    let mut held = Held {
        r: [z; 3],
        ic: [z; 9],
        ici: [z; 9],
        cmd: [z; 3],
        eff: [z; 3],
        inv_tau: [z; 3],
        rate: [z; 3],
        k: [z; 6],
        density: z,
        inv_mass: z,
        thrust: z,
    };
    for l in 0..W {
        let j = &jobs[if l < jobs.len() { l } else { 0 }];
        for i in 0..16 {
            x[i].0[l] = j.x[i];
        }
        for i in 0..3 {
            held.r[i].0[l] = j.held.shift_b[i];
            held.cmd[i].0[l] = j.held.surface_cmd[i];
            held.eff[i].0[l] = j.held.surfaces.effectiveness[i];
            held.inv_tau[i].0[l] = 1.0 / j.held.surfaces.tau_s[i];
            held.rate[i].0[l] = j.held.surfaces.rate_limit_rad_s[i];
        }
        for i in 0..9 {
            held.ic[i].0[l] = j.held.inertia_c[(i / 3, i % 3)];
            held.ici[i].0[l] = j.held.inertia_c_inv[(i / 3, i % 3)];
        }
        for i in 0..6 {
            held.k[i].0[l] = j.unc.aero_scale[i];
        }
        held.density.0[l] = j.unc.density_scale;
        held.inv_mass.0[l] = 1.0 / j.mass_kg;
        held.thrust.0[l] = j.thrust_n;
    }
    let substeps = jobs[0].substeps;
    let h = CONTROL_PERIOD_S / substeps as f64;
    for _ in 0..substeps {
        physics::rk4(&mut x, h, &held, f);
    }
    let air: Air<W> = physics::air_data(&x, held.density);
    let mu = physics::bank(&x, &air);
    for (l, o) in out.iter_mut().enumerate() {
        for i in 0..16 {
            o.x[i] = x[i].0[l];
        }
        o.air = AirData {
            altitude_m: air.altitude.0[l],
            airspeed_m_s: air.airspeed.0[l],
            alpha_rad: air.alpha.0[l],
            beta_rad: air.beta.0[l],
            mach: air.mach.0[l],
            qbar_pa: air.qbar.0[l],
            density_kg_m3: air.density.0[l],
            gravity_m_s2: air.gravity.0[l],
        };
        o.mu_rad = mu.0[l];
    }
}
