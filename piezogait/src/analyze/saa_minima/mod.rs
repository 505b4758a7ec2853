//! `piezogait analyze saa-minima`: the SAA local-minimum analysis of §3.4.2.2 on a grid of
//! switching times, the free output range and the initial box, and two plots.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use analysis::saa_minima::{GridPoint, Interval, axis};
use analysis::{
    DerivativeForm, GronwallForm, MinimaModel, SaaMinima, SaaMinimaConfig, analyze_saa_minima,
};
use anyhow::Result;
use clap::{Args, ValueEnum};
use plotters::prelude::*;

use crate::analyze::args::{Comparison, Level, f3, on_grid, positive_s, require, say, table};
use crate::plot::{Area, Figure, pe, ramp, write_both};
use crate::staging::Staged;

pub const LONG_ABOUT: &str = "The SAA local-minimum analysis of §3.4.2.2 for mems-leg.\n\n\
SAA minimises J = ½(y_f − r)² (3.41) over the switching times τ_1..τ_Q of (3.40). Since \
∂J/∂τ = (∂y_f/∂τ)ᵀ(y_f − r) (3.50), a minimum other than y_f = r can only sit where every \
∂y_f/∂τ_q vanishes. At every ordered grid point the range of each ∂y_f/∂τ_q over all plants \
within Table 3.2's bounds is computed from (3.53)/(3.57) with Appendix C's bounds (C.1)/(C.4); a \
point where every range contains 0 (or the sign flips to a grid neighbour) is a possible \
stationary point. The outputs no possible stationary point can produce form the free output \
range: targets r there have no local minimum to trap the descent. A box of initial switching \
times with no possible stationary point inside is then a safe start for the targets its level \
sets cross.";

