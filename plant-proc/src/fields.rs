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
