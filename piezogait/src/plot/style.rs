//! How a line chart tells its series apart when they lie on top of each other: dash
//! patterns and marker shapes, and the legend column that shows both.

use anyhow::Result;
use plotters::prelude::*;

use crate::plot::{Area, FONT, pe};

/// A line's dash pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    Solid,
    /// Dash and gap lengths in pixels.
    Dashed(u32, u32),
}

/// A marker's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Square,
    Triangle,
    Cross,
    Diamond,
}

/// Dash patterns in the order series take them: coincident lines stay visible because the
/// later (drawn on top) leave gaps the earlier show through.
pub const DASHES: [Dash; 4] = [
    Dash::Solid,
    Dash::Dashed(12, 6),
    Dash::Dashed(5, 5),
    Dash::Dashed(2, 5),
];

/// Marker shapes in the order series take them.
pub const MARKERS: [Marker; 5] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Cross,
    Marker::Diamond,
];

/// Evaluates `$draw` with `$make` a closure making the marker element of shape `$m`
/// (pixel coordinates: centred `$off` from where it is put with `EmptyElement::at(p) +
/// make()`, colour `$color`). A macro, not a function returning one boxed element: plotters'
/// boxed elements need a `'static` backend, and a bitmap over a buffer is not one.
macro_rules! with_marker {
    ($m:expr, $off:expr, $color:expr, |$make:ident| $draw:expr) => {{
        use plotters::prelude::*;
        let (off, color): ((i32, i32), RGBColor) = ($off, $color);
        let (x, y) = off;
        let fill = color.filled();
        match $m {
            $crate::plot::style::Marker::Circle => {
                let $make = || Circle::new(off, 4, fill);
                $draw
            }
            $crate::plot::style::Marker::Square => {
                let $make = || Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], fill);
                $draw
            }
            $crate::plot::style::Marker::Triangle => {
                let $make = || TriangleMarker::new(off, 6, fill);
                $draw
            }
            $crate::plot::style::Marker::Cross => {
                let $make = || Cross::new(off, 4, color.stroke_width(2));
                $draw
            }
            $crate::plot::style::Marker::Diamond => {
                let $make =
                    || Polygon::new(vec![(x, y - 5), (x + 5, y), (x, y + 5), (x - 5, y)], fill);
                $draw
            }
        }
    }};
}
pub(crate) use with_marker;

/// How one legend entry is drawn.
pub struct Entry {
    pub label: String,
    pub color: RGBColor,
    pub dash: Dash,
    /// A marker on the sample line (or alone when `line` is false).
    pub marker: Option<Marker>,
    pub line: bool,
}

/// Characters per legend line at `FONT` 12 px in a column `width` pixels wide (DejaVu
/// Sans Mono advances 0.6 em) after the 30 px sample.
fn chars_per_line(width: u32) -> usize {
    ((width.saturating_sub(34)) as f64 / 7.3).floor().max(8.0) as usize
}

/// `label` broken at spaces into lines of at most `n` characters (a longer word stays whole).
pub fn wrap(label: &str, n: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in label.split(' ') {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= n => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_owned()),
        }
    }
    lines
}

/// The legend column: per entry a sample (line with its dash pattern and marker, or a
/// marker alone) and its label, wrapped to the column's width.
pub fn legend_column<DB: DrawingBackend>(area: &Area<DB>, entries: &[Entry]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let n = chars_per_line(area.dim_in_pixel().0);
    let mut y = 70;
    for e in entries.iter().filter(|e| !e.label.is_empty()) {
        let style = e.color.stroke_width(2);
        let mid = y + 7;
        if e.line {
            match e.dash {
                Dash::Solid => area
                    .draw(&PathElement::new(vec![(2, mid), (26, mid)], style))
                    .map_err(pe)?,
                Dash::Dashed(d, g) => {
                    let (d, g) = (d.min(10) as i32, g as i32);
                    let mut x = 2;
                    while x < 26 {
                        let x1 = (x + d).min(26);
                        area.draw(&PathElement::new(vec![(x, mid), (x1, mid)], style))
                            .map_err(pe)?;
                        x += d + g;
                    }
                }
            }
        }
        if let Some(m) = e.marker {
            with_marker!(m, (0, 0), e.color, |make| area
                .draw(&(EmptyElement::at((14, mid)) + make())))
            .map_err(pe)?;
        }
        for line in wrap(&e.label, n) {
            area.draw(&Text::new(line, (32, y), (FONT, 12)))
                .map_err(pe)?;
            y += 15;
        }
        y += 6;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_labels_wrap_at_spaces() {
        let l = "predicted (Chapter 4 iterations × energy per iteration)";
        let w = wrap(l, 29);
        assert!(
            w.len() > 1 && w.iter().all(|s| s.chars().count() <= 29),
            "{w:?}"
        );
        assert_eq!(w.join(" "), l);
    }
}
