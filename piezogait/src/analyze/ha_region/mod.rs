//! `piezogait analyze ha-region`: the HA convergence analysis of §3.3.2-3.3.3 on a grid of
//! (τp, τs, τd), the closed set (3.29) for a reference and gains, and the region map
//! ([`map`]).
//!
//! ```no_run
//! use piezogait::analyze::ha_region::{HaRegionArgs, analyze};
//!
//! let h = analyze(&HaRegionArgs { grid: vec![3], ..HaRegionArgs::new() })?;
//! println!("τ* holds at {} of {} points", h.region.region_count, h.region.points.len());
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod map;

use std::path::{Path, PathBuf};

use analysis::ha_region::{HaRegion, interior_points};
use analysis::{HaClosedSet, HaConfig, HaLaw, analyze_ha_with_progress, closed_set};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};

use crate::analyze::args::{finite, gain, positive_s, require};
use crate::analyze::comparison::{Comparison, f4, table};
use crate::analyze::ha_region::map::RegionMap;
use crate::analyze::report::{Report, print_and_write};
use crate::staging::Staging;

/// `--help` of `analyze ha-region`: the equations.
pub const LONG_ABOUT: &str = "The HA convergence analysis of §3.3.2-3.3.3 for macro-testbed.\n\n\
Under the input law (3.20) (on to τp, off to τs, then on for τd every 1/f_d) the controller \
measures y_p = y(t1), y_s = y(t2) and y_d = mean y(t3..t_N) and adapts τp, τs, τd (3.18). At \
every grid point (τp, τs, τd) the nominal outputs z and their bounds |C|Δ (3.25b) are computed; \
each time is then shifted by fractions of δτ_max, and (3.28) asks whether the nominal change of \
its output has the right sign and exceeds the bound |C|Δ_DT + |C|Δ_IC (3.27) on the error in \
that change, for every shift. Where all three rows hold, (3.21) holds: the region τ*. Over τ*, \
(3.30) gives the references r that some points surely undershoot and others surely overshoot, \
and (3.34) bounds the gains by δτ_max over the largest possible change of output. The closed set \
(3.29) keeps the points of τ* from which one adaptation step with reference --r and gains --gains \
cannot leave τ* (Figure 3.6's circle points).";

/// `--help` of `analyze ha-region`: grid, outputs, examples.
pub const AFTER_HELP: &str = "Grid: --grid NP,NS,ND interior points of 0 < τp < Ts, \
Ts < τs < 2 Ts and 0 < τd < 1/f_d (Ts = 8.3 ms, f_d = 150 Hz; τd stops at the drive period, past \
which (3.20) is no on-off pattern); one number sets all three. Default 6,6,5 (180 points, a few \
seconds). Our reading of Figure 3.6's resolution is 17,17,14 (about 0.5 ms spacing, 4046 points; \
`piezogait bench analyze` times it).\n\nPrints the counts of points where each row of (3.28) \
holds and of τ*, the closed set for --r and --gains, and a table of the model's (3.30) range and \
(3.34) bounds next to the dissertation's (0.16 < r < 0.65, γp < 0.011, γs < 0.0091, γd < \
0.0085·f_d), marking lines more than 5% apart. Writes ha-region.json (configuration, every \
point: z, |C|Δ, rows of (3.28), ratios, gain denominators; counts, r range, gain bounds, closed \
set, comparison) and ha-region-map.png/.svg: one panel per τp (at most 20, evenly picked), τs \
across, τd up, each cell coloured by the rows of (3.28) that hold there, closed-set points \
circled.\n\nExamples:\n  piezogait analyze ha-region --preset macro-testbed\n  piezogait \
analyze ha-region --preset macro-testbed --grid 17,17,14\n  piezogait analyze ha-region \
--preset macro-testbed --r 0.3 --gains 0.005,0.0007,0.003\n  piezogait analyze ha-region \
--preset macro-testbed --shift-fractions -1,1";

