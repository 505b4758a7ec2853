//! The bar chart of `piezogait compare`: average power per component and energy through the
//! last motion, ours (solid) beside the dissertation's Table 5.1 / 5.2 (light, hatched), on
//! log axes with every decade labelled; the legend in a band above the panels, never over a
//! bar (issue 17).

use anyhow::{Result, bail};
use plotters::prelude::*;

use crate::analyze::compare::row::Row;
use crate::plot::{Area, FONT, Figure, pe, ticks};

/// One column of the dissertation's table: µW per component, µJ through the last motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Published {
    pub sensing_uw: f64,
    pub driving_uw: f64,
    pub actuator_uw: f64,
    pub total_uw: f64,
    pub energy_uj: f64,
}

const fn published(s: f64, d: f64, a: f64, t: f64, e: f64) -> Published {
    Published {
        sensing_uw: s,
        driving_uw: d,
        actuator_uw: a,
        total_uw: t,
        energy_uj: e,
    }
}

/// The dissertation's column for `controller` (`lqg`, `pwm`, `ha`, `saa`) of Table `table`
/// (`5.1`, `5.2`), as printed: Table 5.1 (§5.2.3, system (3.31), energy through the 20th
/// iteration in µJ) and Table 5.2 (§5.3.2, system (3.58), energy through the 100th motion
/// printed in mJ: 4.3, 2.8, 2.3). Its sensing row is the circuit's power while on (2.31).
pub fn dissertation(table: &str, controller: &str) -> Option<Published> {
    Some(match (table, controller) {
        ("5.1", "lqg") => published(2400.0, 400.0, 6.9, 2807.0, 1100.0),
        ("5.1", "pwm") => published(2400.0, 375.0, 500.0, 3275.0, 2000.0),
        ("5.1", "ha") => published(1100.0, 11.3, 15.0, 1126.0, 917.0),
        ("5.2", "lqg") => published(2400.0, 400.0, 6.9, 2806.9, 4300.0),
        ("5.2", "pwm") => published(2400.0, 111.0, 148.0, 2659.0, 2800.0),
        ("5.2", "saa") => published(1600.0, 0.003, 0.2, 1600.2, 2300.0),
        _ => return None,
    })
}

/// A power component: label, our value, the dissertation's, colour.
type Part = (
    &'static str,
    fn(&Row) -> f64,
    fn(&Published) -> f64,
    RGBColor,
);

const PARTS: [Part; 4] = [
    (
        "sensing",
        |r| r.sensing_uw,
        |p| p.sensing_uw,
        RGBColor(0x1f, 0x77, 0xb4),
    ),
    (
        "driving",
        |r| r.driving_uw,
        |p| p.driving_uw,
        RGBColor(0xff, 0x7f, 0x0e),
    ),
    (
        "actuator",
        |r| r.actuator_uw,
        |p| p.actuator_uw,
        RGBColor(0x2c, 0xa0, 0x2c),
    ),
    (
        "total",
        |r| r.total_uw,
        |p| p.total_uw,
        RGBColor(0x44, 0x44, 0x44),
    ),
];

/// The energy bars' colour.
const ENERGY: RGBColor = RGBColor(0x6a, 0x3d, 0x9a);

/// The dissertation's bars: the colour lightened (and hatched and outlined in it).
pub fn light(c: RGBColor) -> RGBColor {
    let f = |v: u8| (f64::from(v) + 0.6 * (255.0 - f64::from(v))).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// The figure: one group of bars per controller.
pub struct Bars<'a> {
    pub name: &'a str,
    /// `5.1` or `5.2`: whose values are drawn beside ours.
    pub table: &'a str,
    pub iterations: u64,
    pub rows: &'a [Row],
}

/// Heights of the title, legend and footnote bands (px).
const TITLE_H: u32 = 36;
const LEGEND_H: u32 = 30;
const FOOT_H: u32 = 24;

