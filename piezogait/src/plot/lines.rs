//! The line chart most commands write (a robot run's plots, energy planning, convergence
//! rate): one coloured line or set of markers per series, linear or log y axis.

use anyhow::{Result, bail};
use plotters::prelude::*;

use crate::plot::{Area, FONT, Figure, pe};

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

/// Axes, title and series of a line chart (960 × 560 px, the legend in a column right of
/// the plot so that it never covers data). Points that are not finite (or not > 0 on a log
/// axis) are left out.
pub struct LineChart {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    pub log_y: bool,
    pub series: Vec<Series>,
    /// Dashed horizontal lines (label, y): targets, tolerances.
    pub hlines: Vec<(String, f64)>,
    /// Dashed vertical lines (label, x): switching instants, disturbances.
    pub vlines: Vec<(String, f64)>,
    /// One unit of x as long as one unit of y on screen (a path seen from above).
    pub equal_aspect: bool,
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
            hlines: Vec::new(),
            vlines: Vec::new(),
            equal_aspect: false,
        }
    }

    /// The same chart with dashed horizontal lines at `lines` (label, y).
    pub fn with_hlines(self, lines: Vec<(String, f64)>) -> Self {
        Self {
            hlines: lines,
            ..self
        }
    }

    /// The same chart with dashed vertical lines at `lines` (label, x).
    pub fn with_vlines(self, lines: Vec<(String, f64)>) -> Self {
        Self {
            vlines: lines,
            ..self
        }
    }

    /// The same chart drawn to scale: equal length per unit on both axes.
    pub fn to_scale(self) -> Self {
        Self {
            equal_aspect: true,
            ..self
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
        for &(_, y) in self.hlines.iter().filter(|(_, y)| y.is_finite()) {
            if !self.log_y || y > 0.0 {
                (y0, y1) = (y0.min(y), y1.max(y));
            }
        }
        for &(_, x) in self.vlines.iter().filter(|(_, x)| x.is_finite()) {
            (x0, x1) = (x0.min(x), x1.max(x));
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

/// Width of the legend column right of the plot (px).
const LEGEND_W: u32 = 230;
/// Colours of the dashed horizontal lines (target first, then tolerances) and vertical lines.
const HLINE_COLORS: [RGBColor; 3] = [
    RGBColor(0, 0, 0),
    RGBColor(0x80, 0x80, 0x80),
    RGBColor(0x80, 0x80, 0x80),
];
const VLINE_COLOR: RGBColor = RGBColor(0xb0, 0x40, 0x40);

impl LineChart {
    /// `bounds` widened on one axis so that a unit spans as many pixels on both.
    fn scaled(&self, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> (f64, f64, f64, f64) {
        if !self.equal_aspect || self.log_y {
            return (x0, x1, y0, y1);
        }
        // The plot area inside margins, label areas, caption and legend column.
        let (w, h) = self.size();
        let pw = f64::from(w - LEGEND_W) - 2.0 * 18.0 - 80.0;
        let ph = f64::from(h) - 2.0 * 18.0 - 42.0 - 30.0;
        let u = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        (
            cx - u * pw / 2.0,
            cx + u * pw / 2.0,
            cy - u * ph / 2.0,
            cy + u * ph / 2.0,
        )
    }

    /// The legend column: one swatch and label per series, then the dashed lines.
    fn legend_column<DB: DrawingBackend>(&self, area: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let mut y = 70;
        let mut item = |label: &str, color: RGBColor, dashed: bool| -> Result<()> {
            if label.is_empty() {
                return Ok(()); // a second line of an entry already listed
            }
            let style = color.stroke_width(2);
            if dashed {
                for k in 0..3 {
                    let x = 4 + 7 * k;
                    area.draw(&PathElement::new(vec![(x, y + 7), (x + 4, y + 7)], style))
                        .map_err(pe)?;
                }
            } else {
                area.draw(&Rectangle::new([(4, y + 3), (22, y + 11)], color.filled()))
                    .map_err(pe)?;
            }
            area.draw(&Text::new(label.to_owned(), (28, y), (FONT, 12)))
                .map_err(pe)?;
            y += 20;
            Ok(())
        };
        for (i, s) in self.series.iter().enumerate() {
            item(&s.label, COLORS[i % COLORS.len()], false)?;
        }
        for (i, (label, _)) in self.hlines.iter().enumerate() {
            item(label, HLINE_COLORS[i.min(HLINE_COLORS.len() - 1)], true)?;
        }
        if let Some((label, _)) = self.vlines.first() {
            item(label, VLINE_COLOR, true)?;
        }
        Ok(())
    }
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        (960, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let Some(bounds) = self.bounds() else {
            bail!("{}: nothing finite to plot", self.title);
        };
        let (x0, x1, y0, y1) = self.scaled(bounds);
        let (plot, side) = root.split_horizontally(self.size().0 - LEGEND_W);
        self.legend_column(&side)?;
        let mut b = ChartBuilder::on(&plot);
        b.caption(&self.title, (FONT, 18))
            .margin(18)
            .x_label_area_size(42)
            .y_label_area_size(80);
        // The two axis types give two chart types; the body is the same.
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .label_style((FONT, 13))
                    .axis_desc_style((FONT, 14))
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
                    if s.markers {
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                            .map_err(pe)?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                            .map_err(pe)?;
                    }
                }
                for (i, &(_, y)) in self.hlines.iter().enumerate() {
                    let color = HLINE_COLORS[i.min(HLINE_COLORS.len() - 1)];
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(x0, y), (x1, y)],
                            8,
                            6,
                            color.stroke_width(1),
                        ))
                        .map_err(pe)?;
                }
                for &(_, x) in &self.vlines {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(x, y0), (x, y1)],
                            6,
                            5,
                            VLINE_COLOR.stroke_width(1),
                        ))
                        .map_err(pe)?;
                }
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