pub const AFTER_HELP: &str = "Defaults: Q = 3 instants, t_f = 2 ms, each τ_q on 0.05 .. \
1.95 ms by 0.05 ms (9139 ordered points), a 10 µs grid, the printed forms (3.53) and (C.1)/(C.4). \
--gronwall kernel bounds the unknown parts with the transition kernel of (3.25b) instead; --form \
jump uses the jump identity of ∂y_f/∂τ_q, intersection both.\n\nPrints the counts of possible \
stationary and sign-certain points, the reachable and free output ranges, the largest box free \
of possible stationary points, the model's verdict on the dissertation's box, and a table next \
to the dissertation's figures (free y_f 0.12-0.43 rad; box τ1 0.1-0.8, τ2 1-1.4, τ3 1.6-1.8 ms \
reaching 0.12-0.42 rad; Figure 3.11's split below 0.15 and above 0.42 rad), marking lines more \
than 5% apart. Writes saa-minima.json (configuration, summary, comparison, every point's \
∂y_f/∂τ_q and y_f ranges), saa-minima-slice.png/.svg (Figure 3.11-like: nominal y_f over τ2, τ3 \
at the τ1 nearest 0.5 ms, cells where ∂y_f/∂τ2 and ∂y_f/∂τ3 may both vanish outlined, possible \
stationary points crossed; Q = 3 only) and saa-minima-outputs.png/.svg (the y_f range of every \
possible stationary point against τ1, with the model's and the dissertation's free ranges).\n\n\
Examples:\n  piezogait analyze saa-minima --preset mems-leg\n  piezogait analyze saa-minima \
--preset mems-leg --gronwall kernel --form jump\n  piezogait analyze saa-minima --preset mems-leg \
--tau-step 0.0001     # a coarser, faster grid";

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SaaPreset {
    /// (3.58) with Table 3.2's bounds, t_f = 2 ms (§3.4.3).
    MemsLeg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Gronwall {
    /// Appendix C's comparison systems (C.1)/(C.4).
    Printed,
    /// The transition-kernel form of (3.25b).
    Kernel,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Form {
    /// (3.53)/(3.57) as printed.
    Printed,
    /// The jump identity (u₋ − u₊) C Φ(t_f, τ_q)(B + f_u).
    Jump,
    /// Both enclosures intersected.
    Intersection,
}

#[derive(Debug, Args)]
pub struct SaaMinimaArgs {
    /// Joint preset.
    #[arg(long, value_enum)]
    preset: SaaPreset,
    /// Measurement time t_f (s).
    #[arg(value_name = "S", long, default_value_t = 2e-3, value_parser = positive_s)]
    t_f: f64,
    /// Grid step of the bounds (s); t_f and --tau-step must be multiples of it.
    #[arg(value_name = "S", long, default_value_t = 10e-6, value_parser = positive_s)]
    step: f64,
    /// Spacing of the switching-time axes (s); each runs from it to t_f minus it.
    #[arg(value_name = "S", long, default_value_t = 50e-6, value_parser = positive_s)]
    tau_step: f64,
    /// Number of switching instants Q.
    #[arg(value_name = "Q", long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=4))]
    instants: u32,
    /// Input level on [0, τ_1): off for (3.40).
    #[arg(long, value_enum, default_value = "off")]
    initial: Level,
    /// How the unknown parts are bounded.
    #[arg(long, value_enum, default_value = "printed")]
    gronwall: Gronwall,
    /// Which identity for ∂y_f/∂τ_q the signs come from.
    #[arg(long, value_enum, default_value = "printed")]
    form: Form,
    /// Worker threads.
    #[arg(value_name = "N", long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=64))]
    threads: u32,
    /// Output directory (default out/analyze-saa-minima).
    #[arg(value_name = "DIR", long)]
    out: Option<PathBuf>,
}

const MAX_POINTS: f64 = 100_000.0;

fn choose(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

fn plan(a: &SaaMinimaArgs) -> Result<SaaMinimaConfig> {
    require(
        a.t_f / a.step <= 20_000.0 && on_grid(a.t_f, a.step),
        "--t-f",
        a.t_f,
        "a multiple of --step, at most 20000 steps",
    )?;
    require(
        on_grid(a.tau_step, a.step) && 2.0 * a.tau_step < a.t_f,
        "--tau-step",
        a.tau_step,
        "a multiple of --step below t_f/2",
    )?;
    let ax = axis(a.tau_step, a.t_f - a.tau_step, a.tau_step);
    let q = a.instants as usize;
    require(
        ax.len() >= q,
        "--instants",
        q,
        &format!("at most the {} values of each τ axis", ax.len()),
    )?;
    let points = choose(ax.len(), q);
    require(
        points <= MAX_POINTS,
        "--tau-step/--instants",
        format!("{}/{q} ({points:.0} points)", a.tau_step),
        "at most 100000 ordered grid points",
    )?;
    Ok(SaaMinimaConfig {
        t_f_s: a.t_f,
        step_s: a.step,
        initial_on: a.initial == Level::On,
        axes_s: vec![ax; q],
        gronwall: match a.gronwall {
            Gronwall::Printed => GronwallForm::Printed,
            Gronwall::Kernel => GronwallForm::Kernel,
        },
        form: match a.form {
            Form::Printed => DerivativeForm::Printed,
            Form::Jump => DerivativeForm::Jump,
            Form::Intersection => DerivativeForm::Intersection,
        },
        threads: a.threads as usize,
    })
}

fn pair(i: Option<Interval>) -> Option<(f64, f64)> {
    i.map(|i| (i.lo, i.hi))
}

fn comparison(r: &SaaMinima) -> Vec<Comparison> {
    let s = &r.summary;
    let d = s.dissertation;
    let ms = |v: f64| format!("{:.2}", v * 1e3);
    let mut rows = vec![
        Comparison::interval(
            "free y_f range (rad)",
            pair(s.free_output_range),
            (d.free_output_rad.lo, d.free_output_rad.hi),
            f3,
        ),
        Comparison::interval(
            "Figure 3.11 split, τ1 = 0.5 ms (rad)",
            pair(s.figure_3_11_gap),
            (d.figure_3_11_split_rad.lo, d.figure_3_11_split_rad.hi),
            f3,
        ),
    ];
    if let Some(b) = &s.dissertation_box {
        rows.push(Comparison::interval(
            "targets of the dissertation's box (rad)",
            pair(b.targets),
            (d.box_targets_rad.lo, d.box_targets_rad.hi),
            f3,
        ));
        rows.push(Comparison::text(
            "possible stationary points in that box",
            format!("{} of {}", b.stationary_points, b.points),
            "none".to_owned(),
            b.stationary_points > 0,
        ));
    }
    let diss = [d.tau1_s, d.tau2_s, d.tau3_s];
    if let Some(b) = &s.initial_box {
        for (q, (m, dq)) in b.tau_ranges_s.iter().zip(diss).enumerate() {
            rows.push(Comparison::interval(
                &format!("initial box τ{} (ms), largest free box", q + 1),
                Some((m.lo, m.hi)),
                (dq.lo, dq.hi),
                ms,
            ));
        }
    }
    rows
}

pub fn run(a: &SaaMinimaArgs) -> Result<()> {
    let cfg = plan(a)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/analyze-saa-minima"));
    let mut staged = Staged::new(&out)?;
    let model = MinimaModel::from_preset(&models::joint::preset("mems-leg").expect("built-in"));
    let bar = crate::progress::bar(0, "grid points");
    let start = Instant::now();
    let r = analyze_saa_minima(&model, &cfg, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    let secs = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let rows = comparison(&r);
    say(&report(&r, a, secs, &rows));
    let doc = serde_json::json!({
        "preset": "mems-leg",
        "elapsed_s": secs,
        "config": r.config,
        "summary": r.summary,
        "comparison": rows,
        "points": r.points,
    });
    staged.write("saa-minima.json", &serde_json::to_vec(&doc)?)?;
    let mut files = vec!["saa-minima.json"];
    if let Some(fig) = Slice::new(&r) {
        write_both(&fig, &mut staged, "saa-minima-slice")?;
        files.extend(["saa-minima-slice.png", "saa-minima-slice.svg"]);
    }
    write_both(&Outputs { r: &r }, &mut staged, "saa-minima-outputs")?;
    files.extend(["saa-minima-outputs.png", "saa-minima-outputs.svg"]);
    let dir = staged.commit()?;
    say(&format!(
        "wrote {}/{{{}}}\n",
        dir.display(),
        files.join(",")
    ));
    Ok(())
}

fn name(v: impl ValueEnum) -> String {
    v.to_possible_value()
        .map_or(String::new(), |p| p.get_name().to_owned())
}

fn iv(i: Option<Interval>, scale: f64, unit: &str) -> String {
    i.map_or("none".to_owned(), |i| {
        format!("{:.3} – {:.3}{unit}", i.lo * scale, i.hi * scale)
    })
}

fn report(r: &SaaMinima, a: &SaaMinimaArgs, secs: f64, rows: &[Comparison]) -> String {
    let s = &r.summary;
    let c = &r.config;
    let ax = &c.axes_s[0];
    let mut o = String::new();
    let _ = writeln!(
        o,
        "SAA local minima (3.50)-(3.57), mems-leg: Q = {}, t_f {} ms, τ axes {:.2}–{:.2} ms by {:.2} ms \
({} ordered points), grid {} µs, Gronwall {}, derivative {}; {secs:.2} s on {} thread(s)",
        c.axes_s.len(),
        c.t_f_s * 1e3,
        ax[0] * 1e3,
        ax[ax.len() - 1] * 1e3,
        a.tau_step * 1e3,
        s.points,
        c.step_s * 1e6,
        name(a.gronwall),
        name(a.form),
        c.threads
    );
    let _ = writeln!(
        o,
        "  possible stationary points (every ∂y_f/∂τ_q may vanish): {}; sign-certain points: {}",
        s.stationary_points, s.certain_points
    );
    let _ = writeln!(
        o,
        "  reachable y_f: {}; free output gaps: {}",
        iv(s.reachable_output, 1.0, " rad"),
        s.free_output_gaps
            .iter()
            .map(|g| iv(Some(*g), 1.0, ""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let boxes = [
        (
            "largest box free of possible stationary points",
            &s.initial_box,
        ),
        ("largest sign-certain (monotone) box", &s.monotone_box),
    ];
    for (what, b) in boxes {
        match b {
            Some(b) => {
                let _ = writeln!(
                    o,
                    "  {what}: {} ({} points); targets {}",
                    b.tau_ranges_s
                        .iter()
                        .enumerate()
                        .map(|(q, t)| format!("τ{} {}", q + 1, iv(Some(*t), 1e3, " ms")))
                        .collect::<Vec<_>>()
                        .join(", "),
                    b.points,
                    iv(b.targets, 1.0, " rad")
                );
            }
            None => {
                let _ = writeln!(o, "  {what}: none");
            }
        }
    }
    if let Some(b) = &s.dissertation_box {
        let _ = writeln!(
            o,
            "  dissertation's box (τ1 0.1–0.8, τ2 1–1.4, τ3 1.6–1.8 ms): {} points, {} possible stationary, \
{} with an uncertain sign; targets {}",
            b.points,
            b.stationary_points,
            b.uncertain_sign_points,
            iv(b.targets, 1.0, " rad")
        );
    }
    for (what, p) in [
        (
            "dissertation's initial guess 0.7, 1.1, 1.7 ms",
            &s.at_initial_guess,
        ),
        ("reported optimum 0.5, 0.89, 1.27 ms", &s.at_optimum),
    ] {
        if let Some(p) = p {
            let _ = writeln!(
                o,
                "  at the {what}: nominal y_f {:.4} rad, every plant in {}",
                p.y_f_nominal,
                iv(Some(p.y_f), 1.0, " rad")
            );
        }
    }
    o += &table("Model vs dissertation (§3.4.2.2):", rows);
    o
}

/// Figure 3.11-like: nominal y_f over (τ2, τ3) at one τ1.
struct Slice<'a> {
    pts: Vec<&'a GridPoint>,
    tau1_ms: f64,
    step_ms: f64,
    split: Option<Interval>,
}

impl<'a> Slice<'a> {
    fn new(r: &'a SaaMinima) -> Option<Self> {
        if r.config.axes_s.len() != 3 {
            return None;
        }
        let ax = &r.config.axes_s[0];
        let i = (0..ax.len())
            .min_by(|&a, &b| (ax[a] - 0.5e-3).abs().total_cmp(&(ax[b] - 0.5e-3).abs()))?;
        let axis_ms: Vec<f64> = r.config.axes_s[1].iter().map(|t| t * 1e3).collect();
        Some(Self {
            pts: r.points.iter().filter(|p| p.index[0] == i).collect(),
            tau1_ms: ax[i] * 1e3,
            step_ms: if axis_ms.len() > 1 {
                axis_ms[1] - axis_ms[0]
            } else {
                0.05
            },
            split: r.summary.figure_3_11_gap,
        })
    }
}

impl Figure for Slice<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 760)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (main, bar) = root.split_horizontally(790);
        let (lo, hi) = self
            .pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (
                    a.min(p.sensitivity.y_f_nominal),
                    b.max(p.sensitivity.y_f_nominal),
                )
            });
        let span = (hi - lo).max(1e-9);
        let h = self.step_ms / 2.0;
        let span_of = |q: usize| {
            self.pts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    let t = p.sensitivity.tau_s[q] * 1e3;
                    (a.min(t), b.max(t))
                })
        };
        let ((x0, x1), (y0, y1)) = (span_of(1), span_of(2));
        let mut ch = ChartBuilder::on(&main)
            .caption(
                format!(
                    "mems-leg: nominal y_f (rad) at τ1 = {:.2} ms; red: ∂y_f/∂τ2, ∂y_f/∂τ3 may both vanish{}; ×: all three",
                    self.tau1_ms,
                    self.split.map_or(String::new(), |g| format!(
                        " (gap {:.3}–{:.3} rad)",
                        g.lo, g.hi
                    ))
                ),
                ("sans-serif", 15),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((x0 - h)..(x1 + h), (y0 - h)..(y1 + h))
            .map_err(pe)?;
        ch.configure_mesh()
            .disable_mesh()
            .x_desc("τ2 (ms)")
            .y_desc("τ3 (ms)")
            .draw()
            .map_err(pe)?;
        let cell = |p: &GridPoint| {
            let (x, y) = (p.sensitivity.tau_s[1] * 1e3, p.sensitivity.tau_s[2] * 1e3);
            [(x - h, y - h), (x + h, y + h)]
        };
        ch.draw_series(self.pts.iter().map(|p| {
            let v = (p.sensitivity.y_f_nominal - lo) / span;
            Rectangle::new(cell(p), ramp(v).filled())
        }))
        .map_err(pe)?;
        ch.draw_series(
            self.pts
                .iter()
                .filter(|p| p.possibly_zero[1] && p.possibly_zero[2])
                .map(|p| Rectangle::new(cell(p), RED.stroke_width(2))),
        )
        .map_err(pe)?;
        ch.draw_series(
            self.pts
                .iter()
                .filter(|p| p.possibly_stationary())
                .map(|p| {
                    let (x, y) = (p.sensitivity.tau_s[1] * 1e3, p.sensitivity.tau_s[2] * 1e3);
                    Cross::new((x, y), 4, BLACK.stroke_width(2))
                }),
        )
        .map_err(pe)?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(52)
            .margin_right(4)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..1.0, lo..hi.max(lo + 1e-9))
            .map_err(pe)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(8)
            .y_desc("nominal y_f (rad)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(pe)?;
        let n = 100;
        cb.draw_series((0..n).map(|k| {
            let a = lo + span * k as f64 / n as f64;
            let b = lo + span * (k + 1) as f64 / n as f64;
            Rectangle::new([(0.0, a), (1.0, b)], ramp(k as f64 / n as f64).filled())
        }))
        .map_err(pe)?;
        Ok(())
    }
}

