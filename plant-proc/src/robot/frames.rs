//! Frames of the robot (issue 13): at `run.frames_hz` in simulation time, the pose of the body
//! and of every leg link, each joint's angle and the input applied to it, and each foot's
//! contact, for viewers (`piezogait view`, the live view, the preview animation). A frame is
//! one flat row of `f64` ([`FrameLayout`] names its columns, units in the names); they are
//! written to `frames.csv` as the run goes and never enter the trajectory hash: recording
//! only reads the world.
//!
//! Frame instants: the first physics step end at or after each multiple of the frame period
//! (physics steps are ~40 µs, so a frame lands within a step of its nominal instant); the
//! recorded time is that step end, exact to the ns.

/// Columns before the legs: `time_s`, the body's position (m) and quaternion.
pub const BODY_COLUMNS: [&str; 8] = ["time_s", "x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"];

/// Columns of each leg, prefixed `leg<i>_`: the link's pose (its origin is the foot's centre,
/// m; quaternion), the hip pivot (m), lift and swing angles (rad), the input applied to each
/// (the level over the last half solver substep, 0..1), whether the foot touches the ground
/// (0/1), the contact point (m; the foot's lowest point along the contact normal) and the
/// normal force (N, the contact impulse of the last step over its length).
pub const LEG_COLUMNS: [&str; 19] = [
    "foot_x_m",
    "foot_y_m",
    "foot_z_m",
    "qx",
    "qy",
    "qz",
    "qw",
    "hip_x_m",
    "hip_y_m",
    "hip_z_m",
    "lift_rad",
    "swing_rad",
    "lift_u",
    "swing_u",
    "contact",
    "contact_x_m",
    "contact_y_m",
    "contact_z_m",
    "normal_force_n",
];

/// Offsets of a leg's values within its block of [`LEG_COLUMNS`].
pub mod leg {
    pub const FOOT: usize = 0;
    pub const QUAT: usize = 3;
    pub const HIP: usize = 7;
    pub const ANGLES: usize = 10;
    pub const INPUTS: usize = 12;
    pub const CONTACT: usize = 14;
    pub const CONTACT_POINT: usize = 15;
    pub const NORMAL_FORCE: usize = 18;
}

/// Where each value of a frame row sits, for `legs` legs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameLayout {
    pub legs: usize,
}

impl FrameLayout {
    /// Values per row.
    pub fn width(&self) -> usize {
        BODY_COLUMNS.len() + self.legs * LEG_COLUMNS.len()
    }

    /// Index of leg `l`'s value at `offset` (one of [`leg`]).
    pub fn leg(&self, l: usize, offset: usize) -> usize {
        BODY_COLUMNS.len() + l * LEG_COLUMNS.len() + offset
    }

    /// The CSV header line (no newline).
    pub fn header(&self) -> String {
        let mut h: Vec<String> = BODY_COLUMNS.iter().map(|c| (*c).to_owned()).collect();
        for l in 0..self.legs {
            h.extend(LEG_COLUMNS.iter().map(|c| format!("leg{l}_{c}")));
        }
        h.join(",")
    }

    /// Reads the layout back from a header line: `None` unless it is exactly what
    /// [`header`](Self::header) writes for some number of legs.
    pub fn from_header(header: &str) -> Option<FrameLayout> {
        let n = header.split(',').count();
        let per = LEG_COLUMNS.len();
        let legs = n.checked_sub(BODY_COLUMNS.len())? / per;
        let layout = FrameLayout { legs };
        (layout.header() == header.trim_end()).then_some(layout)
    }
}

/// When frames are due, and the rows captured since the last drain (a buffer reused for the
/// whole run: it reaches a window's worth of rows and stays there).
#[derive(Debug, Clone)]
pub struct FrameSampler {
    period_ns: u64,
    next_ns: u64,
    width: usize,
    rows: Vec<f64>,
}

impl FrameSampler {
    /// Frames every `period_ns` (> 0) of `layout`, the first at the first step end.
    pub fn new(period_ns: u64, layout: FrameLayout) -> Self {
        FrameSampler {
            period_ns: period_ns.max(1),
            next_ns: 0,
            width: layout.width(),
            rows: Vec::with_capacity(64 * layout.width()),
        }
    }

    /// The frame period of `hz` frames per second of simulation time, ns; `None` for 0 (off).
    pub fn period_of(hz: f64) -> Option<u64> {
        (hz > 0.0).then(|| (1e9 / hz).round().max(1.0) as u64)
    }

    /// Whether a frame is due at step end `t_ns`.
    pub fn due(&self, t_ns: u64) -> bool {
        t_ns >= self.next_ns
    }