impl Bars<'_> {
    /// (group, bar left edge, width, value, colour, dissertation's) for every bar of the power
    /// panel; groups are one wide, ours and the dissertation's side by side per component.
    fn power_bars(&self) -> Vec<(f64, f64, f64, RGBColor, bool)> {
        let w = 0.8 / (2 * PARTS.len()) as f64;
        let mut v = Vec::new();
        for (i, r) in self.rows.iter().enumerate() {
            let theirs = dissertation(self.table, &r.controller);
            for (k, (_, ours, published, color)) in PARTS.iter().enumerate() {
                let x = i as f64 + 0.1 + 2.0 * k as f64 * w;
                v.push((x, w * 0.92, ours(r), *color, false));
                if let Some(p) = &theirs {
                    v.push((x + w, w * 0.92, published(p), *color, true));
                }
            }
        }
        v
    }

    fn energy_bars(&self) -> Vec<(f64, f64, f64, RGBColor, bool)> {
        let mut v = Vec::new();
        for (i, r) in self.rows.iter().enumerate() {
            v.push((i as f64 + 0.15, 0.33, r.energy_uj, ENERGY, false));
            if let Some(p) = dissertation(self.table, &r.controller) {
                v.push((i as f64 + 0.5, 0.33, p.energy_uj, ENERGY, true));
            }
        }
        v
    }

    fn legend_band<DB: DrawingBackend>(&self, area: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let mut x = 70;
        let mut item = |label: String, fill: RGBColor, edge: RGBColor| -> Result<()> {
            area.draw(&Rectangle::new([(x, 7), (x + 16, 23)], fill.filled()))
                .map_err(pe)?;
            area.draw(&Rectangle::new(
                [(x, 7), (x + 16, 23)],
                edge.stroke_width(1),
            ))
            .map_err(pe)?;
            area.draw(&Text::new(label.clone(), (x + 22, 8), (FONT, 14)))
                .map_err(pe)?;
            x += 34 + 9 * label.chars().count() as i32;
            Ok(())
        };
        for (label, _, _, color) in PARTS {
            item(label.to_owned(), color, color)?;
        }
        item("energy".to_owned(), ENERGY, ENERGY)?;
        item("ours: solid".to_owned(), RGBColor(0x44, 0x44, 0x44), BLACK)?;
        let gray = RGBColor(0x44, 0x44, 0x44);
        item(
            format!("dissertation (Table {}): light", self.table),
            light(gray),
            gray,
        )
    }

    /// One panel of bars on a log axis over `groups` controllers.
    fn panel<DB: DrawingBackend>(
        &self,
        area: &Area<DB>,
        title: &str,
        bars: &[(f64, f64, f64, RGBColor, bool)],
    ) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let vals = bars
            .iter()
            .map(|b| b.2)
            .filter(|v| v.is_finite() && *v > 0.0);
        let (lo, hi) = vals.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        if lo > hi {
            bail!("{title}: nothing positive to plot");
        }
        let (y0, y1) = ticks::decade_span(lo, hi);
        let y = (y0..y1)
            .log_scale()
            .with_key_points(ticks::log_ticks(y0, y1))
            .with_light_points(ticks::log_minor(y0, y1));
        let n = self.rows.len();
        let mut chart = ChartBuilder::on(area)
            .caption(title, (FONT, 16))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(64)
            .build_cartesian_2d(0f64..n as f64, y)
            .map_err(pe)?;
        let labels: Vec<String> = self.rows.iter().map(|r| r.controller.clone()).collect();
        chart
            .configure_mesh()
            .label_style((FONT, 13))
            .disable_x_mesh()
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 0.26 && i < labels.len() {
                    labels[i].clone()
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| ticks::label(*v))
            .draw()
            .map_err(pe)?;
        for &(x, w, v, color, theirs) in bars.iter().filter(|b| b.2.is_finite() && b.2 > 0.0) {
            let fill = if theirs { light(color) } else { color };
            chart
                .draw_series([Rectangle::new([(x, y0), (x + w, v)], fill.filled())])
                .map_err(pe)?;
            if theirs {
                // Hatching and outline, so that the dissertation's bars read apart in grey
                // print too.
                let hatch = (1..4).map(|j| {
                    let hx = x + w * f64::from(j) / 4.0;
                    PathElement::new(vec![(hx, y0), (hx, v)], color.stroke_width(1))
                });
                chart.draw_series(hatch).map_err(pe)?;
                chart
                    .draw_series([Rectangle::new([(x, y0), (x + w, v)], color.stroke_width(1))])
                    .map_err(pe)?;
            }
        }
        Ok(())
    }
}

/// The band under the title that holds the legend.
fn legend_area<DB: DrawingBackend>(root: &Area<DB>) -> Area<DB> {
    let (_, rest) = root.split_vertically(TITLE_H);
    rest.split_vertically(LEGEND_H).0
}