/// The y_f ranges of the possible stationary points against τ1, with the free ranges.
struct Outputs<'a> {
    r: &'a SaaMinima,
}

impl Figure for Outputs<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let s = &self.r.summary;
        let ax = &self.r.config.axes_s[0];
        let reach = s.reachable_output.unwrap_or(Interval { lo: 0.0, hi: 1.0 });
        let pad = 0.05 * reach.width().max(1e-9);
        let x = (ax[0] * 1e3 - 0.05)..(ax[ax.len() - 1] * 1e3 + 0.05);
        let mut ch = ChartBuilder::on(root)
            .caption(
                format!(
                    "mems-leg: outputs of the {} possible stationary points vs the free ranges",
                    s.stationary_points
                ),
                ("sans-serif", 18),
            )
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x.clone(), (reach.lo - pad)..(reach.hi + pad))
            .map_err(pe)?;
        ch.configure_mesh()
            .light_line_style(WHITE)
            .x_desc("τ1 of the point (ms)")
            .y_desc("y_f (rad)")
            .draw()
            .map_err(pe)?;
        let green = RGBColor(0x2c, 0xa0, 0x2c);
        if let Some(f) = s.free_output_range {
            ch.draw_series(std::iter::once(Rectangle::new(
                [(x.start, f.lo), (x.end, f.hi)],
                green.mix(0.18).filled(),
            )))
            .map_err(pe)?
            .label(format!("model: free y_f {:.3}–{:.3} rad", f.lo, f.hi))
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 14, y + 5)], green.mix(0.3).filled())
            });
        }
        let d = s.dissertation.free_output_rad;
        for (k, v) in [d.lo, d.hi].into_iter().enumerate() {
            let series = ch
                .draw_series(LineSeries::new(
                    [(x.start, v), (x.end, v)],
                    BLACK.stroke_width(2),
                ))
                .map_err(pe)?;
            if k == 0 {
                series
                    .label(format!(
                        "dissertation: free y_f {:.2}–{:.2} rad",
                        d.lo, d.hi
                    ))
                    .legend(|(x, y)| {
                        PathElement::new([(x, y), (x + 14, y)], BLACK.stroke_width(2))
                    });
            }
        }
        let red = RGBColor(0xd6, 0x27, 0x28);
        let stat: Vec<&GridPoint> = self
            .r
            .points
            .iter()
            .filter(|p| p.possibly_stationary())
            .collect();
        // Points sharing τ1 are spread a little so their ranges stay apart.
        let dx = 0.3 * (ax.get(1).unwrap_or(&ax[0]) - ax[0]) * 1e3;
        ch.draw_series(stat.iter().enumerate().map(|(n, p)| {
            let t = p.sensitivity.tau_s[0] * 1e3 + dx * (((n % 7) as f64) / 6.0 - 0.5);
            PathElement::new(
                [(t, p.sensitivity.y_f.lo), (t, p.sensitivity.y_f.hi)],
                red.mix(0.6),
            )
        }))
        .map_err(pe)?
        .label("y_f range of a possible stationary point")
        .legend(move |(x, y)| PathElement::new([(x + 7, y - 6), (x + 7, y + 6)], red));
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(pe)?;
        Ok(())
    }
}
