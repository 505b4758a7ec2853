//! Issue 13: a robot run's preview animation shows every leg moving — each leg is drawn in its
//! own colour, and from one picture to the next the pixels of each leg's colour change.

use piezogait::view::preview::LEG_COLORS;
use piezogait_tests::{run_ok, scratch};

/// The pictures of an animated PNG, as RGB bytes.
fn pictures(path: &std::path::Path) -> Vec<Vec<u8>> {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let n = reader
        .info()
        .animation_control()
        .map_or(1, |a| a.num_frames);
    let mut out = Vec::new();
    for _ in 0..n {
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        out.push(buf);
    }
    out
}

/// Indices of the pixels of colour `c`.
fn pixels_of(rgb: &[u8], c: plotters::style::RGBColor) -> Vec<usize> {
    rgb.chunks_exact(3)
        .enumerate()
        .filter(|(_, p)| p[0] == c.0 && p[1] == c.1 && p[2] == c.2)
        .map(|(i, _)| i)
        .collect()
}

#[test]
fn the_preview_shows_six_legs_moving_and_no_preview_turns_it_off() {
    let dir = scratch("preview");
    let run = dir.join("run");
    run_ok(
        "hexapod-tripod-flat",
        &run,
        &["--set", "plant.iterations=15"],
    );
    let pics = pictures(&run.join("preview.png"));
    assert!(pics.len() >= 100, "{} pictures", pics.len());
    for (leg, &c) in LEG_COLORS.iter().take(6).enumerate() {
        let sets: Vec<Vec<usize>> = pics.iter().map(|p| pixels_of(p, c)).collect();
        assert!(sets.iter().all(|s| !s.is_empty()), "leg {leg} missing");
        let moved = sets.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(
            moved * 10 >= (sets.len() - 1) * 9,
            "leg {leg} changed in only {moved} of {} picture pairs",
            sets.len() - 1
        );
    }
    // No preview on request, nor without frames.
    for (name, extra) in [
        ("off", vec!["--no-preview"]),
        ("noframes", vec!["--set", "run.frames_hz=0"]),
    ] {
        let out = dir.join(name);
        let mut args = vec!["--set", "plant.iterations=3"];
        args.extend(extra);
        run_ok("hexapod-tripod-flat", &out, &args);
        assert!(!out.join("preview.png").exists(), "{name}");
    }
    assert!(!dir.join("noframes").join("frames.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
