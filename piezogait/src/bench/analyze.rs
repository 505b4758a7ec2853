//! `piezogait bench analyze`: wall time of the macro-testbed HA region map (the analysis
//! behind `piezogait analyze ha-region`: (3.25b), (3.27), (3.28) at every grid point and shift,
//! then the closed set (3.29)) at our reading of Figure 3.6's resolution, and of drawing it.
//!
//! Figure 3.6's resolution: §3.3.3 scans 0 < τp < 8.3 ms, 8.3 < τs < 16.6 ms, 0 < τd < 8.3 ms
//! but gives no spacing, and the figure itself is not in the text. We read its lattice as about
//! 0.5 ms in each time: 17 interior points per Ts-long axis (0.49 ms apart) and 14 for τd, whose
//! range stops at the drive period 1/f_d = 6.67 ms (past it (3.20) is no on-off pattern, as in
//! `HaConfig`'s default): 17 × 17 × 14 = 4046 points, each with the default shifts ±0.5, ±1 of
//! δτ_max = 100/10/100 µs on the 100 µs grid.

use std::path::PathBuf;
use std::time::Instant;

use analysis::HaLaw;
use anyhow::{Result, bail};
use clap::Args;

use crate::analyze::args::say;
use crate::analyze::ha_region::{config, fig_3_6_grid, scan, write_map};
use crate::staging::Staging;

/// The flags of `piezogait bench analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeBenchArgs {
    /// Interior grid points NP,NS,ND (default 17,17,14: our reading of Figure 3.6).
    #[arg(value_name = "NP,NS,ND", long, value_delimiter = ',', value_parser = clap::value_parser!(u32).range(1..=64))]
    pub grid: Vec<u32>,
    /// Worker threads.
    #[arg(value_name = "N", long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub threads: u32,
    /// Where to write the JSON report.
    #[arg(value_name = "FILE", long, default_value = "out/bench-analyze.json")]
    pub out: PathBuf,
}

fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// `piezogait bench analyze`: the map analysed and drawn, timed, printed and written to
/// `--out`.
pub fn command(a: &AnalyzeBenchArgs) -> Result<()> {
    let grid = match a.grid.as_slice() {
        [] => fig_3_6_grid(),
        [p, s, d] => [*p as usize, *s as usize, *d as usize],
        g => bail!("--grid {g:?}: allowed three values NP,NS,ND, each 1..=64"),
    };
    let cfg = config(grid, a.threads as usize);
    let law = HaLaw::SECTION_3_3_4;
    let load_before = load_average();
    let (region, closed, analysis_s) = scan(&cfg, &law)?;
    let scratch = crate::staging::scratch_dir("bench-analyze");
    let t = Instant::now();
    {
        // Dropped uncommitted: the drawing is timed, then removed.
        let staged = Staging::beside(&scratch)?;
        write_map(&region, &closed, staged.dir())?;
    }
    let draw_s = t.elapsed().as_secs_f64();
    let n = region.points.len();
    say(&format!(
        "HA region map, macro-testbed, {}×{}×{} = {n} points (our reading of Figure 3.6), {} thread(s): \
analysis {analysis_s:.2} s ({:.1} ms per point), drawing {draw_s:.2} s; total {:.2} s; under a minute: {}\n",
        grid[0],
        grid[1],
        grid[2],
        cfg.threads,
        analysis_s * 1e3 / n.max(1) as f64,
        analysis_s + draw_s,
        if analysis_s + draw_s < 60.0 {
            "yes"
        } else {
            "no"
        }
    ));
    say(&format!(
        "  τ* {} points, closed set {} points; 1-minute load average before {} on {} cores\n",
        region.region_count,
        closed.count,
        load_before.map_or("unknown".to_owned(), |l| format!("{l:.2}")),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    ));
    let report = serde_json::json!({
        "grid": grid,
        "points": n,
        "threads": cfg.threads,
        "analysis_s": analysis_s,
        "draw_s": draw_s,
        "total_s": analysis_s + draw_s,
        "ms_per_point": analysis_s * 1e3 / n.max(1) as f64,
        "region_count": region.region_count,
        "closed_count": closed.count,
        "load_average_before": load_before,
        "load_average_after": load_average(),
        "cores": std::thread::available_parallelism().map_or(0, |n| n.get()),
    });
    crate::staging::write_file(&a.out, &serde_json::to_vec_pretty(&report)?)?;
    say(&format!("wrote {}\n", a.out.display()));
    Ok(())
}
