//! Validation helpers every parameter struct uses: one error type naming the dotted field and
//! the allowed range, and the range checks behind it. NaN is rejected everywhere. Numbers are
//! shown as Rust's `{:?}` shows them (shortest round trip, exponent form when very large or
//! small), so 1e300 is "1e300", not three hundred digits.

use models::keys::{KeyDef, Range};

/// A configuration value outside its allowed range, or a configuration that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// `field` holds `value`, which is not `allowed`.
    #[error("{field} = {value}: allowed {allowed}")]
    OutOfRange {
        field: String,
        value: String,
        allowed: String,
    },
    /// A structural problem (length mismatch, missing preset, ...).
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
    /// LQG and PWM are designed from the nominal model, which the caller did not supply.
    #[error("controller.{kind}: needs the nominal model (A, B, C, u_max) of the joint preset")]
    MissingModel { kind: &'static str },
}

impl ConfigError {
    pub(crate) fn invalid(field: String, reason: impl Into<String>) -> Self {
        ConfigError::Invalid {
            field,
            reason: reason.into(),
        }
    }
}

/// Builds dotted field names and range errors for one parameter table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fields<'a>(pub &'a str);

impl Fields<'_> {
    pub fn name(&self, field: &str) -> String {
        format!("{}.{field}", self.0)
    }

    fn out(&self, field: &str, value: impl std::fmt::Display, allowed: String) -> ConfigError {
        ConfigError::OutOfRange {
            field: self.name(field),
            value: value.to_string(),
            allowed,
        }
    }

    /// `v` against the row `key` of `table` ([`crate::keys`]), the row's derived bounds from
    /// `value_of` (the other keys of the same table): the error shows the row's range.
    pub fn def(
        &self,
        table: &[KeyDef],
        key: &str,
        v: f64,
        value_of: &dyn Fn(&str) -> f64,
    ) -> Result<(), ConfigError> {
        let d = models::keys::def(table, key);
        d.check(v, value_of).map_err(|allowed| {
            let shown = match d.range {
                Range::Int(..) => format!("{}", v as u64),
                _ => num(v),
            };
            self.out(key, shown, allowed)
        })
    }

    /// [`Fields::def`] for a row whose bounds are all numbers.
    pub fn fixed(&self, table: &[KeyDef], key: &str, v: f64) -> Result<(), ConfigError> {
        self.def(table, key, v, &|k| {
            panic!("{key}'s range names {k}: use Fields::def")
        })
    }

    /// `lo <= v <= hi`, finite.
    pub fn closed(&self, field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(self.out(field, num(v), format!("[{}, {}]", num(lo), num(hi))))
        }
    }

    /// `lo < v <= hi`, finite.
    pub fn open_closed(&self, field: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v > lo && v <= hi {
            Ok(())
        } else {
            Err(self.out(field, num(v), format!("({}, {}]", num(lo), num(hi))))
        }
    }

    /// `lo <= v <= hi` for integers.
    pub fn int(&self, field: &str, v: u64, lo: u64, hi: u64) -> Result<(), ConfigError> {
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.out(field, v, format!("[{lo}, {hi}]")))
        }
    }

    /// A `[lo, hi]` range with `lo_min <= lo <= hi <= hi_max`.
    pub fn range(
        &self,
        field: &str,
        v: [f64; 2],
        lo_min: f64,
        hi_max: f64,
    ) -> Result<(), ConfigError> {
        let ok =
            v.iter().all(|x| x.is_finite()) && lo_min <= v[0] && v[0] <= v[1] && v[1] <= hi_max;
        if ok {
            Ok(())
        } else {
            Err(self.out(
                field,
                format!("[{}, {}]", num(v[0]), num(v[1])),
                format!(
                    "[lo, hi] with {} <= lo <= hi <= {}",
                    num(lo_min),
                    num(hi_max)
                ),
            ))
        }
    }
}

/// A number as errors show it (see the module doc).
pub fn num(v: f64) -> String {
    format!("{v:?}")
}

/// Seconds to whole nanoseconds (rounded), for sample instants.
pub(crate) fn s_to_ns(s: f64) -> u64 {
    (s * 1e9).round().max(0.0) as u64
}

/// Whole nanoseconds to seconds.
pub(crate) fn ns_to_s(ns: u64) -> f64 {
    ns as f64 * 1e-9
}
