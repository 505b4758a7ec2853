//! `--set key.path=value` overrides, applied to a scenario's TOML table before it is
//! validated: the value in TOML syntax (or else taken as a string), `name.N.` indexing an
//! array of tables (`joint_controller.1.saa.r`).

use crate::run::scenario::ScenarioError;
use crate::run::scenario::problem::Problem;

/// The deepest key a scenario has is 5 parts (`joint_controller.1.saa.sensing_off.tolerance`);
/// a longer one cannot name anything, and the depth bounds the tables an override creates.
pub const MAX_KEY_PARTS: usize = 16;

/// A `--set` longer than this cannot be a scenario value (the longest shipped array of
/// instants is well under 1 kB); it bounds the work the TOML parser does on it.
pub const MAX_SET_BYTES: usize = 64 << 10;

/// Applies one `a.b.c=value` override to the table, creating tables on the way.
pub fn apply_set(table: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let shown: String = arg.chars().take(80).collect();
    let shown = if shown.len() < arg.len() {
        format!("{shown}…")
    } else {
        shown
    };
    let (set_key, set_value) = match arg.split_once('=') {
        Some((k, v)) if arg.len() <= MAX_SET_BYTES => (Some(k.trim()), Some(v.trim())),
        _ => (None, None),
    };
    let err = |message: String| {
        let allowed = (message.split_once("allowed: "))
            .or_else(|| message.split_once("allowed index: "))
            .map(|(_, a)| a.to_owned());
        ScenarioError::Set {
            arg: shown.clone(),
            problem: Problem {
                key: set_key.map(str::to_owned),
                value: set_value.map(str::to_owned),
                allowed,
                message,
            },
        }
    };
    if arg.len() > MAX_SET_BYTES {
        return Err(err(format!(
            "{} bytes; allowed: at most {MAX_SET_BYTES}",
            arg.len()
        )));
    }
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| err("expected key=value, e.g. plant.iterations=20".into()))?;
    let keys: Vec<&str> = key.trim().split('.').collect();
    if keys.len() > MAX_KEY_PARTS {
        return Err(err(format!(
            "the key has {} parts; allowed: at most {MAX_KEY_PARTS} (e.g. controller.saa.r)",
            keys.len()
        )));
    }
    if keys.iter().any(|k| k.is_empty()) {
        return Err(err(format!("{:?} is not a dotted key", key.trim())));
    }
    let value = parse_value(raw.trim());
    let (last, parents) = keys.split_last().expect("non-empty");
    let mut t = table;
    let mut i = 0;
    while i < parents.len() {
        let k = parents[i];
        let entry = t
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        // `name.N.` picks entry N of an array of tables (`[[joint_controller]]`).
        let index = parents.get(i + 1).and_then(|n| n.parse::<usize>().ok());
        let entry = match (entry, index) {
            (toml::Value::Array(a), Some(n)) => {
                i += 1;
                let len = a.len();
                a.get_mut(n).ok_or_else(|| {
                    err(format!(
                        "{k} has {len} entries; allowed index: 0..={}",
                        len.saturating_sub(1)
                    ))
                })?
            }
            (toml::Value::Array(a), None) => {
                let len = a.len();
                return Err(err(format!(
                    "{k} is an array of {len} tables: give an index, e.g. {k}.0.<key>"
                )));
            }
            (e, _) => e,
        };
        t = entry
            .as_table_mut()
            .ok_or_else(|| err(format!("{k} is not a table")))?;
        i += 1;
    }
    t.insert(last.to_string(), value);
    Ok(())
}

/// A TOML value (`20`, `0.5`, `true`, `[1, 2]`, `"x"`), or else the raw text as a string.
///
/// An integer beyond TOML's 64-bit signed range stays a string here; the key's own check
/// then says what range it allows (`run.seed`).
pub fn parse_value(raw: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_owned()))
}

/// Refuses a `--set` of a key the command sets itself (it would be overridden silently):
/// `owned` pairs each such key with what sets it instead (a flag, or the command's fixed
/// value), e.g. `("plant.iterations", "--iterations")`.
pub fn refuse_owned(command: &str, sets: &[String], owned: &[(&str, &str)]) -> anyhow::Result<()> {
    for s in sets {
        let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k).trim();
        if let Some((k, by)) = owned.iter().find(|(k, _)| *k == key) {
            anyhow::bail!(
                "--set {k}: {command} sets {k} itself ({by}); allowed: any other scenario key"
            );
        }
    }
    Ok(())
}
