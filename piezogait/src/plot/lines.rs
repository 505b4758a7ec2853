//! The line chart most commands write (a robot run's plots, energy planning, convergence
//! rate): one coloured line or set of markers per series, linear or log y axis (whole
//! decades, every one labelled: [`ticks`]).

use anyhow::{Result, bail};
use plotters::coord::CoordTranslate;
use plotters::prelude::*;

use crate::plot::style::{self, DASHES, Dash, Entry, MARKERS, Marker};
use crate::plot::{Area, FONT, Figure, pe, ticks};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Points joined by a line.
    Line,
    /// Points as markers.
    Markers,
    /// Markers on the top edge of the plot at the points' x (their y is ignored): settings
    /// whose value is off the scale or absent ("never converges"), said so in the label.
    AtTop,
}

/// One line: label, points, and how they are drawn.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    /// Drawn in the colour of series `k` (a companion of that series) instead of its own.
    pub color_of: Option<usize>,
}

impl Series {
    /// Points joined by a line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            mark: Mark::Line,
            color_of: None,
        }
    }

    /// Points drawn as markers.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            mark: Mark::Markers,
            ..Self::line(label, points)
        }
    }

    /// Markers on the plot's top edge at `xs`.
    pub fn at_top(label: impl Into<String>, xs: Vec<f64>) -> Self {
        Self {
            mark: Mark::AtTop,
            ..Self::line(label, xs.into_iter().map(|x| (x, f64::NAN)).collect())
        }
    }

    /// The same series in the colour of series `k`.
    pub fn colored_as(self, k: usize) -> Self {
        Self {
            color_of: Some(k),
            ..self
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
    /// Every line its own dash pattern and staggered markers, so that lines lying on top of
    /// each other all stay visible (issue 17: two of four energy-evolution lines were hidden).
    pub distinct: bool,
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
            distinct: false,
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

    /// The same chart with a dash pattern and markers per line ([`LineChart::distinct`]).
    pub fn distinct(self) -> Self {
        Self {
            distinct: true,
            ..self
        }
    }

    fn plotted(&self, &(x, y): &(f64, f64)) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_y || y > 0.0)
    }

    /// The points of `s` that are drawn where they are (markers at the top keep only x).
    pub fn drawn(&self, s: &Series) -> Vec<(f64, f64)> {
        let keep = |p: &(f64, f64)| match s.mark {
            Mark::AtTop => p.0.is_finite(),
            _ => self.plotted(p),
        };
        s.points.iter().copied().filter(keep).collect()
    }

    /// The axes' ranges: the drawn points, the lines, and on a log axis whole decades.
    pub fn bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut any = false;
        for s in &self.series {
            for (x, y) in self.drawn(s) {
                (x0, x1) = (x0.min(x), x1.max(x));
                if s.mark != Mark::AtTop {
                    any = true;
                    (y0, y1) = (y0.min(y), y1.max(y));
                }
            }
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
        if self.series.iter().any(|s| s.mark != Mark::Line) {
            // A marker on the first or last x would be cut in half by the axis.
            let pad = 0.03 * (x1 - x0);
            (x0, x1) = (x0 - pad, x1 + pad);
        }
        if self.log_y {
            (y0, y1) = ticks::decade_span(y0, y1);
        } else {
            let pad = (y1 - y0).abs().max(1e-12) * 0.08;
            (y0, y1) = (y0.min(0.0), y1 + pad);
        }
        Some((x0, x1, y0, y1))
    }

    /// Series `i`'s colour, dash pattern and marker (markers only when drawn as markers or
    /// when the chart is [`distinct`](LineChart::distinct)).
    pub fn style(&self, i: usize) -> (RGBColor, Dash, Option<Marker>) {
        let s = &self.series[i];
        let color = COLORS[s.color_of.unwrap_or(i) % COLORS.len()];
        match s.mark {
            Mark::Line if self.distinct => (
                color,
                DASHES[i % DASHES.len()],
                Some(MARKERS[i % MARKERS.len()]),
            ),
            Mark::Line => (color, Dash::Solid, None),
            Mark::Markers => (color, Dash::Solid, Some(Marker::Circle)),
            Mark::AtTop => (color, Dash::Solid, Some(Marker::Triangle)),
        }
    }

    /// Indices of the points of line `i` (of `len`) that carry its markers on a distinct
    /// chart: about eight per line, each line's shifted by a fraction of the spacing so that
    /// coincident lines' markers sit side by side.
    pub fn marker_points(&self, i: usize, len: usize) -> Vec<usize> {
        let step = (len / 8).max(1);
        let phase = i * step / self.series.len().max(1);
        (phase.min(len.saturating_sub(1))..len)
            .step_by(step)
            .collect()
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
pub const LEGEND_W: u32 = 250;
/// Height of the title band across the whole figure (px).
const TITLE_H: u32 = 34;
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
        // The plot area inside title band, margins, label areas and legend column.
        let (w, h) = self.size();
        let pw = f64::from(w - LEGEND_W) - 2.0 * 18.0 - 80.0;
        let ph = f64::from(h - TITLE_H) - 2.0 * 18.0 - 42.0;
        let u = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        (
            cx - u * pw / 2.0,
            cx + u * pw / 2.0,
            cy - u * ph / 2.0,
            cy + u * ph / 2.0,
        )
    }

    /// The legend: one entry per series, then the dashed lines.
    fn entries(&self) -> Vec<Entry> {
        // A series with nothing drawn (no setting "never converges") gets no entry.
        let mut v: Vec<Entry> = (0..self.series.len())
            .filter(|&i| !self.drawn(&self.series[i]).is_empty())
            .map(|i| {
                let (color, dash, marker) = self.style(i);
                Entry {
                    label: self.series[i].label.clone(),
                    color,
                    dash,
                    marker,
                    line: self.series[i].mark == Mark::Line,
                }
            })
            .collect();
        let dashed = |label: &str, color| Entry {
            label: label.to_owned(),
            color,
            dash: Dash::Dashed(4, 3),
            marker: None,
            line: true,
        };
        for (i, (label, _)) in self.hlines.iter().enumerate() {
            v.push(dashed(label, HLINE_COLORS[i.min(HLINE_COLORS.len() - 1)]));
        }
        if let Some((label, _)) = self.vlines.first() {
            v.push(dashed(label, VLINE_COLOR));
        }
        v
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
        // The title across the whole width: a long one centred over the plot alone ran off
        // the figure's left edge.
        let (title, rest) = root.split_vertically(TITLE_H);
        title.titled(&self.title, (FONT, 18)).map_err(pe)?;
        let (plot, side) = rest.split_horizontally(self.size().0 - LEGEND_W);
        style::legend_column(&side, &self.entries())?;
        let mut b = ChartBuilder::on(&plot);
        b.margin(18).x_label_area_size(42).y_label_area_size(80);
        if self.log_y {
            let major = ticks::log_ticks(y0, y1);
            let y = (y0..y1)
                .log_scale()
                .with_key_points(major)
                .with_light_points(ticks::log_minor(y0, y1));
            let mut chart = b.build_cartesian_2d(x0..x1, y).map_err(pe)?;
            let fx = ticks::linear(chart.x_range());
            chart
                .configure_mesh()
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .x_desc(&self.x_desc)
                .y_desc(&self.y_desc)
                .x_label_formatter(&fx)
                .y_label_formatter(&|v| ticks::label(*v))
                .draw()
                .map_err(pe)?;
            self.data(&mut chart, (x0, x1, y0, y1))
        } else {
            let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(pe)?;
            let (fx, fy) = (
                ticks::linear(chart.x_range()),
                ticks::linear(chart.y_range()),
            );
            chart
                .configure_mesh()
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .x_desc(&self.x_desc)
                .y_desc(&self.y_desc)
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .draw()
                .map_err(pe)?;
            self.data(&mut chart, (x0, x1, y0, y1))
        }
    }
}