/// The HA analysis is parameterised for the macro-testbed's sampling (§3.3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum HaPreset {
    /// (3.31) with the bounds (3.33), Ts = 8.3 ms, f_d = 150 Hz, t_N = 50 ms.
    MacroTestbed,
}

/// The flags of `piezogait analyze ha-region`.
#[derive(Debug, Args)]
pub struct HaRegionArgs {
    /// Joint preset.
    #[arg(long, value_enum)]
    pub preset: HaPreset,
    /// Interior grid points per axis: N (all axes) or NP,NS,ND, each 1..=64.
    #[arg(value_name = "N|NP,NS,ND", long, value_delimiter = ',', value_parser = clap::value_parser!(u32).range(1..=64))]
    pub grid: Vec<u32>,
    /// δτ_max for τp,τs,τd (s). Default 0.0001,0.00001,0.0001 (§3.3.3).
    #[arg(value_name = "DP,DS,DD", long, value_delimiter = ',', value_parser = positive_s)]
    pub shift_max: Vec<f64>,
    /// Shifts tested, as fractions of δτ_max: non-zero, in [-1, 1]. Default -1,-0.5,0.5,1.
    #[arg(value_name = "F1,F2,..", long, value_delimiter = ',', value_parser = finite, allow_hyphen_values = true)]
    pub shift_fractions: Vec<f64>,
    /// Grid nodes of the bounds per sample period (grid step Ts/N).
    #[arg(value_name = "N", long, default_value_t = 83, value_parser = clap::value_parser!(u32).range(8..=400))]
    pub steps_per_sample: u32,
    /// Reference r of the closed-set test (3.29) (output units).
    #[arg(value_name = "R", long, default_value_t = 0.5, value_parser = finite, allow_hyphen_values = true)]
    pub r: f64,
    /// Gains γp,γs,γd/f_d of (3.18) for (3.29) (s per unit error). Default §3.3.4's
    /// 0.009,0.008,0.008.
    #[arg(value_name = "GP,GS,GD", long, value_delimiter = ',', value_parser = gain)]
    pub gains: Vec<f64>,
    /// Worker threads.
    #[arg(value_name = "N", long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub threads: u32,
    /// Output directory (default out/analyze-ha-region).
    #[arg(value_name = "DIR", long)]
    pub out: Option<PathBuf>,
}

/// Our reading of Figure 3.6's lattice: about 0.5 ms in each time (see `--help`).
pub fn fig_3_6_grid() -> [usize; 3] {
    [17, 17, 14]
}

/// The configuration of `analyze_ha` for a grid of interior points.
pub fn config(grid: [usize; 3], threads: usize) -> HaConfig {
    let d = HaConfig::default();
    let ts = d.sample_period_s;
    HaConfig {
        tau_p_s: interior_points(0.0, ts, grid[0]),
        tau_s_s: interior_points(ts, 2.0 * ts, grid[1]),
        tau_d_s: interior_points(0.0, 1.0 / d.drive_frequency_hz, grid[2]),
        threads,
        ..d
    }
}

