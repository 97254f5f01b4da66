//! Typed errors of the simulator. Every fallible public function returns `Result<_, SimError>`;
//! the Python binding maps `InvalidInput` to a `ValueError` subclass and `Numerical` to a
//! `RuntimeError` subclass, both under `hsv_env.HSVError`.

use thiserror::Error;

/// What went wrong.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SimError {
    /// A configuration value, command or option is out of its allowed range.
    #[error("invalid {field}: {message}")]
    InvalidInput { field: String, message: String },
    /// A numerical procedure failed (e.g. no trim in the deflection range).
    #[error("numerical failure in {what}: {message}")]
    Numerical { what: String, message: String },
}

impl SimError {
    /// An `InvalidInput` error for `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::InvalidInput {
            field: field.into(),
            message: message.into(),
        }
    }

    /// A `Numerical` error.
    pub fn numerical(what: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::Numerical {
            what: what.into(),
            message: message.into(),
        }
    }
}

/// The item of `all` named `value`, or an `InvalidInput` error for `field` ("unknown {what}
/// {value:?}; valid: …" with every name of `all`).
pub fn parse_named<T: Copy>(
    field: &str,
    what: &str,
    value: &str,
    all: &[T],
    name: impl Fn(T) -> &'static str,
) -> Result<T, SimError> {
    all.iter()
        .copied()
        .find(|k| name(*k) == value)
        .ok_or_else(|| {
            let valid: Vec<&str> = all.iter().map(|k| name(*k)).collect();
            SimError::invalid(
                field,
                format!("unknown {what} {value:?}; valid: {}", valid.join(", ")),
            )
        })
}
