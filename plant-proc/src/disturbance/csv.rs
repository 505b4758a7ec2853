//! The one codec between a disturbance as applied and a row of `events.csv`: the plant writes
//! the rows ([`write_row`]), `piezogait replay` reads them back ([`parse_row`]). Which column
//! each of a kind's numbers goes to is its [`KindDef`](super::kind::KindDef)'s ([`Column`]).
//!
//! Every row has every kind's columns; those a kind does not have hold their neutral values
//! (μ and payload 0, impulse 0, leg and joint 0, stiffness and gain 1, rectangle 0).
//! `friction_mu` is the friction coefficient μ (friction, terrain-patch; dimensionless),
//! `payload_kg` the payload mass (payload): one unit per column. `time_s` is `t_ns` in
//! seconds for readers; `t_ns` (exact) is what replay reads.
//!
//! Older logs still parse ([`Layout`]; each has its own column count, so a row alone says
//! which it is): 15 columns with one `value` column for μ or kg (issue 17's first pass), 14
//! from before `time_s` (`t_ns` first, the impulse columns then named `impulse_x`…,
//! `joint_index` then `joint`), and 10 from before terrain patches (no rectangle).

use std::io::Write;

use super::Disturbance;
use super::kind::{Column, MAX_NUMBERS};
use super::kinds;

/// The header line of `events.csv`.
pub const HEADER: &str = "time_s,t_ns,kind,friction_mu,payload_kg,impulse_x_n_s,impulse_y_n_s,\
impulse_z_n_s,leg,joint_index,stiffness,gain,x0_m,z0_m,x1_m,z1_m";

/// The header of logs written with one `value` column (μ or kg) for both (15 columns).
pub const HEADER_WITH_VALUE: &str = "time_s,t_ns,kind,value,impulse_x_n_s,impulse_y_n_s,\
impulse_z_n_s,leg,joint_index,stiffness,gain,x0_m,z0_m,x1_m,z1_m";

/// The header of logs written before `time_s` (14 columns; 10 before terrain patches).
pub const HEADER_BEFORE_TIME_S: &str =
    "t_ns,kind,value,impulse_x,impulse_y,impulse_z,leg,joint,stiffness,gain,x0_m,z0_m,x1_m,z1_m";

/// The layouts `events.csv` has had, newest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// [`HEADER`]: `friction_mu` and `payload_kg` apart (16 columns).
    Current,
    /// [`HEADER_WITH_VALUE`]: one `value` column (15).
    WithValue,
    /// [`HEADER_BEFORE_TIME_S`]: no `time_s` (14).
    BeforeTimeS,
    /// The first 10 columns of [`HEADER_BEFORE_TIME_S`]: no terrain patches (10).
    BeforeTerrainPatches,
}

impl Layout {
    pub const ALL: [Layout; 4] = [
        Layout::Current,
        Layout::WithValue,
        Layout::BeforeTimeS,
        Layout::BeforeTerrainPatches,
    ];

    /// The columns of a row.
    pub fn columns(self) -> usize {
        match self {
            Layout::Current => 16,
            Layout::WithValue => 15,
            Layout::BeforeTimeS => 14,
            Layout::BeforeTerrainPatches => 10,
        }
    }

    /// The header line.
    pub fn header(self) -> String {
        match self {
            Layout::Current => HEADER.to_owned(),
            Layout::WithValue => HEADER_WITH_VALUE.to_owned(),
            Layout::BeforeTimeS => HEADER_BEFORE_TIME_S.to_owned(),
            Layout::BeforeTerrainPatches => HEADER_BEFORE_TIME_S
                .split(',')
                .take(10)
                .collect::<Vec<_>>()
                .join(","),
        }
    }

    /// The layout whose header is `line`, if any.
    pub fn of_header(line: &str) -> Option<Layout> {
        Layout::ALL.into_iter().find(|l| l.header() == line)
    }

    fn of_columns(n: usize) -> Option<Layout> {
        Layout::ALL.into_iter().find(|l| l.columns() == n)
    }
}

/// Writes the row (and its newline) of `d`, applied at the rendezvous `t_ns`.
pub fn write_row(w: &mut impl Write, t_ns: u64, d: &Disturbance) -> std::io::Result<()> {
    let mut columns = Column::ALL.map(Column::neutral);
    for (n, v) in d.def().numbers.iter().zip(d.numbers()) {
        columns[n.column as usize] = v;
    }
    write!(
        w,
        "{},{t_ns},{}",
        ipc_types::columns::seconds(t_ns),
        d.kind()
    )?;
    for v in columns {
        write!(w, ",{v}")?;
    }
    writeln!(w)
}

