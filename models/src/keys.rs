//! Scenario key definitions: one row per key (unit, default, allowed range, meaning, the
//! dissertation's equation), so that a validator's range check, its error message and the
//! commented reference `piezogait scenarios --show` prints all come from the same row. The
//! tables themselves live next to the structs they describe (`controllers::keys`,
//! `plant_proc::config::keys`, the launcher's `[run]`); this module only holds the row type
//! and the checks, which need nothing but numbers.

/// One end of an allowed range: a number, or a number derived from another key of the same
/// table (`tau_s_s` ≥ `tau_p_s`, `tau_d_s` ≤ 1/`f_d_hz`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    Num(f64),
    /// `scale` × the value of `key`, shown as `label` (the key's name when empty).
    Key {
        key: &'static str,
        scale: f64,
        label: &'static str,
    },
    /// `scale` / the value of `key`.
    Inv {
        key: &'static str,
        scale: f64,
    },
    /// The value of `key` plus `add` (`len(tau_init_s) + 1`).
    Plus {
        key: &'static str,
        add: f64,
    },
}

impl Bound {
    /// Another key's value, unscaled.
    pub const fn key(key: &'static str) -> Bound {
        Bound::Key {
            key,
            scale: 1.0,
            label: "",
        }
    }

    fn at(&self, value_of: &dyn Fn(&str) -> f64) -> f64 {
        match *self {
            Bound::Num(v) => v,
            Bound::Key { key, scale, .. } => scale * value_of(key),
            Bound::Inv { key, scale } => scale / value_of(key),
            Bound::Plus { key, add } => value_of(key) + add,
        }
    }

    fn symbol(&self, int: bool) -> String {
        match *self {
            Bound::Num(v) if int => format!("{}", v as u64),
            Bound::Num(v) => format!("{v:?}"),
            Bound::Key { label, .. } if !label.is_empty() => label.to_owned(),
            Bound::Key {
                key, scale: 1.0, ..
            } => key.to_owned(),
            Bound::Key { key, scale, .. } => format!("{scale:?}·{key}"),
            Bound::Inv { key, scale: 1.0 } => format!("1/{key}"),
            Bound::Inv { key, scale } => format!("{scale:?}/{key}"),
            Bound::Plus { key, add } if add < 0.0 => format!("{key} − {}", -add),
            Bound::Plus { key, add } if add.fract() == 0.0 => format!("{key} + {add}"),
            Bound::Plus { key, add } => format!("{key} + {add:?}"),
        }
    }
}

/// What a key allows. The numeric kinds are checked by [`KeyDef::check`]; the others are
/// enforced by the parser (`Bool`, `Choice`) or by the validator's own rule, which `Rule`
/// states in words.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// `lo <= v <= hi`, finite.
    Closed(Bound, Bound),
    /// `lo < v <= hi`, finite.
    OpenClosed(Bound, Bound),
    /// An integer with `lo <= v <= hi`.
    Int(Bound, Bound),
    /// A list of this many numbers, each `lo <= v <= hi`, finite (an impulse's x y z): the
    /// validator checks each element with [`KeyDef::check`].
    Each(usize, Bound, Bound),
    /// Any finite number.
    Finite,
    Bool,
    /// One of these strings.
    Choice(&'static [&'static str]),
    /// A rule the validator states itself (lists, tables, cross-key conditions).
    Rule(&'static str),
}

/// A key's default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KeyDefault {
    /// The default, in TOML syntax.
    Value(&'static str),
    /// Optional; what leaving it out means.
    Omitted(&'static str),
    /// The scenario must set it.
    Required,
}

/// One scenario key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyDef {
    /// The key inside its table (`tau_p_s` of `[controller.ha]`).
    pub key: &'static str,
    /// Its unit as the reference prints it ("" for a number without one).
    pub unit: &'static str,
    pub default: KeyDefault,
    pub range: Range,
    /// One line for users.
    pub meaning: &'static str,
    /// The dissertation's equation or section, if there is one ("" otherwise).
    pub eq: &'static str,
}

impl KeyDef {
    /// `v` against the range, the other keys' values from `value_of`: `Err(allowed)` (the
    /// range with its bounds evaluated, in the key's unit) when outside. Non-numeric ranges
    /// accept every number (their checks are elsewhere).
    pub fn check(&self, v: f64, value_of: &dyn Fn(&str) -> f64) -> Result<(), String> {
        let ok = match self.range {
            Range::Closed(lo, hi) | Range::Int(lo, hi) | Range::Each(_, lo, hi) => {
                v.is_finite() && v >= lo.at(value_of) && v <= hi.at(value_of)
            }
            Range::OpenClosed(lo, hi) => {
                v.is_finite() && v > lo.at(value_of) && v <= hi.at(value_of)
            }
            Range::Finite => v.is_finite(),
            Range::Bool | Range::Choice(_) | Range::Rule(_) => true,
        };
        if ok {
            Ok(())
        } else {
            Err(self.allowed_at(value_of))
        }
    }