impl Figure for Bars<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        if self.rows.is_empty() {
            bail!("nothing to plot");
        }
        let (w, h) = self.size();
        let (title, rest) = root.split_vertically(TITLE_H);
        title
            .titled(
                &format!(
                    "{}: co-simulation vs the dissertation's Table {}",
                    self.name, self.table
                ),
                (FONT, 20),
            )
            .map_err(pe)?;
        let (_, rest) = rest.split_vertically(LEGEND_H);
        self.legend_band(&legend_area(root))?;
        let (body, foot) = rest.split_vertically(h - TITLE_H - LEGEND_H - FOOT_H);
        let (power, energy) = body.split_horizontally(w * 2 / 3);
        self.panel(&power, "average power (µW)", &self.power_bars())?;
        let e_title = format!("energy through motion {} (µJ)", self.iterations);
        self.panel(&energy, &e_title, &self.energy_bars())?;
        foot.draw(&Text::new(
            "dissertation's sensing: the circuit while on (2.31); ours: the run average \
             (sensing stops after convergence, §5.1)"
                .to_owned(),
            (20, 4),
            (FONT, 13),
        ))
        .map_err(pe)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(controller: &str, s: f64, d: f64, a: f64, e: f64) -> Row {
        Row {
            controller: controller.to_owned(),
            scenario: String::new(),
            sample_period_ms: 1.0,
            switches_per_iteration: 0.0,
            position_error: 0.0,
            sensing_uw: s,
            sensing_while_on_uw: 2420.0,
            driving_uw: d,
            actuator_uw: a,
            total_uw: s + d + a,
            energy_uj: e,
            iterations: 100,
            trajectory_hash: String::new(),
        }
    }

    /// `compare mems-leg`'s figures (tall bars up to the top of the axis).
    fn rows() -> Vec<Row> {
        vec![
            row("lqg", 2.5, 400.0, 0.04, 8051.6),
            row("pwm", 2.5, 1110.0, 1480.0, 51850.8),
            row("saa", 1.6, 3.0, 4.0, 172.4),
        ]
    }

    #[test]
    fn the_tables_are_as_printed() {
        let saa = dissertation("5.2", "saa").unwrap();
        assert_eq!((saa.total_uw, saa.energy_uj), (1600.2, 2300.0));
        let ha = dissertation("5.1", "ha").unwrap();
        // The printed total is the sum of its rows (to the printed precision).
        assert!((ha.sensing_uw + ha.driving_uw + ha.actuator_uw - ha.total_uw).abs() < 1.0);
        assert!(dissertation("5.1", "saa").is_none());
    }

    /// Issue 17: the legend covered bars. Every pixel the legend draws (drawn alone, where
    /// the figure puts it) must fall on no pixel of a bar in the figure, whatever is drawn
    /// on top of what.
    #[test]
    fn the_legend_covers_no_bar() {
        let rows = rows();
        let bars = Bars {
            name: "mems-leg",
            table: "5.2",
            iterations: 100,
            rows: &rows,
        };
        let figure = crate::plot::bitmap(&bars);
        let (w, h) = bars.size();
        let mut alone = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut alone, (w, h)).into_drawing_area();
            bars.legend_band(&legend_area(&root)).unwrap();
            root.present().unwrap();
        }
        let fills: Vec<[u8; 3]> = PARTS
            .iter()
            .map(|p| p.3)
            .chain([ENERGY])
            .flat_map(|c| [c, light(c)])
            .map(|c| [c.0, c.1, c.2])
            .collect();
        let is_bar = |p: &[u8]| fills.iter().any(|f| p == f);
        let (mut legend, mut bar, mut covered) = (0, 0, 0);
        for (l, f) in alone.chunks(3).zip(figure.chunks(3)) {
            let inked = l != [255, 255, 255];
            legend += usize::from(inked);
            bar += usize::from(is_bar(f) && !inked);
            covered += usize::from(inked && is_bar(f) && l != f);
        }
        assert!(legend > 500, "the legend drew {legend} pixels");
        assert!(bar > 5000, "the bars drew {bar} pixels");
        assert_eq!(covered, 0, "the legend and the bars share {covered} pixels");
    }

    /// The dissertation's bars are drawn (lightened) beside ours, in every panel.
    #[test]
    fn the_dissertation_is_drawn_beside_ours() {
        let rows = rows();
        let b = Bars {
            name: "mems-leg",
            table: "5.2",
            iterations: 100,
            rows: &rows,
        };
        let buf = crate::plot::bitmap(&b);
        let count = |c: RGBColor| buf.chunks(3).filter(|p| *p == [c.0, c.1, c.2]).count();
        for c in PARTS.iter().map(|p| p.3).chain([ENERGY]) {
            assert!(
                count(light(c)) > 100,
                "{c:?}: {} light pixels",
                count(light(c))
            );
            assert!(count(c) > 100);
        }
        let theirs = b.power_bars().iter().filter(|p| p.4).count();
        assert_eq!(theirs, 12);
    }
}
