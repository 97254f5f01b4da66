//! A condition set is accepted only where every reset can start an episode: the constructor,
//! `set_conditions` of an env and of a batch refuse a set with a corner outside the envelope or
//! without a trim (before, `set_conditions` took it and a later reset failed inside a run).

use hsv_env::env::batch::{AutoresetMode, HsvEnvBatch};
use hsv_env::env::conditions::{Conditions, ConditionsSpec, SpeedRange};
use hsv_env::env::{EnvConfig, HsvEnv};

fn custom(speed: SpeedRange) -> ConditionsSpec {
    ConditionsSpec::Custom(Conditions {
        speed,
        ..Conditions::realistic()
    })
}

#[test]
fn infeasible_sets_are_refused_everywhere_and_change_nothing() {
    let good = custom(SpeedRange::Mach([11.0, 18.0]));
    for bad in [
        custom(SpeedRange::Airspeed([100.0, 200.0])), // Mach < 4 everywhere
        custom(SpeedRange::Mach([18.0, 21.0])),       // no trim above Mach ≈ 19.5
    ] {
        let mut config = EnvConfig::default();
        config.distribution.conditions = bad;
        let e = HsvEnv::new(config, 0).unwrap_err().to_string();
        assert!(e.starts_with("invalid conditions:"), "{e}");
        let mut env = HsvEnv::new(EnvConfig::default(), 0).unwrap();
        let before = env.config().distribution.conditions;
        let e = env.set_conditions(bad).unwrap_err().to_string();
        assert!(e.contains("corner"), "{e}");
        assert_eq!(env.config().distribution.conditions, before);
        let mut batch =
            HsvEnvBatch::new(EnvConfig::default(), 3, 0, 1000, AutoresetMode::NextStep).unwrap();
        assert!(batch.set_conditions(bad).is_err());
        env.set_conditions(good).unwrap();
        batch.set_conditions(good).unwrap();
        for _ in 0..20 {
            env.reset(&Default::default()).unwrap();
        }
    }
}

#[test]
fn the_check_is_cheap() {
    let t0 = std::time::Instant::now();
    let _ = HsvEnvBatch::new(
        EnvConfig {
            distribution: hsv_env::env::scenario::ScenarioDistribution {
                conditions: custom(SpeedRange::Mach([11.0, 18.0])),
                ..Default::default()
            },
            ..EnvConfig::default()
        },
        256,
        0,
        1000,
        AutoresetMode::NextStep,
    )
    .unwrap();
    let s = t0.elapsed().as_secs_f64();
    assert!(s < 2.0, "{s} s");
    eprintln!("256 sub-envs of a custom set: {s:.3} s");
}
