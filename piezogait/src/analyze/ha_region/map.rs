//! `ha-region-map.png/.svg`, Figure 3.6-like: one (τs, τd) panel per τp, cells coloured by
//! the rows of (3.28) that hold there, the closed set (3.29) circled.

use analysis::HaClosedSet;
use analysis::ha_region::HaRegion;
use anyhow::Result;
use plotters::prelude::*;

use crate::plot::parts::{columns, pick, swatches};
use crate::plot::{Area, FONT, Figure, pe, ticks};

/// Figure 3.6-like map: one panel per τp, (τs, τd) cells coloured by the rows of (3.28).
pub struct RegionMap<'a> {
    pub region: &'a HaRegion,
    pub closed: &'a HaClosedSet,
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
            (FONT, 18),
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
                .caption(format!("τp = {:.2} ms", cfg.tau_p_s[ip] * 1e3), (FONT, 15))
                .margin(6)
                .x_label_area_size(28)
                .y_label_area_size(36)
                .build_cartesian_2d(x_range.clone(), y_range.clone())
                .map_err(pe)?;
            let (fx, fy) = (ticks::linear(ch.x_range()), ticks::linear(ch.y_range()));
            ch.configure_mesh()
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .disable_mesh()
                .x_labels(5)
                .y_labels(5)
                .x_desc("τs (ms)")
                .y_desc("τd (ms)")
                .label_style((FONT, 11))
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