/// Why a line is not an `events.csv` row.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("malformed line {line:?}: {problem}")]
pub struct CsvError {
    pub line: String,
    pub problem: String,
}

/// The rendezvous time (ns) and the disturbance of one row (without its newline).
pub fn parse_row(line: &str) -> Result<(u64, Disturbance), CsvError> {
    let bad = |problem: String| CsvError {
        line: line.to_owned(),
        problem,
    };
    let cells: Vec<&str> = line.split(',').collect();
    let Some(layout) = Layout::of_columns(cells.len()) else {
        return Err(bad(format!(
            "{} columns; allowed: 16 ({HEADER}), 15 (one value column), 14 (before time_s) \
             or 10 (before terrain patches)",
            cells.len()
        )));
    };
    let header = layout.header();
    let names: Vec<&str> = header.split(',').collect();
    let at = |name: &str| names.iter().position(|n| *n == name).map(|i| cells[i]);
    let t = at("t_ns").unwrap_or_default();
    let t_ns = t
        .parse::<u64>()
        .map_err(|e| bad(format!("t_ns {t:?}: {e}")))?;
    // `time_s` is for people; the exact `t_ns` is the one read, and the two must agree.
    let exact = ipc_types::columns::seconds(t_ns).to_string();
    if let Some(t) = at("time_s").filter(|t| *t != exact) {
        return Err(bad(format!(
            "time_s {t:?} is not t_ns {t_ns} in seconds ({exact})"
        )));
    }
    // The cell of `c` in this layout, under its name then or now, and that name.
    let cell = |c: Column| {
        let name = if names.contains(&c.name()) {
            c.name()
        } else {
            c.older_name().filter(|o| names.contains(o))?
        };
        Some((name, at(name)?))
    };
    let number = |c: Column| -> Result<Option<f64>, CsvError> {
        let Some((name, text)) = cell(c) else {
            return Ok(None);
        };
        let e = |e: &dyn std::fmt::Display| bad(format!("{name} ({text:?}): {e}"));
        Ok(Some(if c.whole() {
            text.parse::<usize>().map_err(|x| e(&x))? as f64
        } else {
            text.parse::<f64>().map_err(|x| e(&x))?
        }))
    };
    // Every number in the row parses, whichever kind reads it.
    for c in Column::ALL {
        number(c)?;
    }
    let kind = at("kind").unwrap_or_default();
    let Some(def) = kinds::by_name(kind) else {
        return Err(bad(format!(
            "kind {kind:?}; allowed: {}",
            Disturbance::KINDS.join(", ")
        )));
    };
    let mut v = [0.0; MAX_NUMBERS];
    let mut missing = Vec::new();
    for (n, x) in def.numbers.iter().zip(&mut v) {
        match number(n.column)? {
            Some(parsed) => *x = parsed,
            None => missing.push(n.column.name()),
        }
    }
    if !missing.is_empty() {
        return Err(bad(format!(
            "a {kind} row needs the columns {}",
            missing.join(", ")
        )));
    }
    let d = Disturbance::from_numbers(def, &v).expect("every registered kind has its variant");
    Ok((t_ns, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::kinds::friction::Friction;
    use crate::disturbance::kinds::joint::Joint;
    use crate::disturbance::kinds::payload::Payload;
    use crate::disturbance::kinds::push::Push;
    use crate::disturbance::kinds::terrain_patch::TerrainPatch;

    fn row(t_ns: u64, d: &Disturbance) -> String {
        let mut v = Vec::new();
        write_row(&mut v, t_ns, d).unwrap();
        String::from_utf8(v).unwrap()
    }

    /// The rows the plant writes (byte for byte) and what replay reads from them.
    #[test]
    fn rows_are_the_recorded_ones_and_read_back() {
        let cases = [
            (
                Disturbance::Friction(Friction { value: 0.3 }),
                "1.000000000,1000000000,friction,0.3,0,0,0,0,0,0,1,1,0,0,0,0\n",
            ),
            (
                Disturbance::Payload(Payload { value: 2e-5 }),
                "1.000000000,1000000000,payload,0,0.00002,0,0,0,0,0,1,1,0,0,0,0\n",
            ),
            (
                Disturbance::Push(Push {
                    impulse_n_s: [0.0, -1e-7, 2e-7],
                }),
                "1.000000000,1000000000,push,0,0,0,-0.0000001,0.0000002,0,0,1,1,0,0,0,0\n",
            ),
            (
                Disturbance::Joint(Joint {
                    leg: 2,
                    joint: 1,
                    stiffness: 0.9,
                    gain: 0.95,
                }),
                "1.000000000,1000000000,joint,0,0,0,0,0,2,1,0.9,0.95,0,0,0,0\n",
            ),
            (
                Disturbance::TerrainPatch(TerrainPatch {
                    value: 0.9,
                    rect_m: [-0.01, -0.02, 0.05, 0.02],
                }),
                "1.000000000,1000000000,terrain-patch,0.9,0,0,0,0,0,0,1,1,-0.01,-0.02,0.05,0.02\n",
            ),
        ];
        for (d, text) in cases {
            assert_eq!(row(1_000_000_000, &d), text);
            assert_eq!(parse_row(text.trim_end()), Ok((1_000_000_000, d)));
        }
        for l in Layout::ALL {
            assert_eq!(l.header().split(',').count(), l.columns(), "{l:?}");
            assert_eq!(Layout::of_header(&l.header()), Some(l));
        }
        assert_eq!(Layout::of_header("time_s,t_ns,kind"), None);
    }

    /// Rows as the plant wrote them with one `value` column (15 columns, issue 17's first
    /// pass): the payload's kg and the friction's μ both read from it.
    #[test]
    fn rows_with_one_value_column() {
        let payload = "1.000000000,1000000000,payload,0.00002,0,0,0,0,0,1,1,0,0,0,0";
        let friction = "2.500000000,2500000000,friction,0.3,0,0,0,0,0,1,1,0,0,0,0";
        let patch = "1.000000000,1000000000,terrain-patch,0.9,0,0,0,0,0,1,1,-0.01,-0.02,0.05,0.02";
        assert_eq!(
            parse_row(payload),
            Ok((1_000_000_000, Disturbance::Payload(Payload { value: 2e-5 })))
        );
        assert_eq!(
            parse_row(friction),
            Ok((
                2_500_000_000,
                Disturbance::Friction(Friction { value: 0.3 })
            ))
        );
        let (_, d) = parse_row(patch).unwrap();
        assert_eq!(
            d,
            Disturbance::TerrainPatch(TerrainPatch {
                value: 0.9,
                rect_m: [-0.01, -0.02, 0.05, 0.02]
            })
        );
    }

    /// Rows from before `time_s` (14 columns) and before terrain patches (10).
    #[test]
    fn rows_before_time_s_and_before_terrain_patches() {
        let push = "20000000,push,0,0,-0.0000001,0.0000002,0,0,1,1,0,0,0,0";
        assert_eq!(
            parse_row(push),
            Ok((
                20_000_000,
                Disturbance::Push(Push {
                    impulse_n_s: [0.0, -1e-7, 2e-7]
                })
            ))
        );
        let payload = "20000000,payload,0.00002,0,0,0,0,0,1,1,0,0,0,0";
        assert_eq!(
            parse_row(payload),
            Ok((20_000_000, Disturbance::Payload(Payload { value: 2e-5 })))
        );
        let joint = "3000000000,joint,0,0,0,0,2,1,0.9,0.95";
        let want = Disturbance::Joint(Joint {
            leg: 2,
            joint: 1,
            stiffness: 0.9,
            gain: 0.95,
        });
        assert_eq!(parse_row(joint), Ok((3_000_000_000, want)));
    }

    #[test]
    fn old_and_bad_rows() {
        let before_time_s = "20000000,friction,0.3,0,0,0,0,0,1,1,0,0,0,0";
        assert_eq!(
            parse_row(before_time_s),
            Ok((20_000_000, Disturbance::Friction(Friction { value: 0.3 })))
        );
        let e = parse_row("1.5,1000000000,friction,0.3,0,0,0,0,0,0,1,1,0,0,0,0").unwrap_err();
        assert!(e.problem.contains("time_s"), "{e}");
        let e = parse_row("1.000000000,1000000000,payload,0,x,0,0,0,0,0,1,1,0,0,0,0").unwrap_err();
        assert!(e.problem.contains("payload_kg"), "{e}");
        let old = "20000000,friction,0.3,0,0,0,0,0,1,1";
        assert_eq!(
            parse_row(old),
            Ok((20_000_000, Disturbance::Friction(Friction { value: 0.3 })))
        );
        let e = parse_row("20000000,terrain-patch,0.3,0,0,0,0,0,1,1").unwrap_err();
        assert!(e.problem.contains("x0_m"), "{e}");
        let e = parse_row("20000000,gust,0.3,0,0,0,0,0,1,1").unwrap_err();
        assert!(
            e.problem.contains("gust") && e.problem.contains("terrain-patch"),
            "{e}"
        );
        let e = parse_row("20000000,joint,0,0,0,0,x,1,1,1").unwrap_err();
        assert!(e.problem.contains("leg (\"x\")"), "{e}");
        let e = parse_row("1,2,3").unwrap_err();
        assert!(e.problem.contains("3 columns; allowed: 16"), "{e}");
    }
}