    /// Appends the frame of step end `t_ns`: `fill` writes its values after the time.
    pub fn capture(&mut self, t_ns: u64, fill: impl FnOnce(&mut [f64])) {
        let start = self.rows.len();
        self.rows.resize(start + self.width, 0.0);
        let row = &mut self.rows[start..];
        row[0] = t_ns as f64 * 1e-9;
        fill(row);
        // The next nominal instant after t (frames never bunch after a long step).
        self.next_ns = (t_ns / self.period_ns + 1) * self.period_ns;
    }

    /// Hands every captured row to `sink`, oldest first, and forgets them.
    pub fn drain(&mut self, sink: &mut dyn FnMut(&[f64])) {
        for row in self.rows.chunks_exact(self.width) {
            sink(row);
        }
        self.rows.clear();
    }
}

/// Where the live view's frames go besides `frames.csv` (the plant's iceoryx2 publisher,
/// `crate::live`). A tap must never wait and never fail the run: it drops what it cannot
/// pass on.
pub trait FrameTap: Send {
    fn frame(&mut self, row: &[f64]);
    /// The run ended (after the last frame).
    fn end(&mut self) {}
}

/// `frames.csv` read back: its layout and every row (`layout.width()` values each, flat).
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    pub layout: FrameLayout,
    pub values: Vec<f64>,
}

impl Frames {
    /// Parses the text of a `frames.csv`; the error names the line.
    pub fn parse(text: &str) -> Result<Frames, String> {
        let mut lines = text.lines();
        let header = lines.next().ok_or("frames.csv: empty file")?;
        let layout = FrameLayout::from_header(header)
            .ok_or("frames.csv: the header is not a frame layout (time_s,x_m,...,leg<i>_...)")?;
        let mut values = Vec::new();
        for (i, line) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
            let before = values.len();
            for v in line.split(',') {
                let v = v.trim().parse::<f64>();
                values.push(v.map_err(|e| format!("frames.csv line {}: {e}", i + 2))?);
            }
            if values.len() - before != layout.width() {
                return Err(format!(
                    "frames.csv line {}: {} values; the header has {}",
                    i + 2,
                    values.len() - before,
                    layout.width()
                ));
            }
        }
        Ok(Frames { layout, values })
    }

    /// The rows, oldest first.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.values.chunks_exact(self.layout.width())
    }

    pub fn len(&self) -> usize {
        self.values.len() / self.layout.width()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_reads_back_and_names_every_value() {
        let l = FrameLayout { legs: 6 };
        let h = l.header();
        assert_eq!(h.split(',').count(), l.width());
        assert_eq!(FrameLayout::from_header(&h), Some(l));
        assert!(h.contains("leg5_normal_force_n"));
        assert_eq!(FrameLayout::from_header("time_s,x_m"), None);
        let i = l.leg(2, leg::ANGLES + 1);
        assert_eq!(h.split(',').nth(i), Some("leg2_swing_rad"));
    }

    #[test]
    fn frames_fall_at_the_first_step_end_past_each_period() {
        let mut s = FrameSampler::new(1_000_000, FrameLayout { legs: 2 });
        let mut times = Vec::new();
        for k in 1..=100u64 {
            let t = k * 40_000 + 7;
            if s.due(t) {
                s.capture(t, |r| r[1] = k as f64);
            }
        }
        s.drain(&mut |r| times.push((r[0] * 1e9).round() as u64));
        // 100 steps of 40 µs, the last ending at 4.000007 ms: frames at the first step end
        // at or past 0, 1, 2, 3 and 4 ms.
        assert_eq!(
            times,
            vec![40_007, 1_000_007, 2_000_007, 3_000_007, 4_000_007]
        );
        let mut none = 0;
        s.drain(&mut |_| none += 1);
        assert_eq!(none, 0);
        assert_eq!(FrameSampler::period_of(0.0), None);
        assert_eq!(FrameSampler::period_of(1000.0), Some(1_000_000));
    }

    #[test]
    fn frames_parse_back_and_bad_rows_name_their_line() {
        let l = FrameLayout { legs: 1 };
        let row = vec!["0.5"; l.width()].join(",");
        let text = format!("{}\n{row}\n{row}\n", l.header());
        let f = Frames::parse(&text).unwrap();
        assert_eq!((f.len(), f.layout), (2, l));
        assert!(f.rows().all(|r| r.iter().all(|&v| v == 0.5)));
        let e = Frames::parse(&format!("{}\n{row}\n1,2\n", l.header())).unwrap_err();
        assert!(e.contains("line 3"), "{e}");
    }
}
