//! Value checks used while deserializing scenario files.
//!
//! Each function is a `#[serde(deserialize_with = ...)]` helper. Because the check runs inside the
//! deserializer, a TOML front end reports the offending value's line and key with the message.

use serde::de::{Deserialize, Deserializer, Error};

fn checked<'de, D, F>(d: D, ok: F, what: &str) -> Result<f64, D::Error>
where
    D: Deserializer<'de>,
    F: Fn(f64) -> bool,
{
    let v = f64::deserialize(d)?;
    if ok(v) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!("must be {what}, got {v}")))
    }
}

/// A finite number.
pub fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    checked(d, f64::is_finite, "a finite number")
}

/// A finite number > 0.
pub fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    checked(d, |v| v.is_finite() && v > 0.0, "a finite number > 0")
}

/// A finite number ≥ 0.
pub fn non_negative<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    checked(d, |v| v.is_finite() && v >= 0.0, "a finite number >= 0")
}

/// A finite number < 0.
pub fn negative<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    checked(d, |v| v.is_finite() && v < 0.0, "a finite number < 0")
}

/// A positive odd integer (the exponents p, q of a terminal sliding surface).
pub fn odd_positive<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = i64::deserialize(d)?;
    if v > 0 && v % 2 == 1 && v <= i64::from(u32::MAX) {
        Ok(v as u32)
    } else {
        Err(D::Error::custom(format!(
            "must be a positive odd integer, got {v}"
        )))
    }
}

/// An integer ≥ 1.
pub fn at_least_one<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = i64::deserialize(d)?;
    if (1..=i64::from(u32::MAX)).contains(&v) {
        Ok(v as u32)
    } else {
        Err(D::Error::custom(format!(
            "must be an integer >= 1, got {v}"
        )))
    }
}

/// A vector of three finite numbers.
pub fn finite3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = <[f64; 3]>::deserialize(d)?;
    if v.iter().all(|c| c.is_finite()) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "must be three finite numbers, got {v:?}"
        )))
    }
}

/// A vector of three finite numbers that is not zero (a direction; normalised where used).
pub fn nonzero3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = <[f64; 3]>::deserialize(d)?;
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if v.iter().all(|c| c.is_finite()) && len > 0.0 && len.is_finite() {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "must be a non-zero direction of three finite numbers, got {v:?}"
        )))
    }
}

/// A list of finite numbers > 0 (e.g. settle bands: a NaN band would make every channel
/// "settle" at once).
pub fn positive_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    match v.iter().position(|c| !(c.is_finite() && *c > 0.0)) {
        None => Ok(v),
        Some(i) => Err(D::Error::custom(format!(
            "every entry must be a finite number > 0, got {} at index {i}",
            v[i]
        ))),
    }
}
