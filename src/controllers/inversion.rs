//! The nominal inversion of an angular-acceleration command, the action space of a learned
//! controller that commands ω̇ instead of surfaces (docs/controllers.md, "Angular-acceleration
//! actions").
//!
//! A policy outputs a normalised command a ∈ [−1, 1]³; the commanded body angular acceleration is
//! ν = a ⊙ ν_max (rad/s²), ν_max = [`NU_MAX_RAD_S2`] by default, and the virtual deflection is
//! the inversion of the nominal affine rate model of docs/model.md §6.4 at the observation,
//! u = G⁻¹ (ν − f) (rad), with (f, G) the [`NominalModel`] every baseline flies (default vehicle,
//! r = 0, I = J0, flight condition clamped to the controllers' box). The action sent to the env
//! is [`normalise_action`] of u: u / 20° clipped to [−1, 1] per channel, as the baselines clip.
//! Where the model is not finite or G is singular the action is zero, as for the baselines.
//! Hence ν = f + G u0 with |u0| ≤ 20° per channel returns u0 / 20° (up to round-off).

use nalgebra::Vector3;

use super::{normalise_action, NominalModel};
use crate::error::SimError;
use crate::observation::{Observation, OBS_DIM, OBS_DIM_PRIVILEGED};

/// Default scale ν_max of a normalised angular-acceleration command, per body axis p, q, r
/// (rad/s²): about the nominal authority of a full 20° deflection in the thin air of the top of
/// the corridor (roll 1.8, pitch 0.44, yaw 0.21 rad/s² at 40 km).
pub const NU_MAX_RAD_S2: [f64; 3] = [1.0, 0.5, 0.25];

fn check_sizes(n_obs: usize, dim: usize, n: usize, what: &str, len: usize) -> Result<(), SimError> {
    if dim != OBS_DIM && dim != OBS_DIM_PRIVILEGED {
        return Err(SimError::invalid(
            "obs",
            format!("expected {OBS_DIM} or {OBS_DIM_PRIVILEGED} entries per row, got {dim}"),
        ));
    }
    if n_obs != n * dim {
        return Err(SimError::invalid(
            "obs",
            format!("expected {n}×{dim} = {} values, got {n_obs}", n * dim),
        ));
    }
    if len != n * 3 {
        return Err(SimError::invalid(
            what,
            format!("expected {n}×3 = {} values, got {len}", n * 3),
        ));
    }
    Ok(())
}

/// Normalised actions (n×3, written to `out`) that realise the angular-acceleration commands
/// `nu_rad_s2` (n×3, rad/s²) through the nominal model at the observations `obs` (n×`dim`
/// float32, `dim` 25 or 28): a = clip(G⁻¹ (ν − f) / 20°, −1, 1). A non-finite command is an
/// error (nothing is written); rows whose model is not finite get a zero action. Large batches
/// are split across the cores.
pub fn invert_batch(
    obs: &[f32],
    dim: usize,
    nu_rad_s2: &[f64],
    out: &mut [f64],
) -> Result<(), SimError> {
    let n = nu_rad_s2.len() / 3;
    if nu_rad_s2.len() % 3 != 0 {
        return Err(SimError::invalid(
            "nu",
            format!("expected rows of 3 values, got {}", nu_rad_s2.len()),
        ));
    }
    check_sizes(obs.len(), dim, n, "out", out.len())?;
    if let Some(i) = nu_rad_s2.iter().position(|v| !v.is_finite()) {
        return Err(SimError::invalid(
            "nu",
            format!("must be finite, got {} in row {}", nu_rad_s2[i], i / 3),
        ));
    }
    let model = NominalModel::new();
    let mut rows: Vec<usize> = (0..n).collect();
    crate::parallel::for_each_chunk2(&mut rows, out, 3, obs, dim, 1, |idx, outs, os| {
        for ((&i, o), a) in idx.iter().zip(os.chunks(dim)).zip(outs.chunks_mut(3)) {
            let nu = Vector3::new(nu_rad_s2[3 * i], nu_rad_s2[3 * i + 1], nu_rad_s2[3 * i + 2]);
            let act = match model.eval(&Observation::decode(o)) {
                Some(p) => normalise_action(&(p.g_inv * (nu - p.f))),
                None => Vector3::zeros(),
            };
            a.copy_from_slice(act.as_slice());
        }
    });
    Ok(())
}

/// The nominal model at each observation: f (n×3, rad/s², written to `f_out`) and G (n×9,
/// row-major 3×3, rad/s² per rad, written to `g_out`); NaN where the model is not finite.
pub fn model_batch(
    obs: &[f32],
    dim: usize,
    f_out: &mut [f64],
    g_out: &mut [f64],
) -> Result<(), SimError> {
    let n = f_out.len() / 3;
    check_sizes(obs.len(), dim, n, "f", f_out.len())?;
    if g_out.len() != 9 * n {
        return Err(SimError::invalid(
            "g",
            format!("expected {n}×9 = {} values, got {}", 9 * n, g_out.len()),
        ));
    }
    let model = NominalModel::new();
    for ((o, f), g) in obs
        .chunks(dim)
        .zip(f_out.chunks_mut(3))
        .zip(g_out.chunks_mut(9))
    {
        match model.eval(&Observation::decode(o)) {
            Some(p) => {
                f.copy_from_slice(p.f.as_slice());
                for r in 0..3 {
                    for c in 0..3 {
                        g[3 * r + c] = p.g[(r, c)];
                    }
                }
            }
            None => {
                f.fill(f64::NAN);
                g.fill(f64::NAN);
            }
        }
    }
    Ok(())
}
