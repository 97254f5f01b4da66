//! The arguments of `_core.Env` and `_core.EnvBatch`: the constructor keywords, the reset
//! options and the condition sets, read through the contract's tables (`crate::env::contract`),
//! and the resolved scenario as the nested dict of `info["scenario"]` (the form that
//! `reset(options=...)` takes back).

use super::*;

/// Reads the constructor keywords (a dict name -> value) through [`contract::ENV_PARAMS`].
pub fn env_config(d: Option<&Bound<'_, PyAny>>) -> PyResult<EnvConfig> {
    let mut c = EnvConfig::default();
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(c);
    };
    let mut noise_len = None;
    for (k, v) in dict_arg("config", d)?.iter() {
        let name = key_str(&k)?;
        if let Some((_, why)) = contract::RETIRED_PARAMS.iter().find(|(n, _)| *n == name) {
            return Err(invalid(&name, *why));
        }
        let Some(p) = contract::env_param(&name) else {
            let valid: Vec<&str> = contract::ENV_PARAMS.iter().map(|p| p.name).collect();
            return Err(invalid(
                &name,
                format!("unknown argument; valid: {}", valid.join(", ")),
            ));
        };
        let value = to_value(p.name, &p.kind, &v)?;
        if let (Kind::Noise, Value::Floats(f)) = (&p.kind, &value) {
            noise_len = Some(f.len());
        }
        let optional = matches!(
            p.kind,
            Kind::OptInt { .. } | Kind::OptWeights(_) | Kind::OptFloat
        );
        if value != Value::None || optional {
            (p.set)(&mut c, &value);
        }
    }
    c.validate()?;
    // One std per observation entry: a list longer than the observation would be ignored in part.
    if let Some(n) = noise_len.filter(|n| *n != c.obs_dim()) {
        return Err(invalid(
            "obs_noise",
            format!(
                "{n} values given, but the observation has {} entries (observe_shift = {})",
                c.obs_dim(),
                c.observe_shift
            ),
        ));
    }
    Ok(c)
}

/// A seed: an integer in [0, 2⁶⁴ − 1], or `None`.
pub(super) fn seed_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    match v.filter(|v| !v.is_none()) {
        None => Ok(None),
        Some(v) => Ok(Some(integer("seed", v, 0, u64::MAX)?)),
    }
}

/// The arguments every constructor of `Env` and `EnvBatch` takes: the keywords (a dict) and
/// the seed (`None`: 0).
pub(super) fn constructor_args(
    config: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
) -> PyResult<(EnvConfig, u64)> {
    Ok((env_config(config)?, seed_arg(seed)?.unwrap_or(0)))
}

/// The arguments of `reset` on `Env` and `EnvBatch`: the seed (`None`: keep the generator)
/// and the nested reset options of `task`, both read before anything changes.
pub(super) fn reset_args(
    seed: Option<&Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyAny>>,
    task: Task,
) -> PyResult<(Option<u64>, ScenarioOptions)> {
    Ok((seed_arg(seed)?, scenario_options_of(options, task)?))
}

/// Reads the nested reset options of `task` (`{key: value, section: {key: value}}`) through
/// [`contract::reset_options_of`]; a section given as `None` is left out, errors name
/// `section.key`.
pub fn scenario_options_of(d: Option<&Bound<'_, PyAny>>, task: Task) -> PyResult<ScenarioOptions> {
    let mut o = ScenarioOptions::default();
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(o);
    };
    for (k, v) in mapping_items("options", d)? {
        let key = key_str(&k)?;
        if let Some(opt) = contract::reset_option_of(task, "", &key) {
            set_reset_option(&mut o, opt, &v)?;
        } else if contract::reset_sections().contains(&key.as_str()) {
            read_section(&mut o, task, &key, &v)?;
        } else {
            return Err(unknown_option(&key, task));
        }
    }
    Ok(o)
}

/// Reads the section `section` of the reset options (a dict of its keys, or `None`) into `o`.
fn read_section(
    o: &mut ScenarioOptions,
    task: Task,
    section: &str,
    v: &Bound<'_, PyAny>,
) -> PyResult<()> {
    if v.is_none() {
        return Ok(());
    }
    let Ok(items) = mapping_items(section, v) else {
        return Err(invalid(
            section,
            format!(
                "expected a dict with keys among {}",
                section_keys(task, section).join(", ")
            ),
        ));
    };
    for (k, x) in items {
        let key = key_str(&k)?;
        let Some(opt) = contract::reset_option_of(task, section, &key) else {
            return Err(invalid(
                &format!("{section}.{key}"),
                format!(
                    "unknown key {key:?} of options[{section:?}]; valid: {}",
                    section_keys(task, section).join(", ")
                ),
            ));
        };
        set_reset_option(o, opt, &x)?;
    }
    Ok(())
}

/// The keys of `section` (`""`: the top-level ones) of the reset options of `task`, in order.
fn section_keys(task: Task, section: &str) -> Vec<&'static str> {
    contract::reset_options_of(task)
        .into_iter()
        .filter(|o| o.section == section)
        .map(|o| o.key)
        .collect()
}

/// Converts `v` to the kind of the reset option `opt` and stores it in `o` (`None` keeps what
/// `o` holds): the one reader of a reset option's value, the env's and the `Simulator`'s.
pub fn set_reset_option(
    o: &mut ScenarioOptions,
    opt: &contract::ResetOption,
    v: &Bound<'_, PyAny>,
) -> PyResult<()> {
    let value = to_value(&opt.display(), &opt.kind, v)?;
    if value != Value::None {
        (opt.set)(o, &value);
    }
    Ok(())
}

/// The error of an unknown top-level key of the reset options.
fn unknown_option(key: &str, task: Task) -> PyErr {
    let mut top = section_keys(task, "");
    top.extend(contract::reset_sections());
    invalid(
        key,
        format!("unknown option {key:?}; valid keys: {}", top.join(", ")),
    )
}

/// A resolved scenario as the nested dict that `reset(options=...)` takes back: the options
/// of its task, in the order of the contract's table.
pub(super) fn scenario_dict<'py>(py: Python<'py>, s: &Scenario) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let task = if s.attitude.is_some() {
        Task::Attitude
    } else {
        Task::Rate
    };
    for o in contract::reset_options_of(task) {
        let v = from_value(py, &(o.get)(s), false)?;
        if o.section.is_empty() {
            d.set_item(o.key, v)?;
            continue;
        }
        let section = match d.get_item(o.section)? {
            Some(sec) => sec.cast_into::<PyDict>()?,
            None => {
                let sec = PyDict::new(py);
                d.set_item(o.section, &sec)?;
                sec
            }
        };
        section.set_item(o.key, v)?;
    }
    Ok(d)
}

/// The condition set of a `set_conditions` call (a name or a dict, as the keyword).
pub(super) fn conditions_arg(v: &Bound<'_, PyAny>) -> PyResult<ConditionsSpec> {
    let value = to_value("conditions", &Kind::Conditions, v)?;
    contract::conditions_spec(&value).ok_or_else(|| {
        invalid(
            "conditions",
            "expected one of realistic, ideal, or a dict of condition fields; got None",
        )
    })
}

/// The `conditions` of a configuration as the keyword takes it (a name or the custom dict).
pub(super) fn conditions_object<'py>(
    py: Python<'py>,
    c: &EnvConfig,
) -> PyResult<Bound<'py, PyAny>> {
    let p = contract::env_param("conditions")
        .ok_or_else(|| invalid("conditions", "no such keyword"))?;
    from_value(py, &(p.get)(c), false)
}
