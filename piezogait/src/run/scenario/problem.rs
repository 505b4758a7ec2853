//! What a refused scenario is about, as data: the dotted key, the value it holds and what is
//! allowed, beside the message the commands print (which stays as it reads). The validators
//! of the tables (`controllers`, `plant_proc`, `monitor`) give them typed; the launcher's own
//! checks and the placement's say them in the house's message form, `key: is value; allowed:
//! range`, which [`Problem::from_message`] reads back.

use crate::input::InputError;

/// A scenario refused: the message as printed, and its key, value and allowed range where
/// the message names them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Problem {
    pub message: String,
    /// The dotted key (`plant.iterations`, `joint_controller[1].saa.r`).
    pub key: Option<String>,
    /// The value it holds, as the message shows it.
    pub value: Option<String>,
    /// What is allowed instead.
    pub allowed: Option<String>,
}

impl Problem {
    /// A problem of `key` holding `value`, `allowed` instead, said as `message`.
    pub fn at(key: &str, value: Option<String>, allowed: Option<String>, message: String) -> Self {
        Problem {
            message,
            key: Some(key.to_owned()),
            value,
            allowed,
        }
    }

    /// Reads the key, value and range back from a message in the house's forms:
    /// `key: is value; allowed: range`, `key: value; allowed: range`, `key = value: allowed
    /// range` (the controllers' form) or `key: reason` (a key alone).
    pub fn from_message(message: String) -> Self {
        let (key, value, allowed) = parse(&message);
        Problem {
            key,
            value,
            allowed,
            message,
        }
    }

    /// The same problem seen from the table at `prefix` (`joint_controller[1]`): the message
    /// says `prefix: message`, and a `controller.` key becomes the prefix's.
    pub fn under(self, prefix: &str) -> Self {
        let key = self.key.map(|k| match k.strip_prefix("controller") {
            Some(rest) if rest.is_empty() || rest.starts_with('.') => format!("{prefix}{rest}"),
            _ => k,
        });
        Problem {
            message: format!("{prefix}: {}", self.message),
            key,
            ..self
        }
    }

    /// The same problem with its message changed by `f` (its data kept).
    pub fn reworded(self, f: impl FnOnce(String) -> String) -> Self {
        Problem {
            message: f(self.message),
            ..self
        }
    }
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Problem {}

impl From<String> for Problem {
    fn from(message: String) -> Self {
        Problem::from_message(message)
    }
}

impl From<controllers::config::ConfigError> for Problem {
    fn from(e: controllers::config::ConfigError) -> Self {
        use controllers::config::ConfigError as E;
        let message = e.to_string();
        match e {
            E::OutOfRange {
                field,
                value,
                allowed,
            } => Problem::at(&field, Some(value), Some(allowed), message),
            E::Invalid { field, reason } => {
                let (value, allowed) = value_and_allowed(&reason);
                Problem::at(&field, value, allowed, message)
            }
            E::MissingModel { kind } => {
                Problem::at(&format!("controller.{kind}"), None, None, message)
            }
        }
    }
}

impl From<plant_proc::fields::FieldError> for Problem {
    fn from(e: plant_proc::fields::FieldError) -> Self {
        let (value, allowed) = value_and_allowed(&e.problem);
        Problem::at(&e.field, value, allowed, e.to_string())
    }
}

impl From<monitor::config::ConfigError> for Problem {
    fn from(e: monitor::config::ConfigError) -> Self {
        let (value, allowed) = (e.value.to_string(), e.range.clone());
        Problem::at(&e.field, Some(value), Some(allowed), e.to_string())
    }
}

/// `(key, value, allowed)` of a message in one of [`Problem::from_message`]'s forms.
fn parse(message: &str) -> (Option<String>, Option<String>, Option<String>) {
    let is_key = |k: &str| !k.is_empty() && !k.contains(char::is_whitespace);
    if let Some((head, allowed)) = message.split_once(": allowed ")
        && let Some((key, value)) = head.split_once(" = ")
        && is_key(key)
    {
        return (
            Some(key.to_owned()),
            Some(value.to_owned()),
            Some(allowed.to_owned()),
        );
    }
    match message.split_once(": ") {
        Some((key, rest)) if is_key(key) => {
            let (value, allowed) = value_and_allowed(rest);
            (Some(key.to_owned()), value, allowed)
        }
        _ => (None, None, None),
    }
}

/// `(value, allowed)` of the part after the key: `is value; allowed: range` or `value;
/// allowed: range`; a reason that says neither gives neither.
fn value_and_allowed(rest: &str) -> (Option<String>, Option<String>) {
    let Some((value, allowed)) = rest.split_once("; allowed: ") else {
        return (None, None);
    };
    let value = value.strip_prefix("is ").unwrap_or(value);
    (Some(value.to_owned()), Some(allowed.to_owned()))
}

/// A scenario refused. [`Problem`] carries what the message says as data (its key, value and
/// allowed range: [`ScenarioError::key`] and the like), the message reads as it always has.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {0}")]
    Read(InputError),
    #[error("scenario {path}: {message}")]
    Parse { path: String, message: String },
    #[error("--set {arg}: {}", problem.message)]
    Set { arg: String, problem: Problem },
    #[error("scenario {path}: {}", problem.message)]
    Invalid { path: String, problem: Problem },
}

impl ScenarioError {
    /// What the error is about as data, where it names a key (`--set` and validation).
    pub fn problem(&self) -> Option<&Problem> {
        match self {
            ScenarioError::Set { problem, .. } | ScenarioError::Invalid { problem, .. } => {
                Some(problem)
            }
            ScenarioError::Read(_) | ScenarioError::Parse { .. } => None,
        }
    }

    /// The dotted key the error is about (`plant.iterations`), if it names one.
    pub fn key(&self) -> Option<&str> {
        self.problem()?.key.as_deref()
    }

    /// The value the key holds, as the message shows it.
    pub fn value(&self) -> Option<&str> {
        self.problem()?.value.as_deref()
    }

    /// What the key allows, as the message says it.
    pub fn allowed(&self) -> Option<&str> {
        self.problem()?.allowed.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(p: &Problem) -> (Option<&str>, Option<&str>, Option<&str>) {
        (p.key.as_deref(), p.value.as_deref(), p.allowed.as_deref())
    }

    #[test]
    fn the_house_forms_are_read_back() {
        let p = Problem::from_message("run.timeout_s: is -1.0; allowed: (0.0, 86400.0]".into());
        assert_eq!(
            parts(&p),
            (Some("run.timeout_s"), Some("-1.0"), Some("(0.0, 86400.0]"))
        );
        let p = Problem::from_message("controller.ha.r = -5.0: allowed [0, 1], the outputs".into());
        assert_eq!(
            parts(&p),
            (
                Some("controller.ha.r"),
                Some("-5.0"),
                Some("[0, 1], the outputs")
            )
        );
        let p = Problem::from_message("plant.preset: unknown".into());
        assert_eq!(parts(&p), (Some("plant.preset"), None, None));
        let p = Problem::from_message("the file is empty; allowed: a scenario".into());
        assert_eq!(parts(&p), (None, None, None));
    }

    #[test]
    fn a_joints_problem_names_the_joints_key() {
        let p = Problem::from_message("controller.saa.r = 9.0: allowed [0, 1]".into());
        let p = p.under("joint_controller[1]");
        assert_eq!(p.key.as_deref(), Some("joint_controller[1].saa.r"));
        assert_eq!(
            p.message,
            "joint_controller[1]: controller.saa.r = 9.0: allowed [0, 1]"
        );
    }
}
