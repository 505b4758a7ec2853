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
    check_field(&format!("{prefix}.{key}"), table, key, v, value_of)
}

/// [`check_def`] for a field not spelled `prefix.key` (an entry of an array of tables, an
/// element of a list, a command-line flag): the error names `field`.
pub fn check_field(
    field: &str,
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
        field_error(field, format!("is {shown}; allowed: {allowed}"))
    })
}