/// The analysis configuration and the law of the closed-set test, from the flags (each
/// error names its flag).
pub fn plan(a: &HaRegionArgs) -> Result<(HaConfig, HaLaw)> {
    let grid = match a.grid.as_slice() {
        [] => [6, 6, 5],
        [n] => [*n as usize; 3],
        [p, s, d] => [*p as usize, *s as usize, *d as usize],
        _ => bail!(
            "--grid {}: allowed one number or three (NP,NS,ND), each 1..=64",
            a.grid
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(",")
        ),
    };
    let mut cfg = config(grid, a.threads as usize);
    cfg.steps_per_sample = a.steps_per_sample as usize;
    // The work is points × bound nodes × shifts: at most ten times Figure 3.6's at the
    // defaults (a few minutes on 2 cores), not the 64³ grid's half hour.
    let shifts = a.shift_fractions.len().max(4);
    let work = grid.iter().product::<usize>() * cfg.steps_per_sample * shifts;
    let max_work = 10 * fig_3_6_grid().iter().product::<usize>() * 83 * 4;
    require(
        work <= max_work,
        "--grid/--steps-per-sample/--shift-fractions",
        format!(
            "{}×{}×{} points × {} nodes × {shifts} shifts",
            grid[0], grid[1], grid[2], cfg.steps_per_sample
        ),
        &format!(
            "at most {max_work} point·node·shift units (ten times Figure 3.6's 17×17×14 at 83 nodes and 4 shifts)"
        ),
    )?;
    if !a.shift_max.is_empty() {
        require(
            a.shift_max.len() == 3 && a.shift_max.iter().all(|v| *v <= 1e-3),
            "--shift-max",
            list(&a.shift_max),
            "three values δτp,δτs,δτd in (0, 0.001] s",
        )?;
        cfg.shift_max_s = [a.shift_max[0], a.shift_max[1], a.shift_max[2]];
    }
    if !a.shift_fractions.is_empty() {
        require(
            a.shift_fractions
                .iter()
                .all(|f| *f != 0.0 && f.abs() <= 1.0)
                && a.shift_fractions.len() <= 16,
            "--shift-fractions",
            list(&a.shift_fractions),
            "1 to 16 non-zero values in [-1, 1]",
        )?;
        cfg.shift_fractions = a.shift_fractions.clone();
    }
    let law = match a.gains.as_slice() {
        [] => HaLaw {
            r: a.r,
            ..HaLaw::SECTION_3_3_4
        },
        [p, s, d] => HaLaw {
            r: a.r,
            gamma_p: *p,
            gamma_s: *s,
            gamma_d_over_fd: *d,
        },
        g => bail!(
            "--gains {}: allowed three values γp,γs,γd/f_d >= 0",
            list(g)
        ),
    };
    Ok((cfg, law))
}

fn list(v: &[f64]) -> String {
    v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
}

/// Runs the analysis with a progress bar; returns the region, the closed set and the seconds.
impl HaRegionArgs {
    /// The command line's defaults (see `--help`).
    pub fn new() -> Self {
        Self {
            preset: HaPreset::MacroTestbed,
            grid: Vec::new(),
            shift_max: Vec::new(),
            shift_fractions: Vec::new(),
            steps_per_sample: 83,
            r: 0.5,
            gains: Vec::new(),
            threads: 2,
            out: None,
        }
    }
}

impl Default for HaRegionArgs {
    fn default() -> Self {
        Self::new()
    }
}

/// One analysis: the region, the closed set, the wall time and the comparison table.
#[derive(Debug, Clone)]
pub struct HaRegionReport {
    pub region: HaRegion,
    pub closed: HaClosedSet,
    pub elapsed_s: f64,
    pub comparison: Vec<Comparison>,
}

/// Checks the flags and runs the analysis (a progress bar on a terminal).
pub fn analyze(a: &HaRegionArgs) -> Result<HaRegionReport> {
    let (cfg, law) = plan(a)?;
    report(&cfg, &law)
}

fn report(cfg: &HaConfig, law: &HaLaw) -> Result<HaRegionReport> {
    let (region, closed, elapsed_s) = scan(cfg, law)?;
    let comparison = comparison(&region);
    Ok(HaRegionReport {
        region,
        closed,
        elapsed_s,
        comparison,
    })
}

/// `piezogait analyze ha-region`: the report printed, `ha-region.json` and the map written.
pub fn command(a: &HaRegionArgs) -> Result<()> {
    let (cfg, law) = plan(a)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/analyze-ha-region"));
    print_and_write(&out, || report(&cfg, &law)).map(drop)
}

impl HaRegionReport {
    /// `ha-region.json`: the region with the closed set and the comparison.
    pub fn json(&self) -> Result<serde_json::Value> {
        let mut doc = serde_json::to_value(&self.region)?;
        doc["preset"] = "macro-testbed".into();
        doc["elapsed_s"] = self.elapsed_s.into();
        doc["closed_set"] = serde_json::to_value(&self.closed)?;
        doc["comparison"] = serde_json::to_value(&self.comparison)?;
        Ok(doc)
    }
}

