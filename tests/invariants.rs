//! Physical and numerical invariants of the simulation (docs/model.md §1, §5–§7): the two rigid-body
//! forms agree, the wind-axis form of §6.3 matches the chain rule and finite differences, a free
//! body conserves angular momentum and energy, the quaternion stays unit, RK4 is fourth order,
//! runs are reproducible, symmetric flight stays symmetric, I_C is positive definite, trim zeroes
//! q̇, invalid input is rejected without side effects, and the batch equals its members.
//!
//! Random states come from seeded xoshiro generators (never OS entropy). Every check prints the
//! worst value it met (`cargo test --test invariants -- --nocapture`).

use hsv_env::dynamics::{
    self, idx, HeldInputs, StateVector, Uncertainty, WindAxisRates, STATE_DIM,
};
use hsv_env::integrator::rk4_step;
use hsv_env::shift::{ShiftProfileKind, ShiftSpec};
use hsv_env::simulator::{batch_seed, CONTROL_PERIOD_S};
use hsv_env::vehicle::Vehicle;
use hsv_env::{actuator, atmosphere};
use hsv_env::{aero, trim, InitialCondition, SimConfig, SimError, Simulator, SimulatorBatch};
use nalgebra::{Matrix3, SVector, Vector3};
use rand::Rng;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const DEG: f64 = std::f64::consts::PI / 180.0;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn uniform(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// A value with random sign and magnitude in [lo, hi): never zero.
fn signed(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    let m = uniform(rng, lo, hi);
    if rng.random::<bool>() {
        m
    } else {
        -m
    }
}

fn rand_vec(rng: &mut Xoshiro256PlusPlus, scale: f64) -> Vector3<f64> {
    Vector3::new(
        uniform(rng, -scale, scale),
        uniform(rng, -scale, scale),
        uniform(rng, -scale, scale),
    )
}

/// A shift in the allowed box |Δx| ≤ 2, |Δy|, |Δz| ≤ 0.5 m (docs/model.md §5, shift.rs limits).
fn rand_shift(rng: &mut Xoshiro256PlusPlus) -> Vector3<f64> {
    Vector3::new(
        uniform(rng, -2.0, 2.0),
        uniform(rng, -0.5, 0.5),
        uniform(rng, -0.5, 0.5),
    )
}

/// κ uniform in (0.02, 1].
fn rand_kappa(rng: &mut Xoshiro256PlusPlus) -> f64 {
    1.0 - 0.98 * rng.random::<f64>()
}

/// A flight condition near the envelope with non-zero β, μ, γ, χ and random body rates.
fn rand_condition(rng: &mut Xoshiro256PlusPlus, rate_scale: f64) -> InitialCondition {
    InitialCondition {
        altitude_m: uniform(rng, 25_000.0, 55_000.0),
        airspeed_m_s: uniform(rng, 3_000.0, 6_500.0),
        alpha_rad: uniform(rng, -3.0, 11.0) * DEG,
        beta_rad: signed(rng, 0.3, 4.5) * DEG,
        mu_rad: signed(rng, 3.0, 70.0) * DEG,
        gamma_rad: signed(rng, 1.0, 30.0) * DEG,
        chi_rad: signed(rng, 5.0, 170.0) * DEG,
        omega_b: rand_vec(rng, rate_scale),
    }
}

fn rand_surfaces(rng: &mut Xoshiro256PlusPlus) -> Vector3<f64> {
    rand_vec(rng, 20.0 * DEG)
}

/// |a − b| / max(|b|, floor).
fn rel_vec(a: &Vector3<f64>, b: &Vector3<f64>, floor: f64) -> f64 {
    (a - b).norm() / b.norm().max(floor)
}

fn state_bits(x: &StateVector) -> [u64; STATE_DIM] {
    std::array::from_fn(|i| x[i].to_bits())
}

fn vec_bits(v: &Vector3<f64>) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// Everything observable of a simulator, as bits (for "unchanged" and "identical" checks).
fn sim_bits(s: &Simulator) -> (Vec<u64>, u64) {
    let mut v: Vec<u64> = state_bits(s.state()).to_vec();
    v.extend(vec_bits(&s.shift_b()));
    v.extend(vec_bits(&s.command_rad()));
    v.extend(s.inertia_c().iter().map(|x| x.to_bits()));
    v.push(s.time().to_bits());
    (v, s.step_index())
}

fn fmt_list(v: &[f64], sci: bool) -> String {
    let items: Vec<String> = v
        .iter()
        .map(|x| {
            if sci {
                format!("{x:.3e}")
            } else {
                format!("{x:.3}")
            }
        })
        .collect();
    format!("[{}]", items.join(", "))
}

fn quat_norm(x: &StateVector) -> f64 {
    x.fixed_rows::<4>(idx::QUAT).norm()
}

/// [`dynamics::rigid_body_cm`] in nalgebra types (m in kg, matrices as matrices).
#[allow(clippy::too_many_arguments)]
fn rigid_body_cm(
    m: f64,
    i_c: &Matrix3<f64>,
    i_c_inv: &Matrix3<f64>,
    r: &Vector3<f64>,
    vel: &Vector3<f64>,
    omega: &Vector3<f64>,
    force: &Vector3<f64>,
    moment: &Vector3<f64>,
    g_b: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let (vd, wd) = dynamics::rigid_body_cm(
        1.0 / m,
        &dynamics::rows(i_c),
        &dynamics::rows(i_c_inv),
        &(*r).into(),
        &(*vel).into(),
        &(*omega).into(),
        &(*force).into(),
        &(*moment).into(),
        &(*g_b).into(),
    );
    (vd.into(), wd.into())
}

/// [`rk4_step`] on an nalgebra vector.
fn rk4_vector<const N: usize>(
    x: &SVector<f64, N>,
    h: f64,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let a: [f64; N] = std::array::from_fn(|i| x[i]);
    let next = rk4_step(&a, h, |s: &[f64; N]| {
        let y = f(&SVector::from(*s));
        std::array::from_fn(|i| y[i])
    });
    SVector::from(next)
}

// ---------------------------------------------------------------------------------------------
// 1. docs/model.md §6.1 (Bacon–Gregory about O) = §6.2 (centre of mass + Varignon)
// ---------------------------------------------------------------------------------------------

#[test]
fn bacon_gregory_equals_centre_of_mass_form() {
    const TOL: f64 = 1e-9;
    let mut rng = rng(0x61_62);
    let (mut worst_v, mut worst_w) = (0.0_f64, 0.0_f64);
    // Synthetic loads of realistic magnitude.
    for k in 0..2000 {
        let ixz = if k % 2 == 0 {
            0.0
        } else {
            uniform(&mut rng, -2.0e5, 2.0e5)
        };
        let veh = Vehicle::new(ixz, 0.0);
        let m = veh.mass_kg;
        let r = rand_shift(&mut rng);
        let kappa = rand_kappa(&mut rng);
        let i_o = veh.inertia_about_o(&r, kappa);
        let i_c = veh.inertia_about_c(&r, kappa);
        let i_c_inv = i_c.try_inverse().expect("I_C regular");
        let omega = rand_vec(&mut rng, 0.5);
        let vel = Vector3::new(
            uniform(&mut rng, 2_000.0, 7_000.0),
            uniform(&mut rng, -300.0, 300.0),
            uniform(&mut rng, -200.0, 800.0),
        );
        let force = Vector3::new(
            uniform(&mut rng, -4.0e5, 2.0e5),
            uniform(&mut rng, -2.0e5, 2.0e5),
            uniform(&mut rng, -4.0e6, 2.0e5),
        );
        let moment = rand_vec(&mut rng, 3.0e6);
        let g_b = rand_vec(&mut rng, 1.0).normalize() * uniform(&mut rng, 9.6, 9.81);
        let (vd1, wd1) =
            dynamics::rigid_body_bacon_gregory(m, &i_o, &r, &vel, &omega, &force, &moment, &g_b);
        let (vd2, wd2) = rigid_body_cm(m, &i_c, &i_c_inv, &r, &vel, &omega, &force, &moment, &g_b);
        let ev = rel_vec(&vd1, &vd2, 1e-6);
        let ew = rel_vec(&wd1, &wd2, 1e-9);
        worst_v = worst_v.max(ev);
        worst_w = worst_w.max(ew);
        assert!(
            ev < TOL && ew < TOL,
            "§6.1 ≠ §6.2 at sample {k}: r = {r:?}, κ = {kappa}: V̇ {vd1:?} vs {vd2:?} (rel {ev:e}), \
             ω̇ {wd1:?} vs {wd2:?} (rel {ew:e})"
        );
    }
    eprintln!("§6.1 vs §6.2, synthetic loads: worst rel V̇ {worst_v:.2e}, ω̇ {worst_w:.2e}");

    // The real loads (aero + gravity) at random states near the flight envelope.
    let (mut worst_v, mut worst_w) = (0.0_f64, 0.0_f64);
    for k in 0..300 {
        let veh = Vehicle::new(if k % 3 == 0 { 5.0e4 } else { 0.0 }, 0.0);
        let ic = rand_condition(&mut rng, 0.5);
        let x = ic.state(&rand_surfaces(&mut rng));
        let unc = Uncertainty {
            aero_scale: std::array::from_fn(|_| uniform(&mut rng, 0.7, 1.3)),
            density_scale: uniform(&mut rng, 0.8, 1.2),
        };
        let (_, ld) = dynamics::loads_at(&x, &veh, &unc);
        let (force_b, moment_o_b, gravity_b) = (
            Vector3::from(ld.force_b),
            Vector3::from(ld.moment_o_b),
            Vector3::from(ld.gravity_b),
        );
        let r = rand_shift(&mut rng);
        let kappa = rand_kappa(&mut rng);
        let i_o = veh.inertia_about_o(&r, kappa);
        let i_c = veh.inertia_about_c(&r, kappa);
        let i_c_inv = i_c.try_inverse().expect("I_C regular");
        let vel = dynamics::block3(&x, idx::VEL);
        let omega = dynamics::block3(&x, idx::OMEGA);
        let args = (&r, &vel, &omega, &force_b, &moment_o_b, &gravity_b);
        let (vd1, wd1) = dynamics::rigid_body_bacon_gregory(
            veh.mass_kg,
            &i_o,
            args.0,
            args.1,
            args.2,
            args.3,
            args.4,
            args.5,
        );
        let (vd2, wd2) = rigid_body_cm(
            veh.mass_kg,
            &i_c,
            &i_c_inv,
            args.0,
            args.1,
            args.2,
            args.3,
            args.4,
            args.5,
        );
        let ev = rel_vec(&vd1, &vd2, 1e-6);
        let ew = rel_vec(&wd1, &wd2, 1e-9);
        worst_v = worst_v.max(ev);
        worst_w = worst_w.max(ew);
        assert!(
            ev < TOL && ew < TOL,
            "§6.1 ≠ §6.2 with real loads at sample {k}: rel V̇ {ev:e}, ω̇ {ew:e}"
        );
    }
    eprintln!("§6.1 vs §6.2, real loads: worst rel V̇ {worst_v:.2e}, ω̇ {worst_w:.2e}");
}

// ---------------------------------------------------------------------------------------------
// 2. docs/model.md §6.3 wind-axis form = chain rule of the §6.2 derivative = central differences
// ---------------------------------------------------------------------------------------------

fn rates_array(w: &WindAxisRates) -> [f64; 6] {
    [
        w.airspeed_dot,
        w.alpha_dot,
        w.beta_dot,
        w.mu_dot,
        w.gamma_dot,
        w.chi_dot,
    ]
}

const RATE_NAMES: [&str; 6] = ["V̇", "α̇", "β̇", "μ̇", "γ̇", "χ̇"];

/// A random state with its held inputs and the wind-axis rates by the three routes.
struct WindCase {
    formula: [f64; 6],
    formula_no_coupling: [f64; 6],
    chain: [f64; 6],
    central: [f64; 6],
    /// Size of the terms entering each rate (absolute floor of the round-off comparison).
    scale: [f64; 6],
}

fn wind_case(rng: &mut Xoshiro256PlusPlus, fd_step_s: f64) -> WindCase {
    let veh = Vehicle::default();
    let m = veh.mass_kg;
    let ic = rand_condition(rng, 0.3);
    let x = ic.state(&rand_surfaces(rng));
    let held = HeldInputs::new(&veh, rand_shift(rng), rand_kappa(rng), rand_surfaces(rng));
    let unc = Uncertainty::default();
    let dx = dynamics::state_derivative(&x, &unc, &held);
    let force_b = Vector3::from(dynamics::loads_at(&x, &veh, &unc).1.force_b);
    let omega = dynamics::block3(&x, idx::OMEGA);
    let omega_dot = dynamics::block3(&dx, idx::OMEGA);
    let r = held.shift_b;
    // The inertial coupling force of the shift, −m(ω̇×r + ω×(ω×r)) (docs/model.md §6.3).
    let coupling = -m * (omega_dot.cross(&r) + omega.cross(&omega.cross(&r)));
    let (v, alpha, beta, mu, gamma, chi) = dynamics::wind_axis_angles(&x);
    let c_wb = dynamics::dcm_wb(alpha, beta);
    let g = atmosphere::gravity(-x[idx::POS + 2]);
    let f_w = c_wb * (force_b + coupling);
    let f_w_nc = c_wb * force_b;
    let formula = rates_array(&dynamics::wind_axis_rates(
        m, g, v, alpha, beta, mu, gamma, &omega, &f_w,
    ));
    let formula_no_coupling = rates_array(&dynamics::wind_axis_rates(
        m, g, v, alpha, beta, mu, gamma, &omega, &f_w_nc,
    ));
    let chain = rates_array(&dynamics::wind_axis_rates_chain_rule(&x, &dx));
    let plus = dynamics::wind_axis_angles(&(x + dx * fd_step_s));
    let minus = dynamics::wind_axis_angles(&(x - dx * fd_step_s));
    let d = |a: f64, b: f64| (a - b) / (2.0 * fd_step_s);
    let central = [
        d(plus.0, minus.0),
        d(plus.1, minus.1),
        d(plus.2, minus.2),
        d(plus.3, minus.3),
        d(plus.4, minus.4),
        d(plus.5, minus.5),
    ];
    let _ = chi;
    let accel_scale = f_w.norm() / m + g;
    let angle_scale = omega.norm() + accel_scale / v;
    WindCase {
        formula,
        formula_no_coupling,
        chain,
        central,
        scale: [
            accel_scale,
            angle_scale,
            angle_scale,
            angle_scale,
            angle_scale,
            angle_scale,
        ],
    }
}

#[test]
fn wind_axis_form_matches_chain_rule_and_finite_differences() {
    const TOL_CHAIN: f64 = 1e-9;
    const TOL_FD: f64 = 1e-5;
    const H_FD: f64 = 1e-4;
    let mut rng = rng(0x63);
    let mut worst_chain = [0.0_f64; 6];
    let mut worst_fd_formula = [0.0_f64; 6];
    let mut worst_fd_chain = [0.0_f64; 6];
    let mut biggest_without_coupling = [0.0_f64; 6];
    let mut failures = Vec::new();
    for k in 0..400 {
        let c = wind_case(&mut rng, H_FD);
        for i in 0..6 {
            let ref_chain = c.chain[i];
            // Round-off comparison: relative to the rate, with the size of the terms that make
            // it as the absolute floor for near-zero rates.
            let e = (c.formula[i] - ref_chain).abs() / ref_chain.abs().max(c.scale[i]);
            worst_chain[i] = worst_chain[i].max(e);
            if e >= TOL_CHAIN {
                // docs/model.md §6.3 FINDING if this fires: the wind-axis formula for this rate
                // disagrees with the analytic chain rule of the §6.2 state derivative.
                failures.push(format!(
                    "sample {k}: §6.3 {} = {:e}, chain rule {:e}, rel {e:e}",
                    RATE_NAMES[i], c.formula[i], ref_chain
                ));
            }
            let e_nc =
                (c.formula_no_coupling[i] - ref_chain).abs() / ref_chain.abs().max(c.scale[i]);
            biggest_without_coupling[i] = biggest_without_coupling[i].max(e_nc);
            // Central differences: truncation O(h²), floor 1e-3 (rad/s or m/s²).
            let fd = c.central[i];
            let floor = 1e-3;
            let e1 = (c.formula[i] - fd).abs() / fd.abs().max(floor);
            let e2 = (c.chain[i] - fd).abs() / fd.abs().max(floor);
            worst_fd_formula[i] = worst_fd_formula[i].max(e1);
            worst_fd_chain[i] = worst_fd_chain[i].max(e2);
            if e1 >= TOL_FD || e2 >= TOL_FD {
                failures.push(format!(
                    "sample {k}: {} central difference {fd:e}, §6.3 {:e} (rel {e1:e}), chain {:e} \
                     (rel {e2:e})",
                    RATE_NAMES[i], c.formula[i], c.chain[i]
                ));
            }
        }
    }
    for i in 0..6 {
        eprintln!(
            "§6.3 {}: formula vs chain rule {:.2e}; vs central diff: formula {:.2e}, chain {:.2e}; \
             formula without the coupling force {:.2e}",
            RATE_NAMES[i],
            worst_chain[i],
            worst_fd_formula[i],
            worst_fd_chain[i],
            biggest_without_coupling[i]
        );
    }
    assert!(
        failures.is_empty(),
        "docs/model.md §6.3 disagreements ({}):\n{}",
        failures.len(),
        failures[..failures.len().min(20)].join("\n")
    );
    // The comparison is sharp enough to see the shift's inertial coupling force: leaving it out
    // of F_w must break the agreement by orders of magnitude for α̇, β̇, μ̇, γ̇, χ̇ and V̇.
    for i in 0..6 {
        assert!(
            biggest_without_coupling[i] > 1e3 * TOL_CHAIN,
            "{} insensitive to the coupling force ({:e})",
            RATE_NAMES[i],
            biggest_without_coupling[i]
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Free rigid body with a shift: H_C (inertial) and T conserved
// ---------------------------------------------------------------------------------------------

type FreeState = SVector<f64, 7>;

#[test]
fn free_body_conserves_angular_momentum_and_energy() {
    const TOL: f64 = 1e-9;
    let veh = Vehicle::default();
    let m = veh.mass_kg;
    let r = Vector3::new(0.8, -0.3, 0.25);
    let kappa = 0.05;
    let i_c = veh.inertia_about_c(&r, kappa);
    let i_c_inv = i_c.try_inverse().unwrap();
    let zero = Vector3::zeros();
    let rhs = |y: &FreeState| -> FreeState {
        let w = Vector3::new(y[0], y[1], y[2]);
        let q = [y[3], y[4], y[5], y[6]];
        let (_, wd) = rigid_body_cm(m, &i_c, &i_c_inv, &r, &zero, &w, &zero, &zero, &zero);
        let qd = dynamics::quaternion_rate(&q, &w.into());
        FreeState::from_column_slice(&[wd.x, wd.y, wd.z, qd[0], qd[1], qd[2], qd[3]])
    };
    let q0 = dynamics::quaternion_from_dcm(
        &(dynamics::rot1(0.4) * dynamics::rot2(-0.3) * dynamics::rot3(1.2)).transpose(),
    );
    let w0 = Vector3::new(0.25, 0.15, -0.2);
    let mut y = FreeState::from_column_slice(&[w0.x, w0.y, w0.z, q0[0], q0[1], q0[2], q0[3]]);
    let momentum = |y: &FreeState| {
        let w = Vector3::new(y[0], y[1], y[2]);
        dynamics::matrix(&dynamics::dcm_nb(&[y[3], y[4], y[5], y[6]])) * (i_c * w)
    };
    let energy = |y: &FreeState| {
        let w = Vector3::new(y[0], y[1], y[2]);
        0.5 * w.dot(&(i_c * w))
    };
    let (h0, t0) = (momentum(&y), energy(&y));
    let (mut worst_h, mut worst_t, mut max_dw) = (0.0_f64, 0.0_f64, 0.0_f64);
    let h = 2e-3;
    for _ in 0..50_000 {
        // 100 s
        y = rk4_vector(&y, h, rhs);
        let n = y.fixed_rows::<4>(3).norm();
        y.fixed_rows_mut::<4>(3).unscale_mut(n);
        worst_h = worst_h.max((momentum(&y) - h0).norm() / h0.norm());
        worst_t = worst_t.max(((energy(&y) - t0) / t0).abs());
        max_dw = max_dw.max((Vector3::new(y[0], y[1], y[2]) - w0).norm());
    }
    eprintln!(
        "free body 100 s, h = {h}: worst rel |ΔH_n| {worst_h:.2e}, |ΔT| {worst_t:.2e}; \
         max |ω − ω0| = {max_dw:.3} rad/s"
    );
    // Non-trivial: ω wanders in body axes (asymmetric, shifted inertia), so H_n is conserved only
    // if q̇ and C_nb use the same convention.
    assert!(max_dw > 0.05, "ω barely moved ({max_dw})");
    assert!(worst_h < TOL, "H_n drift {worst_h:e}");
    assert!(worst_t < TOL, "T drift {worst_t:e}");
}

// ---------------------------------------------------------------------------------------------
// 4. Unit quaternion along an open-loop simulator run
// ---------------------------------------------------------------------------------------------

#[test]
fn quaternion_stays_unit_over_open_loop_run() {
    let config = SimConfig {
        shift: ShiftSpec::step(Vector3::new(0.05, 0.01, -0.01), 0.5),
        ..SimConfig::default()
    };
    let mut sim = Simulator::new(config).unwrap();
    let cmd = sim.command_rad();
    let mut worst = 0.0_f64;
    let mut max_rate = 0.0_f64;
    for _ in 0..1000 {
        sim.step(&cmd).unwrap();
        let x = sim.state();
        assert!(x.iter().all(|v| v.is_finite()), "non-finite state");
        worst = worst.max((quat_norm(x) - 1.0).abs());
        max_rate = max_rate.max(dynamics::block3(x, idx::OMEGA).amax());
    }
    eprintln!("10 s open loop: max |‖q‖ − 1| = {worst:.2e}, max body rate {max_rate:.3} rad/s");
    assert!(worst < 1e-12, "‖q‖ − 1 = {worst:e}");
}

// ---------------------------------------------------------------------------------------------
// 5. RK4 order and sub-step convergence on the real model
// ---------------------------------------------------------------------------------------------

fn run_substeps(config: SimConfig, substeps: u32, steps: usize) -> StateVector {
    let mut sim = Simulator::new(SimConfig { substeps, ..config }).unwrap();
    let cmd = sim.command_rad();
    for _ in 0..steps {
        sim.step(&cmd).unwrap();
    }
    *sim.state()
}

/// A weighted error: body rates (rad/s) + quaternion + |ΔV_b| / V. (Positions are left out:
/// at ~2 km from the origin their accumulated round-off, ~1e-10 m, hides the RK4 error beyond
/// 4 sub-steps.)
fn weighted_error(a: &StateVector, b: &StateVector) -> f64 {
    let d_w = (dynamics::block3(a, idx::OMEGA) - dynamics::block3(b, idx::OMEGA)).norm();
    let d_q = (a.fixed_rows::<4>(idx::QUAT) - b.fixed_rows::<4>(idx::QUAT)).norm();
    let vb = dynamics::block3(b, idx::VEL);
    let d_v = (dynamics::block3(a, idx::VEL) - vb).norm() / vb.norm();
    d_w + d_q + d_v
}

#[test]
fn rk4_is_fourth_order_on_the_flight_model() {
    // Smooth case: the §9 shift held from t = 0 (so the RHS is smooth inside every control
    // step), surfaces held at trim (δ̇ ≡ 0, no rate limit), 0.5 s of flight.
    let config = SimConfig {
        shift: ShiftSpec::step(Vector3::new(0.3, 0.1, 0.05), 0.0),
        ..SimConfig::default()
    };
    let steps = 50;
    let reference = run_substeps(config, 128, steps);
    let ns = [1_u32, 2, 4, 8];
    let errs: Vec<f64> = ns
        .iter()
        .map(|&n| weighted_error(&run_substeps(config, n, steps), &reference))
        .collect();
    let rate_errs: Vec<f64> = ns
        .iter()
        .map(|&n| {
            let x = run_substeps(config, n, steps);
            (dynamics::block3(&x, idx::OMEGA) - dynamics::block3(&reference, idx::OMEGA)).norm()
        })
        .collect();
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let rate_orders: Vec<f64> = rate_errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!(
        "RK4 errors vs 128 sub-steps at 0.5 s, n = {ns:?}: weighted {}, |Δω| {}",
        fmt_list(&errs, true),
        fmt_list(&rate_errs, true)
    );
    eprintln!(
        "observed orders: weighted {}, |Δω| {}",
        fmt_list(&orders, false),
        fmt_list(&rate_orders, false)
    );
    for (k, (&p, &pw)) in orders.iter().zip(&rate_orders).enumerate().take(2) {
        assert!(
            (3.5..=4.5).contains(&p),
            "order {p} between n = {} and {}",
            ns[k],
            ns[k + 1]
        );
        assert!(
            (3.5..=4.5).contains(&pw),
            "rate order {pw} between n = {} and {}",
            ns[k],
            ns[k + 1]
        );
    }
}

#[test]
fn two_and_ten_substeps_agree_on_zero_input_case() {
    // docs/model.md §7/§9: zero input, step r̄ = [0.3, 0.1, 0.05] at t0 = 0.505 s, 3 s.
    let config = SimConfig {
        shift: ShiftSpec::step(Vector3::new(0.3, 0.1, 0.05), 0.505),
        ..SimConfig::default()
    };
    let x2 = run_substeps(config, 2, 300);
    let x10 = run_substeps(config, 10, 300);
    let a2 = dynamics::wind_axis_angles(&x2);
    let a10 = dynamics::wind_axis_angles(&x10);
    let w2 = dynamics::block3(&x2, idx::OMEGA);
    let w10 = dynamics::block3(&x10, idx::OMEGA);
    let rel_w = rel_vec(&w2, &w10, 1e-12);
    let rel_state = (x2 - x10).norm() / x10.norm();
    let names = ["V", "α", "β", "μ", "γ", "χ"];
    let v2 = [a2.0, a2.1, a2.2, a2.3, a2.4, a2.5];
    let v10 = [a10.0, a10.1, a10.2, a10.3, a10.4, a10.5];
    let mut worst_angle = 0.0_f64;
    for i in 0..6 {
        let e = ((v2[i] - v10[i]) / v10[i].abs().max(1e-3)).abs();
        eprintln!(
            "2 vs 10 sub-steps at 3 s: {} {:.10e} vs {:.10e} (rel {e:.2e})",
            names[i], v2[i], v10[i]
        );
        worst_angle = worst_angle.max(e);
    }
    let dq = (x2.fixed_rows::<4>(idx::QUAT) - x10.fixed_rows::<4>(idx::QUAT)).norm();
    eprintln!(
        "2 vs 10 sub-steps at 3 s: rel |Δω| {rel_w:.2e}, |Δq| {dq:.2e}, rel |Δx| (whole state) \
         {rel_state:.2e}, worst wind angle {worst_angle:.2e}"
    );
    // Measured: ~1e-9 in the rates, ~6e-9 in the wind angles; 1e-6 keeps two decades of margin
    // (tighter than the 1e-4 the brief suggests).
    assert!(rel_w < 1e-6, "rates differ by {rel_w:e}");
    assert!(dq < 1e-6, "attitude differs by {dq:e}");
    assert!(worst_angle < 1e-6, "wind angles differ by {worst_angle:e}");
    assert!(rel_state < 1e-6, "state differs by {rel_state:e}");
}

// ---------------------------------------------------------------------------------------------
// 6. Reproducibility
// ---------------------------------------------------------------------------------------------

fn random_shift_config(seed: u64) -> SimConfig {
    SimConfig {
        shift: ShiftSpec {
            kind: ShiftProfileKind::Random,
            vector_m: Vector3::new(0.4, 0.15, 0.1),
            onset_s: 0.3,
            ramp_time_s: 1.0,
            frequency_hz: 2.0,
        },
        seed,
        ..SimConfig::default()
    }
}

/// A deterministic, varied command sequence around the trim.
fn command(k: usize, trim: &Vector3<f64>, phase: f64) -> Vector3<f64> {
    let t = k as f64 * CONTROL_PERIOD_S;
    trim + Vector3::new(
        0.5 * DEG * (3.0 * t + phase).sin(),
        0.3 * DEG * (2.0 * t).cos(),
        0.2 * DEG * (5.0 * t + 2.0 * phase).sin(),
    )
}

#[test]
fn same_configuration_gives_bitwise_identical_trajectories() {
    let mut a = Simulator::new(random_shift_config(7)).unwrap();
    let mut b = Simulator::new(random_shift_config(7)).unwrap();
    let mut c = Simulator::new(random_shift_config(8)).unwrap();
    let trim = a.command_rad();
    let mut distinct_shifts = Vec::<[u64; 3]>::new();
    let mut differs_at = None;
    for k in 0..300 {
        let u = command(k, &trim, 0.0);
        a.step(&u).unwrap();
        b.step(&u).unwrap();
        c.step(&u).unwrap();
        assert!(a.state().iter().all(|v| v.is_finite()));
        assert_eq!(
            sim_bits(&a),
            sim_bits(&b),
            "trajectories diverge at step {k}"
        );
        let sb = vec_bits(&a.shift_b());
        if !distinct_shifts.contains(&sb) {
            distinct_shifts.push(sb);
        }
        if differs_at.is_none() && state_bits(a.state()) != state_bits(c.state()) {
            differs_at = Some(k);
        }
    }
    eprintln!(
        "seed 7: {} distinct shift values in 3 s; seed 8 differs from step {differs_at:?}",
        distinct_shifts.len()
    );
    assert!(distinct_shifts.len() >= 3, "the random shift did not jump");
    let k = differs_at.expect("a different seed must give a different trajectory");
    assert!(k >= 29, "trajectories differ before the onset (step {k})");
    let dw =
        (dynamics::block3(a.state(), idx::OMEGA) - dynamics::block3(c.state(), idx::OMEGA)).norm();
    assert!(dw > 1e-6, "seeds 7 and 8 end almost equal (|Δω| = {dw:e})");
}

// ---------------------------------------------------------------------------------------------
// 7. Symmetric flight stays symmetric
// ---------------------------------------------------------------------------------------------

/// `dynamics::derivative` rebuilt from the public pieces (the loads of docs/model.md §3.1/§6, the
/// §6.2 rigid body, q̇, the §7 actuators), optionally with the zero-deflection values of the
/// rudder's lateral fits CY_δr(0), Cl_δr(0), Cn_δr(0) taken out of the assembled coefficients.
fn derivative_rebuilt(
    x: &StateVector,
    veh: &Vehicle,
    held: &HeldInputs,
    drop_rudder_constants: bool,
) -> StateVector {
    let unc = Uncertainty::default();
    let xa = dynamics::state_array(x);
    let vel_b = dynamics::block3(x, idx::VEL);
    let omega_b = dynamics::block3(x, idx::OMEGA);
    let delta = dynamics::block3(x, idx::DELTA);
    let (air, wf) = dynamics::air_of_state(&xa, unc.density_scale);
    let mut c = aero::coefficients(&dynamics::aero_input(&air, &omega_b, &delta));
    if drop_rudder_constants {
        assert_eq!(delta.z, 0.0);
        let m = air.mach.clamp(aero::MACH_MIN, aero::MACH_MAX);
        let a = air
            .alpha_rad
            .to_degrees()
            .clamp(aero::ALPHA_MIN_DEG, aero::ALPHA_MAX_DEG);
        c.c_side -= aero::cy_rudder(a, m, 0.0);
        c.c_roll -= aero::croll_rudder(a, m, 0.0);
        c.c_yaw -= aero::cn_rudder(a, m, 0.0);
    }
    let coefficients = [c.c_lift, c.c_drag, c.c_side, c.c_roll, c.c_pitch, c.c_yaw];
    let ld = dynamics::loads(&xa, &air, &wf, coefficients, &unc.aero_scale, veh.thrust_n);
    let (vel_dot, omega_dot) = dynamics::rigid_body_cm(
        1.0 / veh.mass_kg,
        &dynamics::rows(&held.inertia_c),
        &dynamics::rows(&held.inertia_c_inv),
        &held.shift_b.into(),
        &vel_b.into(),
        &omega_b.into(),
        &ld.force_b,
        &ld.moment_o_b,
        &ld.gravity_b,
    );
    let q_dot = dynamics::quaternion_rate(&dynamics::quaternion(x), &omega_b.into());
    let delta_dot = actuator::deflection_rates(&held.actuators, delta.into());
    let c_nb = ld.c_nb;
    let pos_dot = std::array::from_fn::<f64, 3, _>(|i| {
        c_nb[3 * i] * vel_b.x + c_nb[3 * i + 1] * vel_b.y + c_nb[3 * i + 2] * vel_b.z
    });
    let mut dx = StateVector::zeros();
    for i in 0..3 {
        dx[idx::POS + i] = pos_dot[i];
        dx[idx::VEL + i] = vel_dot[i];
        dx[idx::OMEGA + i] = omega_dot[i];
        dx[idx::DELTA + i] = delta_dot[i];
    }
    for i in 0..4 {
        dx[idx::QUAT + i] = q_dot[i];
    }
    dx
}

/// Lateral quantities |p|, |r|, |β|, |μ|, |v|/V of a state.
fn lateral(x: &StateVector) -> [f64; 5] {
    let (v, _, beta, mu, _, _) = dynamics::wind_axis_angles(x);
    [
        x[idx::OMEGA].abs(),
        x[idx::OMEGA + 2].abs(),
        beta.abs(),
        mu.abs(),
        (x[idx::VEL + 1] / v).abs(),
    ]
}

#[test]
fn symmetric_flight_stays_symmetric() {
    // Sources of asymmetry left in the model with δa = δr = 0, β = μ = 0, r_y = 0:
    // - the elevon lateral increments cancel exactly (δR = δL bitwise ⇒ CY_δ(δR) − CY_δ(δL) = 0);
    // - the rudder fits CY_δr, Cl_δr, Cn_δr have constant, a and M terms of 1e-21..1e-18 that do
    //   not vanish at δr = 0 (docs/model.md §3.2): at M 15, α 2°, CY ≈ 1.5e-18, Cl ≈ −1.3e-19,
    //   Cn ≈ 7.1e-19, i.e. Y ≈ 6e-11 N and N ≈ 5e-10 N·m, ṙ ≈ 1e-16 rad/s², which the
    //   directionally unstable airframe (Cnβ < 0) then amplifies.
    // First, the assembled lateral coefficients at a symmetric state are exactly those constants:
    let sim = Simulator::new(SimConfig::default()).unwrap();
    let air = sim.air_data();
    let inp = dynamics::aero_input(
        &air,
        &dynamics::block3(sim.state(), idx::OMEGA),
        &dynamics::block3(sim.state(), idx::DELTA),
    );
    let c = aero::coefficients(&inp);
    let a_deg = air.alpha_rad.to_degrees();
    let cy0 = aero::cy_rudder(a_deg, air.mach, 0.0);
    let cl0 = aero::croll_rudder(a_deg, air.mach, 0.0);
    let cn0 = aero::cn_rudder(a_deg, air.mach, 0.0);
    eprintln!(
        "lateral coefficients at the trimmed default state: CY {:e}, Cl {:e}, Cn {:e} \
         (rudder fits at δr = 0: {cy0:e}, {cl0:e}, {cn0:e})",
        c.c_side, c.c_roll, c.c_yaw
    );
    assert_eq!(c.c_side.to_bits(), cy0.to_bits());
    assert_eq!(c.c_roll.to_bits(), cl0.to_bits());
    assert_eq!(c.c_yaw.to_bits(), cn0.to_bits());
    assert!(cy0.abs() < 1e-17 && cl0.abs() < 1e-17 && cn0.abs() < 1e-17);

    // Then the flight: 5 s with a symmetric elevon sine (±0.5°, 0.5 Hz) around trim.
    let cases = [
        ("none", ShiftSpec::none()),
        ("dx step", ShiftSpec::step(Vector3::new(0.5, 0.0, 0.0), 0.2)),
        (
            "dz step",
            ShiftSpec::step(Vector3::new(0.0, 0.0, -0.3), 0.2),
        ),
        (
            "dx+dz ramp",
            ShiftSpec {
                kind: ShiftProfileKind::Ramp,
                ramp_time_s: 2.0,
                ..ShiftSpec::step(Vector3::new(-1.0, 0.0, 0.4), 0.1)
            },
        ),
    ];
    // Tolerance of the real model: the 1e-18 constants grow to at most ~1e-11 in p, r, β, μ, v/V
    // over these 5 s (measured, see the printout); 1e-9 leaves two decades of margin and is still
    // six decades below any genuine symmetry error (a lost minus sign on the left elevon, a
    // Δy-like coupling), which is of the order of the deflection itself (≥ 1e-3).
    const TOL: f64 = 1e-9;
    let names = ["p", "r", "β", "μ", "v/V"];
    for (name, shift) in cases {
        let config = SimConfig {
            shift,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(config).unwrap();
        let veh = *sim.vehicle();
        let mut process = hsv_env::shift::ShiftProcess::new(shift, config.seed);
        let (mut x_same, mut x_clean) = (*sim.state(), *sim.state());
        let de0 = sim.trim_elevator_rad();
        let h = CONTROL_PERIOD_S / config.substeps as f64;
        let mut worst = [0.0_f64; 5];
        let mut worst_clean = [0.0_f64; 5];
        for k in 0..500 {
            let t = k as f64 * CONTROL_PERIOD_S;
            let de = de0 + 0.5 * DEG * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
            let u = Vector3::new(0.0, de, 0.0);
            // The rebuilt step: r(t_k) and the command held (docs/model.md §5.3), RK4 sub-steps,
            // quaternion renormalised after each.
            let held = HeldInputs::new(
                &veh,
                process.sample(t),
                config.kappa,
                actuator::surface_commands(&u),
            );
            for _ in 0..config.substeps {
                for (x, drop) in [(&mut x_same, false), (&mut x_clean, true)] {
                    *x = rk4_vector(x, h, |s| derivative_rebuilt(s, &veh, &held, drop));
                    let n = quat_norm(x);
                    x.fixed_rows_mut::<4>(idx::QUAT).unscale_mut(n);
                }
            }
            sim.step(&u).unwrap();
            let x = sim.state();
            // The rebuilt model is the simulator's, bit for bit.
            assert_eq!(
                state_bits(x),
                state_bits(&x_same),
                "{name}: rebuild differs at {k}"
            );
            let lat = lateral(x);
            let lat_clean = lateral(&x_clean);
            for i in 0..5 {
                worst[i] = worst[i].max(lat[i]);
                worst_clean[i] = worst_clean[i].max(lat_clean[i]);
            }
            // Exactly symmetric parts: δR = δL always, rudder at 0.
            assert_eq!(x[idx::DELTA].to_bits(), x[idx::DELTA + 1].to_bits());
            assert_eq!(x[idx::DELTA + 2], 0.0);
        }
        let (_, alpha, ..) = dynamics::wind_axis_angles(sim.state());
        eprintln!(
            "symmetric flight, shift {name}: max |p| {:.2e}, |r| {:.2e}, |β| {:.2e}, |μ| {:.2e}, \
             |v/V| {:.2e} over 5 s (α at 5 s = {:.2}°); without the rudder constants: {:?}",
            worst[0],
            worst[1],
            worst[2],
            worst[3],
            worst[4],
            alpha.to_degrees(),
            worst_clean
        );
        for i in 0..5 {
            assert!(
                worst[i] < TOL,
                "{name}: |{}| reached {:e}",
                names[i],
                worst[i]
            );
            // Without the rudder constants the symmetry is exact.
            assert_eq!(
                worst_clean[i], 0.0,
                "{name}: {} ≠ 0 without the rudder constants",
                names[i]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 8. I_C symmetric positive definite over the allowed shift box
// ---------------------------------------------------------------------------------------------

#[test]
fn inertia_about_c_is_spd_over_the_shift_box() {
    let mut rng = rng(0x88);
    let mut shifts = Vec::new();
    for sx in [-2.0, 2.0] {
        for sy in [-0.5, 0.5] {
            for sz in [-0.5, 0.5] {
                shifts.push(Vector3::new(sx, sy, sz));
            }
        }
    }
    shifts.push(Vector3::zeros());
    for _ in 0..500 {
        shifts.push(rand_shift(&mut rng));
    }
    let mut min_eig = f64::INFINITY;
    let mut min_triangle = f64::INFINITY;
    for ixz in [0.0, 3.0e5, -3.0e5] {
        let veh = Vehicle::new(ixz, 0.0);
        for kappa in [0.01, 0.05, 0.5, 1.0] {
            for r in &shifts {
                let i_c: Matrix3<f64> = veh.inertia_about_c(r, kappa);
                assert_eq!(
                    i_c,
                    i_c.transpose(),
                    "I_C not symmetric at r = {r:?}, κ = {kappa}"
                );
                assert!(
                    i_c.cholesky().is_some(),
                    "I_C not positive definite at r = {r:?}, κ = {kappa}"
                );
                let mut e: Vec<f64> = i_c.symmetric_eigenvalues().iter().copied().collect();
                e.sort_by(f64::total_cmp);
                min_eig = min_eig.min(e[0]);
                // A physical inertia tensor also satisfies the triangle inequality I1 + I2 ≥ I3.
                min_triangle = min_triangle.min((e[0] + e[1] - e[2]) / e[2]);
                assert!(e[0] > 0.0);
                assert!(
                    e[0] + e[1] >= e[2] * (1.0 - 1e-12),
                    "triangle inequality {e:?}"
                );
            }
        }
    }
    eprintln!(
        "I_C over the box: smallest eigenvalue {min_eig:.6e} kg·m², smallest (I1+I2−I3)/I3 \
         {min_triangle:.3e}"
    );
}

// ---------------------------------------------------------------------------------------------
// 9. Trim zeroes q̇
// ---------------------------------------------------------------------------------------------

#[test]
fn trim_zeroes_pitch_acceleration() {
    // Grid h 25–50 km × V 3000–6000 m/s × α 0–6°. Where a trim exists in [−20°, 20°], reset must
    // find it with |q̇| < 1e-10 rad/s². Where reset reports no trim, an independent scan of q̇
    // over 161 elevon settings must confirm that q̇ has one sign over the whole range (at high
    // Mach and low α the fits' nose-up moments exceed the elevon authority).
    let mut sim = Simulator::new(SimConfig::default()).unwrap();
    let veh = *sim.vehicle();
    let unc = Uncertainty::default();
    let mut worst = 0.0_f64;
    let (mut trimmed, mut untrimmable) = (0, Vec::new());
    for h in [25_000.0, 33_000.0, 40_000.0, 50_000.0] {
        for v in [3_000.0, 4_590.0, 6_000.0] {
            for a in [0.0, 2.0, 4.0, 6.0] {
                let ic = InitialCondition {
                    altitude_m: h,
                    airspeed_m_s: v,
                    alpha_rad: a * DEG,
                    ..InitialCondition::default()
                };
                sim.reset(&ic, false).unwrap();
                let untrimmed = sim.derivative()[idx::OMEGA + 1];
                let x0 = *sim.state();
                let mach = sim.air_data().mach;
                let scan: Vec<f64> = (0..=160)
                    .map(|i| {
                        let de = (-20.0 + 0.25 * i as f64) * DEG;
                        trim::pitch_acceleration(&x0, &veh, &unc, de)
                    })
                    .collect();
                let sign_change = scan.windows(2).any(|w| w[0] * w[1] <= 0.0);
                match sim.reset(&ic, true) {
                    Ok(()) => {
                        let qdot = sim.derivative()[idx::OMEGA + 1];
                        let de = sim.trim_elevator_rad();
                        let x = sim.state();
                        assert_eq!(x[idx::DELTA], de);
                        assert_eq!(x[idx::DELTA + 1], de);
                        assert_eq!(x[idx::DELTA + 2], 0.0);
                        assert_eq!(sim.command_rad(), Vector3::new(0.0, de, 0.0));
                        eprintln!(
                            "trim h {h} m, V {v} m/s (M {mach:.2}), α {a}°: δe = {:+.5}°, \
                             q̇ = {qdot:+.2e} (untrimmed {untrimmed:+.2e}) rad/s²",
                            de.to_degrees()
                        );
                        assert!(qdot.abs() < 1e-10, "q̇ = {qdot:e} at trim");
                        // The check discriminates: without trim (δ = 0), q̇ is at least three
                        // decades above the tolerance (smallest on this grid: 3.7e-5 at 50 km,
                        // 3000 m/s, α 2°, where the trim is only −0.012°).
                        assert!(untrimmed.abs() > 1e-7, "untrimmed q̇ = {untrimmed:e}");
                        worst = worst.max(qdot.abs());
                        trimmed += 1;
                    }
                    Err(e) => {
                        eprintln!(
                            "trim h {h} m, V {v} m/s (M {mach:.2}), α {a}°: none ({e}); q̇ over \
                             δe ∈ [−20°, 20°] spans [{:+.3}, {:+.3}] rad/s²",
                            scan.iter().copied().fold(f64::INFINITY, f64::min),
                            scan.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                        );
                        assert!(matches!(e, SimError::Numerical { .. }), "{e}");
                        assert!(!sign_change, "trim failed although q̇ changes sign: {e}");
                        untrimmable.push((h, v, a));
                    }
                }
            }
        }
    }
    eprintln!(
        "trim: worst |q̇| {worst:.2e} rad/s² over {trimmed} trimmed conditions; no trim in \
         [−20°, 20°] at (h, V, α°) = {untrimmable:?}"
    );
    assert!(trimmed >= 40, "only {trimmed} of 48 conditions trimmed");
}

// ---------------------------------------------------------------------------------------------
// 10. Invalid input is rejected and leaves the simulator unchanged
// ---------------------------------------------------------------------------------------------

fn is_invalid(r: Result<(), SimError>) -> bool {
    matches!(r, Err(SimError::InvalidInput { .. }))
}

#[test]
fn invalid_input_is_rejected_without_side_effects() {
    let base = random_shift_config(3);
    let bad_configs = [
        ("kappa 0", SimConfig { kappa: 0.0, ..base }),
        ("kappa 1.5", SimConfig { kappa: 1.5, ..base }),
        (
            "kappa NaN",
            SimConfig {
                kappa: f64::NAN,
                ..base
            },
        ),
        (
            "substeps 0",
            SimConfig {
                substeps: 0,
                ..base
            },
        ),
        (
            "dx 2.1",
            SimConfig {
                shift: ShiftSpec::step(Vector3::new(2.1, 0.0, 0.0), 0.0),
                ..base
            },
        ),
        (
            "dy 0.6",
            SimConfig {
                shift: ShiftSpec::step(Vector3::new(0.0, 0.6, 0.0), 0.0),
                ..base
            },
        ),
        (
            "dz -0.6",
            SimConfig {
                shift: ShiftSpec::step(Vector3::new(0.0, 0.0, -0.6), 0.0),
                ..base
            },
        ),
    ];
    // A simulator some way into a random-shift episode, so that hidden state (the shift
    // generator) matters.
    let mut sim = Simulator::new(base).unwrap();
    let trim = sim.command_rad();
    for k in 0..60 {
        sim.step(&command(k, &trim, 0.3)).unwrap();
    }
    let twin = sim.clone();
    for (name, cfg) in bad_configs {
        assert!(
            matches!(Simulator::new(cfg), Err(SimError::InvalidInput { .. })),
            "Simulator::new accepted {name}"
        );
        let before = sim_bits(&sim);
        assert!(
            is_invalid(sim.reconfigure(cfg, &InitialCondition::default(), true)),
            "reconfigure accepted {name}"
        );
        assert_eq!(
            sim_bits(&sim),
            before,
            "reconfigure({name}) changed the simulator"
        );
        assert_eq!(*sim.config(), base);
    }
    let bad_commands = [
        Vector3::new(f64::NAN, 0.0, 0.0),
        Vector3::new(0.0, f64::NAN, 0.0),
        Vector3::new(0.0, 0.0, f64::INFINITY),
        Vector3::new(f64::NEG_INFINITY, 0.0, 0.0),
    ];
    for u in &bad_commands {
        let before = sim_bits(&sim);
        assert!(is_invalid(sim.step(u)), "step accepted {u:?}");
        assert_eq!(
            sim_bits(&sim),
            before,
            "a rejected step changed the simulator"
        );
    }
    // Nothing hidden changed either: the rejected calls leave the future trajectory as it was.
    let mut twin = twin;
    for k in 60..160 {
        let u = command(k, &trim, 0.3);
        sim.step(&u).unwrap();
        twin.step(&u).unwrap();
        assert_eq!(
            sim_bits(&sim),
            sim_bits(&twin),
            "hidden state changed (step {k})"
        );
    }

    // Batch: one bad command among several leaves every member unchanged.
    let mut batch = SimulatorBatch::new(base, 9).unwrap();
    let good: Vec<Vector3<f64>> = (0..9).map(|i| command(i, &trim, i as f64)).collect();
    batch.step(&good).unwrap();
    let before: Vec<_> = batch.simulators().iter().map(sim_bits).collect();
    for (slot, bad) in [
        (4, bad_commands[0]),
        (8, bad_commands[2]),
        (0, bad_commands[3]),
    ] {
        let mut cmds = good.clone();
        cmds[slot] = bad;
        assert!(
            is_invalid(batch.step(&cmds)),
            "batch accepted {bad:?} in slot {slot}"
        );
        let after: Vec<_> = batch.simulators().iter().map(sim_bits).collect();
        assert_eq!(after, before, "a rejected batch step changed a simulator");
    }
    assert!(
        is_invalid(batch.step(&good[..8])),
        "batch accepted too few commands"
    );
    let after: Vec<_> = batch.simulators().iter().map(sim_bits).collect();
    assert_eq!(after, before);
    assert!(SimulatorBatch::new(base, 0).is_err());
}

// ---------------------------------------------------------------------------------------------
// 11. A batch steps exactly like its members alone
// ---------------------------------------------------------------------------------------------

#[test]
fn batch_equals_individual_simulators() {
    let seed = 12_345;
    for n in [1_usize, 7, 33] {
        let config = random_shift_config(seed);
        let mut batch = SimulatorBatch::new(config, n).unwrap();
        let mut singles: Vec<Simulator> = (0..n)
            .map(|i| {
                Simulator::new(SimConfig {
                    seed: batch_seed(seed, i),
                    ..config
                })
                .unwrap()
            })
            .collect();
        let trim = singles[0].command_rad();
        for k in 0..150 {
            let cmds: Vec<Vector3<f64>> =
                (0..n).map(|i| command(k, &trim, 0.7 * i as f64)).collect();
            batch.step(&cmds).unwrap();
            for (s, u) in singles.iter_mut().zip(&cmds) {
                s.step(u).unwrap();
            }
            for (i, (b, s)) in batch.simulators().iter().zip(&singles).enumerate() {
                assert_eq!(b.config().seed, batch_seed(seed, i));
                assert_eq!(
                    sim_bits(b),
                    sim_bits(s),
                    "N = {n}: member {i} differs at step {k}"
                );
            }
        }
        if n > 1 {
            // The members really are different episodes: their seeds give different shifts.
            let sims = batch.simulators();
            assert_ne!(vec_bits(&sims[0].shift_b()), vec_bits(&sims[1].shift_b()));
        }
    }
}
