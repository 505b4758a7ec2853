//! The key tables of the arrays of tables (terrain patches and steps, each disturbance kind)
//! against what `validate` enforces, entry by entry (`--set` cannot address an entry).

use models::keys::{KeyDef, Range};

use super::tests::text_of;
use crate::run::scenario::Scenario;

/// An array of tables of the reference, walked on entry `index` of a shipped scenario (after
/// appending `extra`, an entry of a kind the scenario lacks).
struct ArrayWalk {
    /// The array's dotted path (`plant.disturbances`).
    path: &'static [&'static str],
    rows: &'static [KeyDef],
    scenario: &'static str,
    extra: Option<toml::Table>,
    index: usize,
}

fn entry(toml_text: &str) -> Option<toml::Table> {
    Some(toml::from_str(toml_text).unwrap())
}

fn array_walks() -> Vec<ArrayWalk> {
    use plant_proc::config::keys as p;
    let patches: &[&str] = &["plant", "robot", "terrain", "patches"];
    let steps: &[&str] = &["plant", "robot", "terrain", "steps"];
    let d: &[&str] = &["plant", "disturbances"];
    let with = |kind: &str| p::disturbance_kind(kind).unwrap().0;
    let kind = |rows, e: &str| ArrayWalk {
        path: d,
        rows,
        scenario: "hexapod-disturbances",
        extra: entry(e),
        index: 2,
    };
    vec![
        ArrayWalk {
            path: patches,
            rows: p::PATCH,
            scenario: "hexapod-rough",
            extra: None,
            index: 0,
        },
        ArrayWalk {
            path: steps,
            rows: p::STEP,
            scenario: "hexapod-rough",
            extra: entry("x0_m = 0.045\nx1_m = 0.1\nz0_m = -0.01\nz1_m = 0.01\nheight_m = 1e-4"),
            index: 1,
        },
        ArrayWalk {
            path: d,
            rows: p::DISTURBANCE,
            scenario: "hexapod-disturbances",
            extra: None,
            index: 1,
        },
        kind(
            with("friction"),
            "t_s = 2.5\nkind = \"friction\"\nvalue = 0.5",
        ),
        kind(
            with("payload"),
            "t_s = 2.5\nkind = \"payload\"\nvalue = 1e-5",
        ),
        kind(
            with("push"),
            "t_s = 2.5\nkind = \"push\"\nimpulse_n_s = [0.0, 1e-7, 0.0]",
        ),
        kind(
            with("joint"),
            "t_s = 2.5\nkind = \"joint\"\nleg = 5\njoint = 1\nstiffness = 0.9\ngain = 0.95",
        ),
        kind(
            with("terrain-patch"),
            "t_s = 2.5\nkind = \"terrain-patch\"\nvalue = 0.2\nrect_m = [0.0, -0.01, 0.01, 0.01]",
        ),
    ]
}

/// The array at `path` in `t`.
fn array_at<'a>(t: &'a mut toml::Table, path: &[&str]) -> &'a mut Vec<toml::Value> {
    let (last, tables) = path.split_last().unwrap();
    let mut cur = t;
    for part in tables {
        cur = cur.get_mut(*part).unwrap().as_table_mut().unwrap();
    }
    cur.get_mut(*last).unwrap().as_array_mut().unwrap()
}

/// A value as a scenario spells it: integers without a fraction, lists of n copies.
fn value_of_row(d: &KeyDef, v: f64) -> toml::Value {
    match d.range {
        Range::Int(..) => toml::Value::Integer(v as i64),
        Range::Each(len, ..) => toml::Value::Array(vec![toml::Value::Float(v); len]),
        _ => toml::Value::Float(v),
    }
}

/// Issue 17, the arrays of tables: every numeric row of a terrain patch, a step and each
/// disturbance kind, set just outside its range in one entry of a shipped scenario, is
/// refused naming the entry's key and the row's range; a kind not among the kinds is refused.
#[test]
fn every_range_of_an_array_entry_is_the_one_validate_enforces() {
    let mut checked = 0;
    for w in array_walks() {
        let mut t: toml::Table = toml::from_str(text_of(w.scenario)).unwrap();
        if let Some(e) = &w.extra {
            array_at(&mut t, w.path).push(toml::Value::Table(e.clone()));
        }
        let text = toml::to_string(&t).unwrap();
        Scenario::from_str(&text, w.scenario, w.scenario, &[])
            .unwrap_or_else(|e| panic!("{}: {e}", w.scenario));
        let entry = array_at(&mut t, w.path)[w.index]
            .as_table()
            .unwrap()
            .clone();
        let number = |k: &str| {
            let v = entry.get(k)?;
            v.as_float().or(v.as_integer().map(|i| i as f64))
        };
        let at = |k: &str| match k {
            "half_extent_m" => 0.5,
            "plant.legs" => 6.0,
            _ => number(k).unwrap_or_else(|| panic!("{k}: no value")),
        };
        let field = format!("{}[{}]", w.path.join("."), w.index);
        for d in w.rows {
            let mut bad: Vec<(toml::Value, String)> = d
                .just_outside(&at)
                .into_iter()
                .map(|v| (value_of_row(d, v), d.allowed_at(&at)))
                .collect();
            if let Range::Choice(choices) = d.range {
                bad.push(("no-such-choice".into(), choices[0].to_owned()));
            }
            for (v, allowed) in bad {
                let mut t = t.clone();
                array_at(&mut t, w.path)[w.index]
                    .as_table_mut()
                    .unwrap()
                    .insert(d.key.to_owned(), v.clone());
                let text = toml::to_string(&t).unwrap();
                let e = Scenario::from_str(&text, w.scenario, w.scenario, &[])
                    .map(|_| ())
                    .expect_err(&format!("{field}.{} = {v} accepted", d.key))
                    .to_string();
                let named = match d.range {
                    Range::Choice(_) => w.path.join("."),
                    _ => format!("{field}.{}", d.key),
                };
                assert!(
                    e.contains(&named) && e.contains(&allowed),
                    "{field}.{} = {v}: the error should name {named} and {allowed:?}: {e}",
                    d.key
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 30, "{checked} refusals checked");
}