    /// The range with derived bounds evaluated (`[0.0, 0.05] s (… step_duration_s)`), as
    /// errors show it.
    pub fn allowed_at(&self, value_of: &dyn Fn(&str) -> f64) -> String {
        let eval = |b: Bound, int: bool| match b {
            Bound::Num(_) => b.symbol(int),
            _ if int => format!("{}", b.at(value_of).floor() as u64),
            _ => shown(b.at(value_of)),
        };
        let derived = |lo: Bound, hi: Bound| {
            let d: Vec<String> = [lo, hi]
                .iter()
                .filter(|b| !matches!(b, Bound::Num(_)))
                .map(|b| b.symbol(false))
                .collect();
            if d.is_empty() {
                String::new()
            } else {
                format!(" ({})", d.join(", "))
            }
        };
        let unit = self.unit_suffix();
        match self.range {
            Range::Closed(lo, hi) => format!(
                "[{}, {}]{unit}{}",
                eval(lo, false),
                eval(hi, false),
                derived(lo, hi)
            ),
            Range::OpenClosed(lo, hi) => format!(
                "({}, {}]{unit}{}",
                eval(lo, false),
                eval(hi, false),
                derived(lo, hi)
            ),
            Range::Int(lo, hi) => format!(
                "integers {}..={}{unit}{}",
                eval(lo, true),
                eval(hi, true),
                derived(lo, hi)
            ),
            Range::Each(len, lo, hi) => format!(
                "{len} numbers, each in [{}, {}]{unit}{}",
                eval(lo, false),
                eval(hi, false),
                derived(lo, hi)
            ),
            _ => self.allowed(),
        }
    }

    /// The range as the reference prints it, derived bounds by name (`[0.0, step_duration_s]`).
    pub fn allowed(&self) -> String {
        let unit = self.unit_suffix();
        match self.range {
            Range::Closed(lo, hi) => format!("[{}, {}]{unit}", lo.symbol(false), hi.symbol(false)),
            Range::OpenClosed(lo, hi) => {
                format!("({}, {}]{unit}", lo.symbol(false), hi.symbol(false))
            }
            Range::Int(lo, hi) => format!("{}..={}{unit}", lo.symbol(true), hi.symbol(true)),
            Range::Each(len, lo, hi) => format!(
                "{len} numbers, each in [{}, {}]{unit}",
                lo.symbol(false),
                hi.symbol(false)
            ),
            Range::Finite if self.unit.is_empty() => "a finite number".into(),
            Range::Finite => format!("a finite number, in {}", self.unit),
            Range::Bool => "true | false".into(),
            Range::Choice(c) => c
                .iter()
                .map(|s| format!("\"{s}\""))
                .collect::<Vec<_>>()
                .join(" | "),
            Range::Rule(r) => r.into(),
        }
    }

    fn unit_suffix(&self) -> String {
        if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        }
    }

    /// The comment the reference prints after the key: unit, default, range, meaning and
    /// equation.
    pub fn comment(&self) -> String {
        let default = match self.default {
            KeyDefault::Value(v) => format!("default {v}"),
            KeyDefault::Omitted(what) => format!("optional: {what}"),
            KeyDefault::Required => "required".into(),
        };
        let eq = if self.eq.is_empty() {
            String::new()
        } else {
            format!(" {}", self.eq)
        };
        format!(
            "{}; {default}; allowed {}{eq}",
            self.meaning,
            self.allowed()
        )
    }

    /// A number just outside the range (`None` where there is none a scenario can spell, as
    /// below 0 for an unsigned integer), for the tests that make each table honest.
    pub fn just_outside(&self, value_of: &dyn Fn(&str) -> f64) -> Vec<f64> {
        let nudge = |v: f64, dir: f64| v + dir * 1e-6 * v.abs().max(1e-3);
        match self.range {
            Range::Closed(lo, hi) | Range::Each(_, lo, hi) => {
                vec![nudge(lo.at(value_of), -1.0), nudge(hi.at(value_of), 1.0)]
            }
            Range::OpenClosed(lo, hi) => vec![lo.at(value_of), nudge(hi.at(value_of), 1.0)],
            Range::Int(lo, hi) => {
                let (lo, hi) = (lo.at(value_of).ceil(), hi.at(value_of).floor());
                let mut out = vec![hi + 1.0];
                if lo >= 1.0 {
                    out.insert(0, lo - 1.0);
                }
                out
            }
            Range::Finite => vec![f64::NAN],
            _ => Vec::new(),
        }
    }
}

/// A derived bound as errors show it: to 15 significant digits, so that 0.2 × 0.1 reads
/// 0.02, not 0.020000000000000004 (the check itself uses the exact product).
fn shown(v: f64) -> String {
    let r: f64 = format!("{v:.14e}").parse().unwrap_or(v);
    format!("{r:?}")
}

/// The row of `key` in `table`. Each validator names its own table's keys, so a missing row
/// is a programming error the shipped scenarios' validation finds at once.
pub fn def<'a>(table: &'a [KeyDef], key: &str) -> &'a KeyDef {
    table
        .iter()
        .find(|d| d.key == key)
        .unwrap_or_else(|| panic!("scenario key {key:?} has no row in its key table"))
}

