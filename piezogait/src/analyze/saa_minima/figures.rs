//! The two figures of `analyze saa-minima`: Figure 3.11's slice (nominal y_f over τ2, τ3 at
//! one τ1, possibly vanishing derivatives marked) and the outputs of the possible stationary
//! points against the free ranges.

use analysis::SaaMinima;
use analysis::saa_minima::{GridPoint, Interval};
use anyhow::Result;
use models::defaults::SAA_REPORTED_OPTIMUM_S;
use plotters::prelude::*;

use crate::plot::parts::{legend, ramp};
use crate::plot::{Area, FONT, Figure, pe, ticks};

/// τ1 of Figure 3.11's slice: the reported optimum's τ1, 0.5 ms.
pub const FIGURE_3_11_TAU1_S: f64 = SAA_REPORTED_OPTIMUM_S[0];

/// Figure 3.11-like: nominal y_f over (τ2, τ3) at one τ1.
pub struct Slice<'a> {
    pts: Vec<&'a GridPoint>,
    tau1_ms: f64,
    step_ms: f64,
    split: Option<Interval>,
}

impl<'a> Slice<'a> {
    /// The slice at the τ1 nearest [`FIGURE_3_11_TAU1_S`]; Q = 3 only.
    pub fn new(r: &'a SaaMinima) -> Option<Self> {
        if r.config.axes_s.len() != 3 {
            return None;
        }
        let ax = &r.config.axes_s[0];
        let i = (0..ax.len()).min_by(|&a, &b| {
            (ax[a] - FIGURE_3_11_TAU1_S)
                .abs()
                .total_cmp(&(ax[b] - FIGURE_3_11_TAU1_S).abs())
        })?;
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
                (FONT, 15),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((x0 - h)..(x1 + h), (y0 - h)..(y1 + h))
            .map_err(pe)?;
        let (fx, fy) = (ticks::linear(ch.x_range()), ticks::linear(ch.y_range()));
        ch.configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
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
        colour_bar(&bar, lo, hi)
    }
}

/// The colour bar beside the slice: the ramp over the nominal y_f range [lo, hi].
fn colour_bar<DB: DrawingBackend>(area: &Area<DB>, lo: f64, hi: f64) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let span = (hi - lo).max(1e-9);
    let mut cb = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(52)
        .margin_right(4)
        .y_label_area_size(75)
        .build_cartesian_2d(0.0..1.0, lo..hi.max(lo + 1e-9))
        .map_err(pe)?;
    let (fx, fy) = (ticks::linear(cb.x_range()), ticks::linear(cb.y_range()));
    cb.configure_mesh()
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_desc("nominal y_f (rad)")
        .label_style((FONT, 13))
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

/// The y_f ranges of the possible stationary points against τ1, with the free ranges.
pub struct Outputs<'a> {
    pub r: &'a SaaMinima,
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
                (FONT, 18),
            )
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x.clone(), (reach.lo - pad)..(reach.hi + pad))
            .map_err(pe)?;
        let (fx, fy) = (ticks::linear(ch.x_range()), ticks::linear(ch.y_range()));
        ch.configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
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
        legend(&mut ch, SeriesLabelPosition::UpperRight)
    }
}
