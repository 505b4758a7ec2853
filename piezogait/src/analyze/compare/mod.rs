//! `piezogait compare macro-testbed|mems-leg`: the analogue of Table 5.1 / 5.2 from real
//! co-simulations of the LQG, PWM and on-off (HA or SAA) scenarios, with sensing off after
//! convergence (§5.1). Every number comes from the runs and the power models.
//!
//! ```no_run
//! use piezogait::analyze::compare::{Case, CompareArgs, compare};
//!
//! let table = compare(&CompareArgs::new(Case::MemsLeg))?;
//! for r in &table.rows {
//!     println!("{}: {:.1} µW, {:.1} µJ", r.controller, r.total_uw, r.energy_uj);
//! }
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! [`table`]: the plan, the runs and the table's files; [`row`]: one column; [`bars`]: its
//! bar chart; [`shard`]: the same runs in shards and their merge. Each uses only those below
//! it (`row` the lowest); this module picks whole or sharded.

pub mod bars;
pub mod row;
pub mod shard;
pub mod table;

use anyhow::Result;

use crate::say::{say, sayln};
use crate::staging::Staging;
pub use table::{Case, CompareArgs, ComparePlan, CompareReport, Row, compare, plan, run_items};

/// `piezogait compare`: the table printed, and written into `--out`.
pub fn command(a: &CompareArgs) -> Result<()> {
    if let Some(spec) = a.shard {
        return shard::command(a, spec);
    }
    // Staged before the runs, so an unwritable --out fails now, not after them.
    let staging = Staging::beside(&a.out)?;
    let stem = format!("compare-{}", plan(a)?.name);
    staging.refuse_foreign(&["md", "csv", "json", "svg", "png"].map(|e| format!("{stem}.{e}")))?;
    let report = compare(a)?;
    say(&report.markdown());
    report.write_staged(&staging)?;
    let dir = staging.commit()?;
    sayln!("wrote {}.{{md,csv,json,svg,png}}", dir.join(stem).display());
    Ok(())
}
