//! The one plot writer: every figure draws itself on any plotters backend ([`Figure`]), and
//! [`write`](fn@write) renders it to `<stem>.svg` (for papers) and `<stem>.png` (for a quick look).
//!
//! [`lines`] is the line chart most commands plot with; [`parts`] holds the pieces the
//! analyses' own figures share (colour ramp, swatch legend, panel layout, series legend);
//! [`style`] the dash patterns, markers and legend column of lines that must stay apart;
//! [`ticks`] the log axes' decades and labels.

pub mod lines;
pub mod parts;
pub mod style;
pub mod ticks;

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The font family of every figure's text. Not "sans-serif": on the PNG path plotters
/// rasterises each glyph through font-kit onto a canvas that starts at the glyph's origin,
/// so a glyph with a negative left side bearing loses its left part, and DejaVu Sans (the
/// usual sans-serif) draws J and j that way: "µJ" came out as "µ,". DejaVu Sans Mono, what
/// "monospace" resolves to on such systems, has no such glyph among the ones the figures
/// use; SVG viewers resolve the generic family themselves. `tests::mu_j_renders_whole`
/// guards it.
pub const FONT: &str = "monospace";

/// A whole figure's drawing area.
pub type Area<DB> = DrawingArea<DB, Shift>;

/// A figure that can draw itself on any backend (on a white area [`write`](fn@write) prepared).
pub trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// Plotting errors carry backend types; only their text is kept.
pub fn pe<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plotting: {e:?}")
}

/// Writes `dir/<stem>.svg` and `dir/<stem>.png`.
pub fn write(fig: &impl Figure, dir: &Path, stem: &str) -> Result<()> {
    render(
        SVGBackend::new(&dir.join(format!("{stem}.svg")), fig.size()).into_drawing_area(),
        fig,
    )?;
    render(
        BitMapBackend::new(&dir.join(format!("{stem}.png")), fig.size()).into_drawing_area(),
        fig,
    )
}

fn render<DB: DrawingBackend>(root: Area<DB>, fig: &impl Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(pe)?;
    fig.draw(&root)?;
    root.present().map_err(pe)?;
    Ok(())
}

/// `fig` rendered into an RGB buffer (3 bytes a pixel, rows top down): what the pixel
/// tests of the figures look at.
#[cfg(test)]
pub(crate) fn bitmap(fig: &impl Figure) -> Vec<u8> {
    let (w, h) = fig.size();
    let mut buf = vec![0u8; (w * h * 3) as usize];
    render(
        BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area(),
        fig,
    )
    .expect("the figure draws");
    buf
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dark pixels of `text` drawn in `FONT` at 40 px into a 200 × 100 bitmap.
    fn ink(text: &str) -> Vec<bool> {
        let (w, h) = (200u32, 100u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.draw(&Text::new(text.to_owned(), (20, 20), (FONT, 40)))
                .unwrap();
            root.present().unwrap();
        }
        buf.chunks(3).map(|p| p[0] < 128).collect()
    }

    fn count(v: &[bool]) -> usize {
        v.iter().filter(|b| **b).count()
    }

    /// Issue 17: "µJ" was clipped to "µ," in every PNG. The J of "µJ" (its pixels beyond
    /// those of "µ" alone) must carry about as much ink as an L, the same height of stroke
    /// (a J that lost its left part had 77 % of it in DejaVu Sans; a whole one has 96 %).
    #[test]
    fn mu_j_renders_whole() {
        let (mu_j, mu) = (ink("µJ"), ink("µ"));
        assert!(count(&mu) > 50, "µ drew {} pixels", count(&mu));
        let j: Vec<bool> = mu_j.iter().zip(&mu).map(|(a, b)| *a && !*b).collect();
        let l = count(&ink("L"));
        assert!(
            count(&j) as f64 >= 0.9 * l as f64,
            "the J of µJ drew {} pixels, an L {l}",
            count(&j)
        );
    }
}