/// Terse `const` constructors for writing key tables (`row(key, unit, v("1"), range, meaning,
/// eq)`, `n(0.0)`, `key("tau_p_s")`): the tables next to their structs all use these.
pub mod table {
    use super::{Bound, KeyDef, KeyDefault, Range};

    /// A number as a range end.
    pub const fn n(v: f64) -> Bound {
        Bound::Num(v)
    }
    /// Another key's value as a range end.
    pub const fn key(k: &'static str) -> Bound {
        Bound::key(k)
    }
    /// A default as the scenario spells it.
    pub const fn v(s: &'static str) -> KeyDefault {
        KeyDefault::Value(s)
    }
    /// One key's row.
    pub const fn row(
        key: &'static str,
        unit: &'static str,
        default: KeyDefault,
        range: Range,
        meaning: &'static str,
        eq: &'static str,
    ) -> KeyDef {
        KeyDef {
            key,
            unit,
            default,
            range,
            meaning,
            eq,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: &[KeyDef] = &[
        KeyDef {
            key: "t_n",
            unit: "s",
            default: KeyDefault::Value("0.05"),
            range: Range::OpenClosed(Bound::Num(0.0), Bound::Num(10.0)),
            meaning: "step",
            eq: "",
        },
        KeyDef {
            key: "tau",
            unit: "s",
            default: KeyDefault::Value("0.002"),
            range: Range::Closed(Bound::Num(0.0), Bound::key("t_n")),
            meaning: "pulse",
            eq: "(3.20)",
        },
        KeyDef {
            key: "n",
            unit: "",
            default: KeyDefault::Value("3"),
            range: Range::Int(
                Bound::Num(1.0),
                Bound::Key {
                    key: "t_n",
                    scale: 100.0,
                    label: "",
                },
            ),
            meaning: "count",
            eq: "",
        },
    ];

    fn at(k: &str) -> f64 {
        match k {
            "t_n" => 0.05,
            _ => unreachable!(),
        }
    }

    #[test]
    fn derived_bounds_are_evaluated_in_checks_and_named_in_the_reference() {
        let tau = def(T, "tau");
        assert_eq!(tau.check(0.05, &at), Ok(()));
        assert_eq!(
            tau.check(0.0500001, &at),
            Err("[0.0, 0.05] s (t_n)".to_owned())
        );
        assert!(tau.check(f64::NAN, &at).is_err());
        assert_eq!(tau.allowed(), "[0.0, t_n] s");
        assert_eq!(
            tau.comment(),
            "pulse; default 0.002; allowed [0.0, t_n] s (3.20)"
        );
        let n = def(T, "n");
        assert_eq!(n.check(5.0, &at), Ok(()));
        assert_eq!(
            n.check(6.0, &at),
            Err("integers 1..=5 (100.0·t_n)".to_owned())
        );
        assert_eq!(
            def(T, "t_n").check(0.0, &at),
            Err("(0.0, 10.0] s".to_owned())
        );
    }

    #[test]
    fn just_outside_is_refused_and_just_inside_is_not() {
        for d in T {
            for v in d.just_outside(&at) {
                assert!(d.check(v, &at).is_err(), "{} = {v}", d.key);
            }
        }
        assert_eq!(def(T, "n").just_outside(&at), vec![0.0, 6.0]);
    }

    #[test]
    fn lists_and_bounds_below_another_key_read_as_written() {
        let each = KeyDef {
            range: Range::Each(3, Bound::Num(-1.0), Bound::key("t_n")),
            ..T[0]
        };
        assert_eq!(each.allowed(), "3 numbers, each in [-1.0, t_n] s");
        assert_eq!(
            each.check(0.06, &at),
            Err("3 numbers, each in [-1.0, 0.05] s (t_n)".to_owned())
        );
        assert_eq!(each.check(-1.0, &at), Ok(()));
        let below = KeyDef {
            range: Range::Int(
                Bound::Num(0.0),
                Bound::Plus {
                    key: "t_n",
                    add: -1.0,
                },
            ),
            ..T[2]
        };
        assert_eq!(below.allowed(), "0..=t_n − 1");
        let above = KeyDef {
            range: Range::Closed(
                Bound::Plus {
                    key: "t_n",
                    add: 1e-6,
                },
                Bound::Num(1.0),
            ),
            ..T[0]
        };
        assert_eq!(above.allowed(), "[t_n + 1e-6, 1.0] s");
        let fifth = KeyDef {
            range: Range::Closed(
                Bound::Num(0.0),
                Bound::Key {
                    key: "t_n",
                    scale: 0.2,
                    label: "t_n/5",
                },
            ),
            ..T[0]
        };
        let tenth = |_: &str| 0.1;
        assert_eq!(fifth.allowed_at(&tenth), "[0.0, 0.02] s (t_n/5)");
    }
}