impl LineChart {
    /// The series and the dashed lines, on either axis type.
    fn data<'a, DB, CT>(
        &self,
        chart: &mut ChartContext<'a, DB, CT>,
        (x0, x1, y0, y1): (f64, f64, f64, f64),
    ) -> Result<()>
    where
        DB: DrawingBackend + 'a,
        DB::ErrorType: 'static,
        CT: CoordTranslate<From = (f64, f64)>,
    {
        for (i, s) in self.series.iter().enumerate() {
            let (color, dash, marker) = self.style(i);
            let pts = self.drawn(s);
            let marked: Vec<(f64, f64)> = match s.mark {
                Mark::Line => {
                    let style = color.stroke_width(2);
                    match dash {
                        Dash::Solid => chart
                            .draw_series(LineSeries::new(pts.clone(), style))
                            .map(|_| ()),
                        Dash::Dashed(d, g) => chart
                            .draw_series(DashedLineSeries::new(pts.clone(), d, g, style))
                            .map(|_| ()),
                    }
                    .map_err(pe)?;
                    let idx = if marker.is_some() {
                        self.marker_points(i, pts.len())
                    } else {
                        Vec::new()
                    };
                    idx.into_iter().map(|k| pts[k]).collect()
                }
                Mark::Markers => pts,
                Mark::AtTop => pts.into_iter().map(|(x, _)| (x, y1)).collect(),
            };
            if let Some(m) = marker {
                // Markers at the top sit just inside the plot, pointing up (off the scale),
                // each such series in its own row so that one never hides another.
                let row = self.series[..i]
                    .iter()
                    .filter(|s| s.mark == Mark::AtTop)
                    .count() as i32;
                let off = if s.mark == Mark::AtTop {
                    (0, 8 + 14 * row)
                } else {
                    (0, 0)
                };
                style::with_marker!(m, off, color, |make| chart
                    .draw_series(marked.iter().map(|&p| EmptyElement::at(p) + make())))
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
        Ok(())
    }
}
