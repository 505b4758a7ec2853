//! The line chart most commands write (a robot run's plots, energy planning, convergence
//! rate): one coloured line or set of markers per series, linear or log y axis.

use anyhow::{Result, bail};
use plotters::prelude::*;

use crate::plot::parts::legend;
use crate::plot::{Area, Figure, pe};

/// One line: label, points, and whether to draw markers instead of a line.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub markers: bool,
}

impl Series {
    /// Points joined by a line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            markers: false,
        }
    }

    /// Points drawn as markers.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            markers: true,
            ..Self::line(label, points)
        }
    }
}

/// Axes, title and series of a line chart (960 × 560 px). Points that are not finite (or
/// not > 0 on a log axis) are left out.
pub struct LineChart {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    pub log_y: bool,
    pub series: Vec<Series>,
}

impl LineChart {
    /// A chart with a linear y axis.
    pub fn new(title: impl Into<String>, x_desc: &str, y_desc: &str, series: Vec<Series>) -> Self {
        Self {
            title: title.into(),
            x_desc: x_desc.to_owned(),
            y_desc: y_desc.to_owned(),
            log_y: false,
            series,
        }
    }

    /// The same chart with a log y axis.
    pub fn log_y(self) -> Self {
        Self {
            log_y: true,
            ..self
        }
    }

    fn plotted(&self, &(x, y): &(f64, f64)) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_y || y > 0.0)
    }

    fn bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| self.plotted(p));
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut any = false;
        for &(x, y) in pts {
            any = true;
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        if !any {
            return None;
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if self.log_y {
            (y0, y1) = (y0 / 2.0, y1 * 2.0);
        } else {
            let pad = (y1 - y0).abs().max(1e-12) * 0.08;
            (y0, y1) = (y0.min(0.0), y1 + pad);
        }
        Some((x0, x1, y0, y1))
    }
}

const COLORS: [RGBColor; 12] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x44, 0x44, 0x44),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
    RGBColor(0x00, 0x00, 0x80),
    RGBColor(0x80, 0x80, 0x00),
];

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        (960, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let Some((x0, x1, y0, y1)) = self.bounds() else {
            bail!("{}: nothing finite to plot", self.title);
        };
        let mut b = ChartBuilder::on(root);
        b.caption(&self.title, ("sans-serif", 20))
            .margin(18)
            .x_label_area_size(42)
            .y_label_area_size(80);
        // The two axis types give two chart types; the body is the same.
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(&self.x_desc)
                    .y_desc(&self.y_desc)
                    .draw()
                    .map_err(pe)?;
                for (i, s) in self.series.iter().enumerate() {
                    let color = COLORS[i % COLORS.len()];
                    let pts: Vec<(f64, f64)> = s
                        .points
                        .iter()
                        .copied()
                        .filter(|p| self.plotted(p))
                        .collect();
                    let drawn = if s.markers {
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                            .map_err(pe)?
                    } else {
                        chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                            .map_err(pe)?
                    };
                    drawn.label(s.label.clone()).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 4), (x + 14, y + 4)], color.filled())
                    });
                }
                legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
            }};
        }
        if self.log_y {
            body!(
                b.build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                    .map_err(pe)?
            );
        } else {
            body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(pe)?);
        }
        Ok(())
    }
}
