//! The nominal inversion of angular-acceleration commands (`controllers::invert_batch`,
//! docs/controllers.md "Angular-acceleration actions"): ν = f + G u0 inverts back to u0 / 20°
//! on random observations, the batch equals row-by-row calls, saturation clips like the
//! baselines, and bad input is an error that writes nothing.

use hsv_env::controllers::{invert_batch, model_batch, NominalModel, NU_MAX_RAD_S2};
use hsv_env::dynamics::AirState;
use hsv_env::observation::{Observation, OBS_DIM, OBS_DIM_PRIVILEGED};
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const DEG: f64 = std::f64::consts::PI / 180.0;
const LIMIT: f64 = 20.0 * DEG;

/// A random observation inside the corridor (h 26–42 km, Mach 11–18, α −2–12°, |β| ≤ 5°),
/// encoded as the env does, with or without the privileged shift block.
fn random_obs(rng: &mut Xoshiro256PlusPlus, privileged: bool) -> Vec<f32> {
    let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
    let h = r(26_000.0, 42_000.0);
    let mach = r(11.0, 18.0);
    let v = mach * 300.0;
    let rho = 1.2 * (-h / 7_000.0).exp();
    let o = Observation {
        omega_b: Vector3::new(r(-0.05, 0.05), r(-0.05, 0.05), r(-0.05, 0.05)),
        omega_ref: Vector3::new(r(-0.05, 0.05), r(-0.05, 0.05), r(-0.05, 0.05)),
        omega_ref_dot: Vector3::new(r(-0.1, 0.1), r(-0.1, 0.1), r(-0.1, 0.1)),
        rate_error: Vector3::new(r(-0.01, 0.01), r(-0.01, 0.01), r(-0.01, 0.01)),
        air: AirState {
            alpha_rad: r(-2.0, 12.0) * DEG,
            beta_rad: r(-5.0, 5.0) * DEG,
            mu_rad: r(-5.0, 5.0) * DEG,
            mach,
            altitude_m: h,
            airspeed_m_s: v,
            qbar_pa: 0.5 * rho * v * v,
        },
        delta: Vector3::new(
            r(-15.0, 15.0) * DEG,
            r(-15.0, 15.0) * DEG,
            r(-5.0, 5.0) * DEG,
        ),
        previous_action: Vector3::new(r(-0.5, 0.5), r(-0.5, 0.5), r(-0.5, 0.5)),
        shift_b: privileged.then(|| Vector3::new(r(-0.5, 0.5), r(-0.1, 0.1), r(-0.2, 0.2))),
    };
    let mut buf = vec![0f32; o.dim()];
    o.encode(&mut buf);
    buf
}

fn model_of(row: &[f32], dim: usize) -> (Vector3<f64>, Matrix3<f64>) {
    let (mut f, mut g) = ([0.0; 3], [0.0; 9]);
    model_batch(row, dim, &mut f, &mut g).unwrap();
    (Vector3::from_row_slice(&f), Matrix3::from_row_slice(&g))
}

#[test]
fn a_reachable_acceleration_inverts_to_its_deflection() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    for privileged in [false, true] {
        let dim = if privileged {
            OBS_DIM_PRIVILEGED
        } else {
            OBS_DIM
        };
        let n = 64;
        let mut obs = Vec::with_capacity(n * dim);
        let mut nu = Vec::with_capacity(n * 3);
        let mut u0s = Vec::with_capacity(n);
        for _ in 0..n {
            let row = random_obs(&mut rng, privileged);
            let (f, g) = model_of(&row, dim);
            // the same (f, G) the baselines evaluate
            let p = NominalModel::new()
                .eval(&Observation::decode(&row))
                .expect("finite model in the corridor");
            assert_eq!(p.f, f);
            assert_eq!(p.g, g);
            let u0 = Vector3::new(
                rng.random_range(-0.9..0.9) * LIMIT,
                rng.random_range(-0.9..0.9) * LIMIT,
                rng.random_range(-0.9..0.9) * LIMIT,
            );
            let v = f + g * u0;
            obs.extend_from_slice(&row);
            nu.extend_from_slice(v.as_slice());
            u0s.push(u0);
        }
        let mut out = vec![0.0; n * 3];
        invert_batch(&obs, dim, &nu, &mut out).unwrap();
        for (i, u0) in u0s.iter().enumerate() {
            for k in 0..3 {
                let want = u0[k] / LIMIT;
                let got = out[3 * i + k];
                assert!(
                    (got - want).abs() < 1e-9,
                    "row {i} axis {k}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn batch_equals_rows_bit_for_bit() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let n = 300; // several chunks across the pool
    let mut obs = Vec::new();
    let mut nu = Vec::new();
    for _ in 0..n {
        obs.extend(random_obs(&mut rng, false));
        for m in NU_MAX_RAD_S2 {
            nu.push(rng.random_range(-1.0..1.0) * m);
        }
    }
    let mut batch = vec![0.0; 3 * n];
    invert_batch(&obs, OBS_DIM, &nu, &mut batch).unwrap();
    for i in 0..n {
        let mut one = [0.0; 3];
        invert_batch(
            &obs[i * OBS_DIM..(i + 1) * OBS_DIM],
            OBS_DIM,
            &nu[3 * i..3 * i + 3],
            &mut one,
        )
        .unwrap();
        for k in 0..3 {
            assert_eq!(one[k].to_bits(), batch[3 * i + k].to_bits(), "row {i}");
            assert!((-1.0..=1.0).contains(&one[k]));
        }
    }
}

#[test]
fn an_unreachable_acceleration_saturates_the_surfaces() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let row = random_obs(&mut rng, false);
    let (f, g) = model_of(&row, OBS_DIM);
    let u_far = Vector3::new(3.0 * LIMIT, -3.0 * LIMIT, 2.0 * LIMIT);
    let nu = f + g * u_far;
    let mut out = [0.0; 3];
    invert_batch(&row, OBS_DIM, nu.as_slice(), &mut out).unwrap();
    assert_eq!(out, [1.0, -1.0, 1.0]);
}

#[test]
fn bad_input_is_an_error_and_writes_nothing() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let row = random_obs(&mut rng, false);
    let mut out = [7.0; 3];
    let e = invert_batch(&row, OBS_DIM, &[0.0, f64::NAN, 0.0], &mut out).unwrap_err();
    assert!(e.to_string().contains("nu"), "{e}");
    assert_eq!(out, [7.0; 3]);
    let e = invert_batch(&row, 24, &[0.0; 3], &mut out).unwrap_err();
    assert!(e.to_string().contains("obs"), "{e}");
    let e = invert_batch(&row, OBS_DIM, &[0.0; 6], &mut out).unwrap_err();
    assert!(e.to_string().contains("obs"), "{e}");
    let e = invert_batch(&row, OBS_DIM, &[0.0; 4], &mut out).unwrap_err();
    assert!(e.to_string().contains("nu"), "{e}");
    let mut short = [0.0; 2];
    assert!(invert_batch(&row, OBS_DIM, &[0.0; 3], &mut short).is_err());
    assert_eq!(out, [7.0; 3]);
}
