//! Snapshots restore only what the constructors could have built (src/snapshot.rs): real
//! snapshots of an env and a simulator, tampered field by field through their CBOR value and
//! re-encoded exactly as the crate writes, are refused; untouched ones restore bit for bit.

use ciborium::Value;
use hsv_env::env::{EnvConfig, HsvEnv};
use hsv_env::simulator::{SimConfig, Simulator};
use hsv_env::snapshot::{decode, encode, restore};
use serde::Serialize;

fn stepped_env() -> HsvEnv {
    let mut env = HsvEnv::new(EnvConfig::default(), 3).unwrap();
    for k in 0..50 {
        env.step(&[0.01 * k as f64, -0.02, 0.0]).unwrap();
    }
    env
}

/// The snapshot of `value` with the field at `path` (map keys, or array indices as numbers)
/// replaced by `new`, re-encoded exactly as [`encode`] writes.
fn tampered<T: Serialize>(value: &T, path: &[&str], new: Value) -> Vec<u8> {
    let mut v: Value = ciborium::from_reader(&encode(value)[..]).unwrap();
    let mut node = &mut v;
    for key in path {
        node = match node {
            Value::Map(entries) => {
                &mut entries
                    .iter_mut()
                    .find(|(k, _)| k.as_text() == Some(key))
                    .unwrap_or_else(|| panic!("no field {key}"))
                    .1
            }
            Value::Array(items) => &mut items[key.parse::<usize>().unwrap()],
            other => panic!("cannot index {other:?} with {key}"),
        };
    }
    *node = new;
    encode(&v)
}

#[test]
fn env_round_trips_bit_for_bit() {
    let mut env = stepped_env();
    let mut copy: HsvEnv = restore(&encode(&env)).unwrap();
    for _ in 0..100 {
        env.step(&[0.1, 0.0, -0.1]).unwrap();
        copy.step(&[0.1, 0.0, -0.1]).unwrap();
        assert_eq!(env.observation(), copy.observation());
        assert_eq!(env.reward().to_bits(), copy.reward().to_bits());
    }
    assert!(decode::<HsvEnv>(b"garbage").is_err());
    // the untouched re-encoding of the test helper restores
    let same = tampered(&env, &["steps"], Value::from(env.elapsed_steps()));
    assert!(restore::<HsvEnv>(&same).is_ok());
}

#[test]
fn trailing_bytes_and_unknown_fields_are_refused() {
    let env = stepped_env();
    let mut bytes = encode(&env);
    bytes.push(0);
    assert!(decode::<HsvEnv>(&bytes).is_err());
    let mut v: Value = ciborium::from_reader(&encode(&env)[..]).unwrap();
    if let Value::Map(m) = &mut v {
        m.push((Value::from("extra"), Value::from(1)));
    }
    let err = restore::<HsvEnv>(&encode(&v)).unwrap_err().to_string();
    assert!(err.contains("state"), "{err}");
}

#[test]
fn tampered_env_fields_are_refused() {
    let env = stepped_env();
    let nan = Value::Float(f64::NAN);
    let cases: Vec<(Vec<&str>, Value)> = vec![
        (vec!["config", "substeps"], Value::from(u32::MAX)),
        (vec!["sim", "config", "substeps"], Value::from(u32::MAX)),
        (vec!["config", "substeps"], Value::from(0)),
        (vec!["sim", "config", "substeps"], Value::from(0)),
        (vec!["sim", "config", "substeps"], Value::from(3)),
        (vec!["config", "reward", "tracking"], nan.clone()),
        (vec!["config", "kappa"], Value::Float(-1.0)),
        (vec!["sim", "vehicle", "mass_kg"], Value::Float(-63_500.0)),
        (vec!["sim", "vehicle", "thrust_n"], nan.clone()),
        (vec!["sim", "j0_inv", "0"], Value::Float(1.0)),
        (vec!["sim", "x", "0"], nan.clone()),
        (vec!["sim", "step_index"], Value::from(u64::MAX)),
        (vec!["steps"], Value::from(u32::MAX)),
        (vec!["steps"], Value::from(7)),
        (vec!["action", "0"], Value::Float(5.0)),
        (vec!["terms", "tracking"], nan.clone()),
        (vec!["rng_resets"], Value::from(u64::MAX)),
        (vec!["scenario", "episode_seed"], Value::from(12345)),
    ];
    for (path, value) in cases {
        let bytes = tampered(&env, &path, value.clone());
        assert!(
            restore::<HsvEnv>(&bytes).is_err(),
            "{path:?} = {value:?} was accepted"
        );
    }
}

