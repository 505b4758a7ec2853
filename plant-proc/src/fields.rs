//! Scenario field errors and the range checks that produce them: every error names the dotted
//! scenario key (`plant.disturbances[2].value`) and what is allowed.

/// A scenario error naming the field and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct FieldError {
    pub field: String,
    pub problem: String,
}

pub fn field_error(field: &str, problem: impl Into<String>) -> FieldError {
    FieldError {
        field: field.to_owned(),
        problem: problem.into(),
    }
}

/// Errors unless `v` is finite and in `[lo, hi]`. Numbers show as `{:?}` shows them (1e300,
/// not three hundred digits).
pub fn check_range(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), FieldError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(field_error(
            field,
            format!("is {v:?}; allowed: a finite number in [{lo:?}, {hi:?}] {unit}"),
        ))
    }
}

/// Errors unless `v` lies in the range of row `key` of `table` (`crate::config::keys`), its
/// derived bounds from `value_of` (the other keys of the same table); the error names
/// `prefix.key` and shows the row's range.
pub fn check_def(
    prefix: &str,
    table: &[models::keys::KeyDef],
    key: &str,
    v: f64,
    value_of: &dyn Fn(&str) -> f64,
) -> Result<(), FieldError> {
    let d = models::keys::def(table, key);
    d.check(v, value_of).map_err(|allowed| {
        let shown = match d.range {
            models::keys::Range::Int(..) => format!("{}", v as u64),
            _ => format!("{v:?}"),
        };
        field_error(
            &format!("{prefix}.{key}"),
            format!("is {shown}; allowed: {allowed}"),
        )
    })
}
