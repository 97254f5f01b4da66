//! Exact snapshots of simulation objects as bytes (CBOR through serde), for pickling and copies
//! across processes: every float, generator state and counter is stored bit for bit, so a restored
//! object steps exactly like the original.
//!
//! A snapshot is data from outside: [`restore`] accepts only the exact bytes this version writes
//! for the value they decode to (no unknown fields, no trailing bytes, no other encoding), then runs
//! the value's [`Consistent`] check, which applies the constructors' bounds and checks that the
//! derived quantities (vehicle, inertia, held inputs, dimensions) agree with the configuration.
//! This module imports nothing above the error type (tests/snapshot.rs tampers real snapshots).

use serde::{de::DeserializeOwned, Serialize};

use crate::error::SimError;

/// A value that a snapshot can hold: [`Consistent::check_consistent`] applies the same bounds as
/// the constructors and checks the invariants the object keeps between calls.
pub trait Consistent {
    /// `Ok` if the value is one that the constructors and the step functions can produce.
    fn check_consistent(&self) -> Result<(), SimError>;
}

/// `value` as bytes.
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    let mut out = Vec::new();
    // Writing into a Vec cannot fail for these plain data types.
    ciborium::into_writer(value, &mut out).unwrap_or_default();
    out
}

/// A value written by [`encode`], or an `InvalidInput` error for `state` (corrupt, of another
/// type or version, with unknown fields or trailing bytes). No consistency check: see [`restore`].
pub fn decode<T: Serialize + DeserializeOwned>(bytes: &[u8]) -> Result<T, SimError> {
    let mut rest = bytes;
    let value: T = ciborium::from_reader(&mut rest)
        .map_err(|e| SimError::invalid("state", format!("not a valid snapshot: {e}")))?;
    if !rest.is_empty() {
        return Err(SimError::invalid(
            "state",
            format!("not a valid snapshot: {} trailing bytes", rest.len()),
        ));
    }
    if encode(&value) != bytes {
        return Err(SimError::invalid(
            "state",
            "not a valid snapshot: not the bytes this version writes for its value (unknown or \
             repeated fields, a snapshot of another kind, or another encoding)",
        ));
    }
    Ok(value)
}

/// [`decode`] then [`Consistent::check_consistent`]: the one way bytes from outside become an
/// object.
pub fn restore<T: Serialize + DeserializeOwned + Consistent>(bytes: &[u8]) -> Result<T, SimError> {
    let value: T = decode(bytes)?;
    value
        .check_consistent()
        .map_err(|e| SimError::invalid("state", format!("inconsistent snapshot: {e}")))?;
    Ok(value)
}

/// `Ok` if every value is finite, else an `InvalidInput` error naming `key`.
pub fn check_finite<'a>(
    key: &str,
    values: impl IntoIterator<Item = &'a f64>,
) -> Result<(), SimError> {
    if values.into_iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SimError::invalid(key, "must be finite"))
    }
}
