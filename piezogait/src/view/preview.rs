//! The quick look at a robot run without a viewer (issue 13): `preview.png`, an animated PNG
//! (APNG; browsers and GitHub play it, other viewers show its first frame) of the last
//! [`WINDOW_S`] of simulated time in slow motion, one picture every [`STEP_S`], drawn from
//! `frames.csv` with plotters' 3D coordinates: a fixed camera, the body as its outline box,
//! each leg a line from hip to foot in its own colour ([`LEG_COLORS`]), each foot a dot
//! (filled while it touches the ground), and the ground as a grid.

use std::path::Path;

use anyhow::{Context, Result};
use plant_proc::robot::frames::{FrameLayout, Frames, leg};
use plotters::prelude::*;

/// Simulated time shown (s): the run's last 0.24 s, a dozen tripod steps at 50 steps/s.
pub const WINDOW_S: f64 = 0.24;
/// Simulated time between pictures (s).
pub const STEP_S: f64 = 0.002;
/// Pictures per second of animation: 0.24 s shown in 5 s.
pub const FPS: u16 = 24;
/// Picture size (px).
pub const SIZE: (u32, u32) = (480, 360);

/// Colours of legs 0, 1, ... (cycled past 8): distinct, so each leg can be told apart (and
/// found by the tests) in every picture.
pub const LEG_COLORS: [RGBColor; 8] = [
    RGBColor(230, 25, 75),
    RGBColor(60, 180, 75),
    RGBColor(0, 130, 200),
    RGBColor(245, 130, 48),
    RGBColor(145, 30, 180),
    RGBColor(70, 200, 200),
    RGBColor(240, 50, 230),
    RGBColor(128, 128, 0),
];

/// The rows of `frames` the preview shows: one every [`STEP_S`] over the last [`WINDOW_S`].
pub fn pick(frames: &Frames) -> Vec<&[f64]> {
    let Some(last) = frames.rows().last() else {
        return Vec::new();
    };
    let start = last[0] - WINDOW_S;
    let mut next = start;
    let mut out = Vec::new();
    for r in frames.rows().filter(|r| r[0] >= start) {
        if r[0] + 1e-12 >= next {
            out.push(r);
            next = r[0] + STEP_S;
        }
    }
    out
}

/// The camera's box (mm): around everything the picked rows show, equal sides.
fn bounds(layout: FrameLayout, rows: &[&[f64]]) -> [(f64, f64); 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for r in rows {
        let mut points = vec![1];
        for l in 0..layout.legs {
            points.extend([layout.leg(l, leg::FOOT), layout.leg(l, leg::HIP)]);
        }
        for at in points {
            for k in 0..3 {
                lo[k] = lo[k].min(r[at + k] * 1e3);
                hi[k] = hi[k].max(r[at + k] * 1e3);
            }
        }
    }
    let side = (0..3).map(|k| hi[k] - lo[k]).fold(1.0, f64::max) * 1.1;
    let mut b = [(0.0, 0.0); 3];
    for k in 0..3 {
        let c = (lo[k] + hi[k]) / 2.0;
        b[k] = (c - side / 2.0, c + side / 2.0);
    }
    b
}

/// Renders every picked row into an RGB picture of [`SIZE`].
pub fn render(frames: &Frames) -> Result<Vec<Vec<u8>>> {
    let rows = pick(frames);
    let layout = frames.layout;
    let b = bounds(layout, &rows);
    let (w, h) = SIZE;
    let mut out = Vec::with_capacity(rows.len());
    for r in &rows {
        let mut buf = vec![0u8; (w * h * 3) as usize];
        draw(&mut buf, layout, r, b).map_err(|e| anyhow::anyhow!("drawing the preview: {e}"))?;
        out.push(buf);
    }
    Ok(out)
}

type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

fn draw(buf: &mut [u8], layout: FrameLayout, r: &[f64], b: [(f64, f64); 3]) -> DrawResult {
    let area = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
    area.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&area).margin(4).build_cartesian_3d(
        b[0].0..b[0].1,
        b[1].0..b[1].1,
        b[2].0..b[2].1,
    )?;
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.6;
        p.scale = 1.3;
        p.into_matrix()
    });
    let mm = |at: usize| (r[at] * 1e3, r[at + 1] * 1e3, r[at + 2] * 1e3);
    // The ground: a grid at the lowest foot height seen in this picture.
    let ground = (0..layout.legs)
        .map(|l| r[layout.leg(l, leg::FOOT) + 1] * 1e3)
        .fold(f64::INFINITY, f64::min);
    let grey = RGBColor(210, 210, 210);
    for k in 0..=8 {
        let f = k as f64 / 8.0;
        let x = b[0].0 + f * (b[0].1 - b[0].0);
        let z = b[2].0 + f * (b[2].1 - b[2].0);
        chart.draw_series([
            PathElement::new(vec![(x, ground, b[2].0), (x, ground, b[2].1)], grey),
            PathElement::new(vec![(b[0].0, ground, z), (b[0].1, ground, z)], grey),
        ])?;
    }
    // The body: the hips' outline (they sit at the body's sides).
    let mut hips: Vec<(f64, f64, f64)> = (0..layout.legs)
        .filter(|l| l % 2 == 0)
        .map(|l| mm(layout.leg(l, leg::HIP)))
        .collect();
    hips.extend(
        (0..layout.legs)
            .filter(|l| l % 2 == 1)
            .rev()
            .map(|l| mm(layout.leg(l, leg::HIP))),
    );
    if let Some(&first) = hips.first() {
        hips.push(first);
    }
    chart.draw_series([PathElement::new(hips, BLACK.stroke_width(2))])?;
    for l in 0..layout.legs {
        let c = LEG_COLORS[l % LEG_COLORS.len()];
        let (hip, foot) = (mm(layout.leg(l, leg::HIP)), mm(layout.leg(l, leg::FOOT)));
        chart.draw_series([PathElement::new(vec![hip, foot], c.stroke_width(3))])?;
        let touching = r[layout.leg(l, leg::CONTACT)] > 0.5;
        let style = if touching {
            c.filled()
        } else {
            c.stroke_width(1)
        };
        chart.draw_series([Circle::new(foot, 4, style)])?;
    }
    area.present()?;
    Ok(())
}

/// Writes the preview of `frames` to `path` as an animated PNG; nothing if there are fewer
/// than two pictures to show.
pub fn write(frames: &Frames, path: &Path) -> Result<()> {
    let pictures = render(frames)?;
    if pictures.len() < 2 {
        return Ok(());
    }
    let fail = || format!("writing {}", path.display());
    let file = std::fs::File::create(path).with_context(fail)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), SIZE.0, SIZE.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Best);
    enc.set_animated(pictures.len() as u32, 0)
        .with_context(fail)?;
    enc.set_frame_delay(1, FPS).with_context(fail)?;
    let mut w = enc.write_header().with_context(fail)?;
    for p in &pictures {
        w.write_image_data(p).with_context(fail)?;
    }
    w.finish().with_context(fail)
}

/// Writes `dir/preview.png` from `dir/frames.csv` if the run recorded frames.
pub fn write_for_run(dir: &Path) -> Result<()> {
    let path = dir.join("frames.csv");
    if !path.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {path:?}"))?;
    let frames = Frames::parse(&text).map_err(anyhow::Error::msg)?;
    write(&frames, &dir.join("preview.png"))
}
