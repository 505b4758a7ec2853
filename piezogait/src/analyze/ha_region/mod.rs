//! `piezogait analyze ha-region`: the HA convergence analysis of §3.3.2-3.3.3 on a grid of
//! (τp, τs, τd), the closed set (3.29) for a reference and gains, and the region map.

use std::path::PathBuf;
use std::time::Instant;

use analysis::ha_region::{HaRegion, interior_points};
use analysis::{HaClosedSet, HaConfig, HaLaw, analyze_ha_with_progress, closed_set};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use plotters::prelude::*;

use crate::analyze::args::{Comparison, f4, finite, gain, positive_s, require, say, table};
use crate::plot::{Area, Figure, columns, pe, pick, swatches, write_both};
use crate::staging::Staged;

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

fn plan(a: &HaRegionArgs) -> Result<(HaConfig, HaLaw)> {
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
pub fn analyze(cfg: &HaConfig, law: &HaLaw) -> Result<(HaRegion, HaClosedSet, f64)> {
    let preset = models::joint::preset("macro-testbed").expect("built-in preset");
    let bar = crate::progress::bar(0, "grid points");
    let start = Instant::now();
    let region = analyze_ha_with_progress(&preset, cfg, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    let closed = closed_set(&region, law)?;
    let secs = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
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

pub fn run(a: &HaRegionArgs) -> Result<()> {
    let (cfg, law) = plan(a)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/analyze-ha-region"));
    let mut staged = Staged::new(&out)?;
    let (region, closed, secs) = analyze(&cfg, &law)?;
    let rows = comparison(&region);
    say(&report(&region, &closed, secs, &rows));
    let mut doc = serde_json::to_value(&region)?;
    doc["preset"] = "macro-testbed".into();
    doc["elapsed_s"] = secs.into();
    doc["closed_set"] = serde_json::to_value(&closed)?;
    doc["comparison"] = serde_json::to_value(&rows)?;
    staged.write("ha-region.json", &serde_json::to_vec_pretty(&doc)?)?;
    write_map(&region, &closed, &mut staged)?;
    let dir = staged.commit()?;
    say(&format!(
        "wrote {}/{{ha-region.json,ha-region-map.png,ha-region-map.svg}}\n",
        dir.display()
    ));
    Ok(())
}

/// ha-region-map.png/.svg into `staged`.
pub fn write_map(region: &HaRegion, closed: &HaClosedSet, staged: &mut Staged) -> Result<()> {
    write_both(&RegionMap { region, closed }, staged, "ha-region-map")
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn report(r: &HaRegion, c: &HaClosedSet, secs: f64, rows: &[Comparison]) -> String {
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

/// Figure 3.6-like map: one panel per τp, (τs, τd) cells coloured by the rows of (3.28).
struct RegionMap<'a> {
    region: &'a HaRegion,
    closed: &'a HaClosedSet,
}

/// Category of a point, its colour and legend text.
const CATEGORIES: [(&str, RGBColor); 6] = [
    ("τ*: all rows of (3.28)", RGBColor(0x08, 0x30, 0x6b)),
    ("rows p, s", RGBColor(0x6b, 0xae, 0xd6)),
    ("rows p, d", RGBColor(0xfd, 0xae, 0x6b)),
    ("row p only", RGBColor(0xd9, 0xd9, 0xd9)),
    ("other / none", RGBColor(0xf7, 0xf7, 0xf7)),
    ("invalid schedule", RGBColor(0xf4, 0xcc, 0xcc)),
];

fn category(p: &analysis::HaPoint) -> usize {
    if !p.valid {
        return 5;
    }
    match p.rows_ok {
        [true, true, true] => 0,
        [true, true, false] => 1,
        [true, false, true] => 2,
        [true, false, false] => 3,
        _ => 4,
    }
}

/// Cell edges around each axis value: midpoints, half a spacing past the ends (ms).
fn edges(axis: &[f64]) -> Vec<(f64, f64)> {
    let ms: Vec<f64> = axis.iter().map(|t| t * 1e3).collect();
    let n = ms.len();
    (0..n)
        .map(|i| {
            let lo = if i > 0 {
                (ms[i - 1] + ms[i]) / 2.0
            } else if n > 1 {
                ms[0] - (ms[1] - ms[0]) / 2.0
            } else {
                ms[0] - 0.5
            };
            let hi = if i + 1 < n {
                (ms[i] + ms[i + 1]) / 2.0
            } else if n > 1 {
                ms[n - 1] + (ms[n - 1] - ms[n - 2]) / 2.0
            } else {
                ms[0] + 0.5
            };
            (lo, hi)
        })
        .collect()
}

impl Figure for RegionMap<'_> {
    fn size(&self) -> (u32, u32) {
        let n = pick(self.region.config.tau_p_s.len(), 20).len();
        let cols = columns(n) as u32;
        let rows = (n as u32).div_ceil(cols).max(1);
        (280 * cols + 20, 260 * rows + 90)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let cfg = &self.region.config;
        let (head, body) = root.split_vertically(80);
        head.draw(&Text::new(
            format!(
                "macro-testbed: where (3.28) holds over (τp, τs, τd); circles: closed set (3.29), r = {}",
                self.closed.law.r
            ),
            (10, 10),
            ("sans-serif", 18),
        ))
        .map_err(pe)?;
        let legend: Vec<(String, RGBColor)> = CATEGORIES
            .iter()
            .map(|(l, c)| (l.to_string(), *c))
            .collect();
        swatches(&head, 44, &legend)?;
        let slices = pick(cfg.tau_p_s.len(), 20);
        let cols = columns(slices.len());
        let rows = slices.len().div_ceil(cols).max(1);
        let panels = body.split_evenly((rows, cols));
        let (es, ed) = (edges(&cfg.tau_s_s), edges(&cfg.tau_d_s));
        let x_range = es.first().map_or(0.0, |e| e.0)..es.last().map_or(1.0, |e| e.1);
        let y_range = ed.first().map_or(0.0, |e| e.0)..ed.last().map_or(1.0, |e| e.1);
        let (ns, nd) = (cfg.tau_s_s.len(), cfg.tau_d_s.len());
        for (panel, &ip) in panels.iter().zip(&slices) {
            let mut ch = ChartBuilder::on(panel)
                .caption(
                    format!("τp = {:.2} ms", cfg.tau_p_s[ip] * 1e3),
                    ("sans-serif", 15),
                )
                .margin(6)
                .x_label_area_size(28)
                .y_label_area_size(36)
                .build_cartesian_2d(x_range.clone(), y_range.clone())
                .map_err(pe)?;
            ch.configure_mesh()
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .x_desc("τs (ms)")
                .y_desc("τd (ms)")
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(pe)?;
            let base = ip * ns * nd;
            let (es, ed) = (&es, &ed);
            ch.draw_series((0..ns).flat_map(|j| {
                (0..nd).map(move |k| {
                    let p = &self.region.points[base + j * nd + k];
                    Rectangle::new(
                        [(es[j].0, ed[k].0), (es[j].1, ed[k].1)],
                        CATEGORIES[category(p)].1.filled(),
                    )
                })
            }))
            .map_err(pe)?;
            ch.draw_series((0..ns).flat_map(|j| {
                (0..nd).filter_map(move |k| {
                    let n = base + j * nd + k;
                    self.closed.members[n].then(|| {
                        let p = &self.region.points[n];
                        Circle::new((p.tau_s[1] * 1e3, p.tau_s[2] * 1e3), 4, RED.stroke_width(2))
                    })
                })
            }))
            .map_err(pe)?;
        }
        Ok(())
    }
}