impl Report for HaRegionReport {
    fn text(&self) -> String {
        text(&self.region, &self.closed, self.elapsed_s, &self.comparison)
    }

    /// `ha-region.json` and `ha-region-map.{png,svg}`.
    fn write(&self, staging: &Staging) -> Result<Vec<&'static str>> {
        staging.write("ha-region.json", &serde_json::to_vec_pretty(&self.json()?)?)?;
        write_map(&self.region, &self.closed, staging.dir())?;
        Ok(vec![
            "ha-region.json",
            "ha-region-map.png",
            "ha-region-map.svg",
        ])
    }
}

/// Runs the analysis and the closed-set test under a progress bar; returns the region, the
/// closed set and the seconds both took.
pub fn scan(cfg: &HaConfig, law: &HaLaw) -> Result<(HaRegion, HaClosedSet, f64)> {
    let preset = models::joint::preset("macro-testbed").expect("built-in preset");
    let (r, secs) = crate::progress::grid(|progress| -> Result<_> {
        let region = analyze_ha_with_progress(&preset, cfg, progress)?;
        let closed = closed_set(&region, law)?;
        Ok((region, closed))
    });
    let (region, closed) = r?;
    Ok((region, closed, secs))
}

fn comparison(r: &HaRegion) -> Vec<Comparison> {
    let d = r.dissertation;
    vec![
        Comparison::interval("r range (3.30)", r.r_bounds, d.r_range, f4),
        Comparison::number("γp bound (3.34)", r.gains.map(|g| g.gamma_p), d.gamma_p, f4),
        Comparison::number("γs bound (3.34)", r.gains.map(|g| g.gamma_s), d.gamma_s, f4),
        Comparison::number(
            "γd/f_d bound (3.34)",
            r.gains.map(|g| g.gamma_d_over_fd),
            d.gamma_d_over_fd,
            f4,
        ),
    ]
}

/// `ha-region-map.png/.svg` into `dir`.
pub fn write_map(region: &HaRegion, closed: &HaClosedSet, dir: &Path) -> Result<()> {
    crate::plot::write(&RegionMap { region, closed }, dir, "ha-region-map")
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn text(r: &HaRegion, c: &HaClosedSet, secs: f64, rows: &[Comparison]) -> String {
    let cfg = &r.config;
    let us = |v: f64| format!("{:.0}", v * 1e6);
    let mut s = format!(
        "HA region (3.21)/(3.28), macro-testbed: {} τp × {} τs × {} τd = {} points, δτ_max {}/{}/{} µs, \
shifts {:?} of δτ_max; {secs:.2} s on {} thread(s)\n",
        cfg.tau_p_s.len(),
        cfg.tau_s_s.len(),
        cfg.tau_d_s.len(),
        r.points.len(),
        us(cfg.shift_max_s[0]),
        us(cfg.shift_max_s[1]),
        us(cfg.shift_max_s[2]),
        cfg.shift_fractions,
        cfg.threads,
    );
    s += &format!(
        "  (3.28) rows hold at: p {}, s {}, d {} points; τ* (all three rows): {} points; invalid {}\n",
        r.row_counts[0],
        r.row_counts[1],
        r.row_counts[2],
        r.region_count,
        r.points.iter().filter(|p| !p.valid).count(),
    );
    let l = c.law;
    s += &format!(
        "  closed set (3.29), r = {}, γp {}, γs {}, γd/f_d {}: {} points ({} passes); r inside the (3.30) range: {}; \
closed set brackets r: {}; gains below (3.34): γp {}, γs {}, γd/f_d {}\n",
        l.r,
        l.gamma_p,
        l.gamma_s,
        l.gamma_d_over_fd,
        c.count,
        c.passes,
        yes(c.r_in_range),
        yes(c.brackets_r),
        yes(c.gains_within_bounds[0]),
        yes(c.gains_within_bounds[1]),
        yes(c.gains_within_bounds[2]),
    );
    s += &table(
        "Model vs dissertation (§3.3.3, its own grid, δτ_max 100/10/100 µs):",
        rows,
    );
    s
}
