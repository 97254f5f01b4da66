//! Helpers shared by the integration tests: the closed-loop flight of a named controller in the
//! env (docs/controllers.md), with its RMS rate error after the shift onset (docs/benchmark.md).

use hsv_env::controllers::make;
use hsv_env::env::scenario::{ScenarioOptions, Severity};
use hsv_env::env::{EnvConfig, HsvEnv};
use hsv_env::observation::{Observation, OBS_DIM};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// One closed-loop flight: the drawn shift and the RMS rate error after its onset.
pub struct Flight {
    /// The episode's centre-of-mass shift vector (m, body axes).
    pub shift_vector_m: [f64; 3],
    /// RMS of the true rate error (°/s) over the steps at or after the shift onset.
    pub rms_after_onset_deg_s: f64,
}

/// Flies controller `name` for 1000 steps (10 s) of the episode that env seed `seed` draws at
/// `severity` and asserts that the episode never terminates.
pub fn fly(cfg: EnvConfig, seed: u64, severity: Severity, name: &str) -> Flight {
    let mut env = HsvEnv::new(cfg, seed).unwrap();
    env.reset(&ScenarioOptions {
        severity: Some(severity),
        ..Default::default()
    })
    .unwrap();
    let shift_vector_m: [f64; 3] = env.scenario().shift.vector_m.into();
    let onset = env.scenario().shift.onset_s;
    let mut c = make(name).unwrap();
    let mut buf = [0f32; OBS_DIM];
    let (mut sq, mut n) = (0.0, 0);
    for _ in 0..1000 {
        env.write_observation(&mut buf);
        let a = c.act(&Observation::decode(&buf));
        env.step(&[a.x, a.y, a.z]).unwrap();
        assert!(
            env.termination().is_none(),
            "{name} {} seed {seed}: {:?} at t = {}",
            severity.name(),
            env.termination(),
            env.time()
        );
        if env.time() >= onset {
            sq += (env.rate_error() / DEG).norm_squared();
            n += 1;
        }
    }
    Flight {
        shift_vector_m,
        rms_after_onset_deg_s: (sq / n as f64).sqrt(),
    }
}
