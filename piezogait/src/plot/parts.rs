//! Pieces the analyses' figures share: a colour ramp, a row of swatches, the layout of small
//! panels, and the boxed series legend.

use anyhow::Result;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

use crate::plot::{Area, FONT, pe};

/// The boxed series legend (white, 85 % opaque, black border) at `pos`.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(pos)
        .draw()
        .map_err(pe)
}

/// A perceptually ordered ramp (dark blue → teal → yellow) for v in [0, 1].
pub fn ramp(v: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS
        .windows(2)
        .position(|w| v <= w[1].0)
        .unwrap_or(STOPS.len() - 2);
    let ((a, ca), (b, cb)) = (STOPS[k], STOPS[k + 1]);
    let f = (v - a) / (b - a);
    let c = |i: usize| (ca[i] + f * (cb[i] - ca[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// A legend of filled swatches in one row of `area`, starting `y` pixels from its top.
pub fn swatches<DB: DrawingBackend>(
    area: &Area<DB>,
    y: i32,
    items: &[(String, RGBColor)],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut x = 10;
    for (label, color) in items {
        area.draw(&Rectangle::new([(x, y), (x + 16, y + 16)], color.filled()))
            .map_err(pe)?;
        area.draw(&Rectangle::new(
            [(x, y), (x + 16, y + 16)],
            BLACK.stroke_width(1),
        ))
        .map_err(pe)?;
        area.draw(&Text::new(label.clone(), (x + 22, y + 1), (FONT, 15)))
            .map_err(pe)?;
        x += 30 + 8 * label.chars().count() as i32;
    }
    Ok(())
}

/// Evenly spaced indices, at most `n` of `len` (all of them when `len <= n`).
pub fn pick(len: usize, n: usize) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    let mut v: Vec<usize> = (0..n)
        .map(|i| ((i as f64) * (len - 1) as f64 / (n - 1).max(1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// Columns of a grid of `n` small panels: about square, at most 5 wide.
pub fn columns(n: usize) -> usize {
    ((n as f64).sqrt().ceil() as usize)
        .clamp(1, 5)
        .max(n.min(3))
}