#[test]
fn tampered_simulator_fields_are_refused() {
    let mut sim = Simulator::new(SimConfig::default()).unwrap();
    sim.step(&nalgebra::Vector3::new(0.0, 0.01, 0.0)).unwrap();
    assert!(restore::<Simulator>(&encode(&sim)).is_ok());
    let cases: Vec<(Vec<&str>, Value)> = vec![
        (vec!["config", "substeps"], Value::from(u32::MAX)),
        (vec!["config", "substeps"], Value::from(0)),
        (vec!["vehicle", "mass_kg"], Value::Float(-1.0)),
        (vec!["step_index"], Value::from(u64::MAX)),
        (vec!["command_rad", "1"], Value::Float(f64::INFINITY)),
        (vec!["held", "shift_b", "0"], Value::Float(3.0)),
    ];
    for (path, value) in cases {
        let bytes = tampered(&sim, &path, value.clone());
        assert!(
            restore::<Simulator>(&bytes).is_err(),
            "{path:?} = {value:?} was accepted"
        );
    }
}

/// An env with a fault past its onset and a delay line in use, stepped after truncation.
fn faulted_env(kind: hsv_env::fault::FaultKind) -> HsvEnv {
    use hsv_env::env::scenario::{FaultOptions, ScenarioOptions};
    use hsv_env::fault::Surface;
    let config = EnvConfig {
        max_episode_steps: Some(15),
        ..EnvConfig::default()
    };
    let mut env = HsvEnv::new(config, 3).unwrap();
    env.reset(&ScenarioOptions {
        delay_steps: Some(3),
        fault: FaultOptions {
            kind: Some(kind),
            surface: Some(Surface::Rudder),
            onset_s: Some(0.1),
            ..Default::default()
        },
        ..ScenarioOptions::default()
    })
    .unwrap();
    for k in 0..20 {
        env.step(&[0.01 * k as f64, -0.02, 0.05]).unwrap();
    }
    env
}

#[test]
fn a_faulted_env_past_its_onset_and_its_truncation_round_trips() {
    use hsv_env::fault::FaultKind;
    for kind in [
        FaultKind::Effectiveness,
        FaultKind::Stuck,
        FaultKind::RateLimit,
    ] {
        let mut env = faulted_env(kind);
        let mut copy: HsvEnv = restore(&encode(&env)).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        for _ in 0..5 {
            env.step(&[0.1, 0.0, -0.1]).unwrap();
            copy.step(&[0.1, 0.0, -0.1]).unwrap();
            assert_eq!(env.observation(), copy.observation());
        }
    }
}

#[test]
fn tampered_fault_and_delay_line_are_refused() {
    use hsv_env::fault::FaultKind;
    let env = faulted_env(FaultKind::Stuck);
    let nan = Value::Float(f64::NAN);
    let live = ["sim", "fault", "spec"];
    let cases: Vec<(Vec<&str>, Value)> = vec![
        (vec!["sim", "delay", "sent", "0", "0"], nan.clone()),
        (vec!["sim", "delay", "sent", "4", "1"], Value::Float(3.0)),
        (vec!["sim", "delay", "fill_rad", "1"], nan.clone()),
        (vec!["sim", "config", "delay_steps"], Value::from(2)),
        (vec!["scenario", "delay_steps"], Value::from(u32::MAX)),
        ([&live[..], &["effectiveness"]].concat(), Value::Float(5.0)),
        ([&live[..], &["effectiveness"]].concat(), nan.clone()),
        ([&live[..], &["kind"]].concat(), Value::from("None")),
        (vec!["sim", "fault", "active"], Value::Bool(false)),
        (vec!["sim", "fault", "stuck_target_rad"], Value::Float(1.0)),
        (vec!["sim", "fault", "stuck_target_rad"], Value::Null),
        (vec!["scenario", "fault", "kind"], Value::from("RateLimit")),
    ];
    for (path, value) in cases {
        let bytes = tampered(&env, &path, value.clone());
        assert!(
            restore::<HsvEnv>(&bytes).is_err(),
            "{path:?} = {value:?} was accepted"
        );
    }
    // an unfaulted env whose live fault is made a stuck one
    let plain = stepped_env();
    let bytes = tampered(
        &plain,
        &["sim", "fault", "spec", "kind"],
        Value::from("Stuck"),
    );
    assert!(restore::<HsvEnv>(&bytes).is_err());
}
