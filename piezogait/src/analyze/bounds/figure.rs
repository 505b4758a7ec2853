//! `bounds.png/.svg`: the nominal response with its ±|C|Δ(t) envelope above, the bounds
//! |C|Δ, |C|Δ_IC and |C|Δ_DT below.

use anyhow::Result;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::analyze::bounds::compute::Computed;
use crate::plot::parts::legend;
use crate::plot::{Area, FONT, Figure, pe, ticks};

/// The two panels of one computation.
pub struct BoundsFig<'a> {
    pub r: &'a Computed,
    /// Output unit of the preset.
    pub unit: &'a str,
    pub title: String,
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

const BLUE: RGBColor = RGBColor(0x1f, 0x77, 0xb4);
const ORANGE: RGBColor = RGBColor(0xff, 0x7f, 0x0e);
const VIOLET: RGBColor = RGBColor(0x94, 0x67, 0xbd);

/// A labelled line, its legend entry a short stroke of the same style.
fn line<DB: DrawingBackend>(
    ch: &mut Chart<'_, DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    style: ShapeStyle,
    label: &str,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    ch.draw_series(LineSeries::new(points, style))
        .map_err(pe)?
        .label(label)
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 14, y)], style));
    Ok(())
}

impl Figure for BoundsFig<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (top, bottom) = root.split_vertically(440);
        let t_ms: Vec<f64> = self.r.t.iter().map(|t| t * 1e3).collect();
        self.responses(&top, &t_ms)?;
        self.bounds(&bottom, &t_ms)
    }
}

impl BoundsFig<'_> {
    /// Upper panel: nominal responses, the envelope and the switching instants.
    fn responses<DB: DrawingBackend>(&self, area: &Area<DB>, t_ms: &[f64]) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let r = self.r;
        let x_max = *t_ms.last().unwrap_or(&1.0);
        let lo =
            r.y.iter()
                .zip(&r.cd)
                .map(|(y, c)| y - c)
                .fold(f64::INFINITY, f64::min);
        let hi =
            r.y.iter()
                .zip(&r.cd)
                .map(|(y, c)| y + c)
                .fold(f64::NEG_INFINITY, f64::max);
        let pad = 0.05 * (hi - lo).max(1e-9);
        let mut ch = ChartBuilder::on(area)
            .caption(&self.title, (FONT, 20))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, (lo - pad)..(hi + pad))
            .map_err(pe)?;
        let (fx, fy) = (ticks::linear(ch.x_range()), ticks::linear(ch.y_range()));
        ch.configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .light_line_style(WHITE)
            .x_desc("t (ms)")
            .y_desc(format!("output ({})", self.unit))
            .draw()
            .map_err(pe)?;
        let band: Vec<(f64, f64)> = t_ms
            .iter()
            .zip(r.y.iter().zip(&r.cd))
            .map(|(t, (y, c))| (*t, y + c))
            .chain(
                t_ms.iter()
                    .zip(r.y.iter().zip(&r.cd))
                    .rev()
                    .map(|(t, (y, c))| (*t, y - c)),
            )
            .collect();
        ch.draw_series(std::iter::once(Polygon::new(band, BLUE.mix(0.2).filled())))
            .map_err(pe)?
            .label("nominal ± |C|Δ(t)")
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 14, y + 5)], BLUE.mix(0.2).filled())
            });
        ch.draw_series(
            r.instants
                .iter()
                .map(|q| q * 1e3)
                .filter(|q| *q <= x_max)
                .map(|q| PathElement::new([(q, lo - pad), (q, hi + pad)], VIOLET.mix(0.5))),
        )
        .map_err(pe)?
        .label("switching instants, iteration k")
        .legend(move |(x, y)| PathElement::new([(x + 7, y - 6), (x + 7, y + 6)], VIOLET));
        let at = |v: &[f64]| {
            t_ms.iter()
                .copied()
                .zip(v.iter().copied())
                .collect::<Vec<_>>()
        };
        line(
            &mut ch,
            at(&r.y),
            BLUE.stroke_width(2),
            "nominal z(t), iteration k",
        )?;
        line(
            &mut ch,
            at(&r.y1),
            ORANGE.stroke_width(1),
            "nominal z(t), changed schedule k+1",
        )?;
        legend(&mut ch, SeriesLabelPosition::UpperLeft)
    }

    /// Lower panel: the bounds themselves.
    fn bounds<DB: DrawingBackend>(&self, area: &Area<DB>, t_ms: &[f64]) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let r = self.r;
        let x_max = *t_ms.last().unwrap_or(&1.0);
        let bmax =
            r.cd.iter()
                .chain(r.ic.iter().filter(|v| v.is_finite()))
                .chain(
                    r.rows
                        .iter()
                        .filter_map(|row| row["c_delta_dt"].as_f64())
                        .collect::<Vec<_>>()
                        .iter(),
                )
                .copied()
                .fold(1e-12, f64::max);
        let mut cb = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, 0.0..bmax * 1.08)
            .map_err(pe)?;
        let (fx, fy) = (ticks::linear(cb.x_range()), ticks::linear(cb.y_range()));
        cb.configure_mesh()
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .light_line_style(WHITE)
            .x_desc("t (ms)")
            .y_desc(format!("bound ({})", self.unit))
            .draw()
            .map_err(pe)?;
        let cd = t_ms.iter().copied().zip(r.cd.iter().copied());
        line(&mut cb, cd, BLUE.stroke_width(2), "|C|Δ(t) (3.25b)")?;
        let ic = t_ms
            .iter()
            .copied()
            .zip(r.ic.iter().copied())
            .filter(|(_, v)| v.is_finite());
        line(&mut cb, ic, ORANGE.stroke_width(2), "|C|Δ_IC(t) (3.27)")?;
        cb.draw_series(r.rows.iter().filter_map(|row| {
            let t = row["t_s"].as_f64()? * 1e3;
            let v = row["c_delta_dt"].as_f64()?;
            Some(Cross::new((t, v), 6, RED.stroke_width(2)))
        }))
        .map_err(pe)?
        .label("|C|Δ_DT at the samples (3.27)")
        .legend(|(x, y)| Cross::new((x + 7, y), 5, RED.stroke_width(2)));
        legend(&mut cb, SeriesLabelPosition::UpperLeft)
    }
}
