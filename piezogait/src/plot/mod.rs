//! The one plot writer: every figure draws itself on any plotters backend ([`Figure`]), and
//! [`write`](fn@write) renders it to `<stem>.svg` (for papers) and `<stem>.png` (for a quick look).
//!
//! [`lines`] is the line chart most commands plot with; [`parts`] holds the pieces the
//! analyses' own figures share (colour ramp, swatch legend, panel layout, series legend).

pub mod lines;
pub mod parts;

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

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
