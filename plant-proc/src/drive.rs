//! The input actually applied to one joint: the current program, anchored at the rendezvous
//! that delivered it, cut into constant-input segments exactly at every switching instant.
//!
//! Times inside a program are `f64` seconds after its anchor (an integer-ns rendezvous), so a
//! switching instant keeps full precision however long the run is.

use ipc_types::{JointProgram, ProgramAction};

/// Something the drive did that costs energy, for the monitor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveEvent {
    /// The switching drive changed level at `time_s` (absolute).
    Edge { time_s: f64, on: bool },
    /// The analog drive holds `volts` from `time_s` (absolute).
    Analog { time_s: f64, volts: f64 },
}

#[derive(Debug, Clone, PartialEq)]
enum Mode {
    OnOff,
    Analog { volts: f64 },
}

/// One joint's applied input.
#[derive(Debug, Clone)]
pub struct JointDrive {
    u_max_v: f64,
    anchor_ns: u64,
    mode: Mode,
    /// Level now (on-off mode).
    on: bool,
    /// Toggle instants (s after the anchor) not yet crossed, in order.
    toggles: Vec<f64>,
    next: usize,
}

impl JointDrive {
    /// Off, at rest, from time 0.
    pub fn new(u_max_v: f64) -> Self {
        JointDrive {
            u_max_v,
            anchor_ns: 0,
            mode: Mode::OnOff,
            on: false,
            toggles: Vec::with_capacity(ipc_types::MAX_TOGGLES),
            next: 0,
        }
    }

    /// Normalised input u ∈ [0, 1] (u = V/u_max, so on = 1) right now.
    pub fn u(&self) -> f64 {
        match self.mode {
            Mode::OnOff => f64::from(u8::from(self.on)),
            Mode::Analog { volts } => volts / self.u_max_v,
        }
    }

    /// Replaces the program at rendezvous `t_ns`. Returns the edge or analog update this
    /// causes right away, if any.
    pub fn apply(&mut self, t_ns: u64, p: &JointProgram) -> Result<Option<DriveEvent>, String> {
        let t_s = t_ns as f64 * 1e-9;
        match ProgramAction::from_u32(p.action) {
            Some(ProgramAction::Keep) => Ok(None),
            Some(ProgramAction::OnOff) => {
                validate_toggles(p.toggles())?;
                let was_on = matches!(self.mode, Mode::OnOff) && self.on;
                let was_analog = matches!(self.mode, Mode::Analog { .. });
                self.mode = Mode::OnOff;
                self.anchor_ns = t_ns;
                self.on = p.initial_on != 0;
                self.toggles.clear();
                self.toggles.extend_from_slice(p.toggles());
                self.next = 0;
                let event = if was_analog {
                    // Leaving analog drive: the switching drive takes over at its level.
                    Some(DriveEvent::Analog {
                        time_s: t_s,
                        volts: 0.0,
                    })
                } else {
                    None
                };
                Ok(if self.on != was_on {
                    Some(DriveEvent::Edge {
                        time_s: t_s,
                        on: self.on,
                    })
                } else {
                    event
                })
            }
            Some(ProgramAction::Analog) => {
                if !p.volts.is_finite() {
                    return Err(format!("analog voltage {} is not finite", p.volts));
                }
                let volts = p.volts.clamp(0.0, self.u_max_v);
                self.mode = Mode::Analog { volts };
                self.anchor_ns = t_ns;
                self.on = false;
                self.toggles.clear();
                self.next = 0;
                Ok(Some(DriveEvent::Analog { time_s: t_s, volts }))
            }
            None => Err(format!("unknown program action {}", p.action)),
        }
    }

    /// Cuts [from_ns, to_ns) into constant-input pieces, calling `piece(u, dt_s)` for each
    /// (in order) and `event` for every edge crossed. Coincident toggles that cancel cause no
    /// edge: no charge moves in zero time.
    pub fn run(
        &mut self,
        from_ns: u64,
        to_ns: u64,
        mut piece: impl FnMut(f64, f64),
        mut event: impl FnMut(DriveEvent),
    ) {
        let from = (from_ns - self.anchor_ns) as f64 * 1e-9;
        let to = (to_ns - self.anchor_ns) as f64 * 1e-9;
        let mut t = from;
        while self.next < self.toggles.len() && self.toggles[self.next] < to {
            let at = self.toggles[self.next].max(t);
            let mut flips = 0;
            while self.next < self.toggles.len() && self.toggles[self.next] <= at {
                flips += 1;
                self.next += 1;
            }
            if at > t {
                piece(self.u(), at - t);
                t = at;
            }
            if flips % 2 == 1 {
                self.on = !self.on;
                event(DriveEvent::Edge {
                    time_s: self.anchor_ns as f64 * 1e-9 + at,
                    on: self.on,
                });
            }
        }
        if to > t {
            piece(self.u(), to - t);
        }
    }
}

fn validate_toggles(t: &[f64]) -> Result<(), String> {
    for (i, v) in t.iter().enumerate() {
        if !v.is_finite() || *v < 0.0 {
            return Err(format!(
                "switching instant {i} is {v}: instants must be finite and >= 0 s"
            ));
        }
        if i > 0 && *v < t[i - 1] {
            return Err(format!(
                "switching instant {i} ({v} s) is before instant {} ({} s): instants must be non-decreasing",
                i - 1,
                t[i - 1]
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pieces(d: &mut JointDrive, from: u64, to: u64) -> (Vec<(f64, f64)>, Vec<DriveEvent>) {
        let mut p = Vec::new();
        let mut e = Vec::new();
        d.run(from, to, |u, dt| p.push((u, dt)), |ev| e.push(ev));
        (p, e)
    }

    #[test]
    fn splits_exactly_at_toggles_across_calls() {
        let mut d = JointDrive::new(20.0);
        let prog = JointProgram::on_off(false, &[0.5e-3, 0.89e-3, 1.27e-3]).unwrap();
        assert_eq!(d.apply(0, &prog).unwrap(), None);
        let (p, e) = pieces(&mut d, 0, 1_000_000);
        assert_eq!(p.len(), 3);
        assert_eq!(p[0], (0.0, 0.5e-3));
        assert_eq!(p[1].0, 1.0);
        assert!((p[1].1 - 0.39e-3).abs() < 1e-15);
        assert_eq!(e.len(), 2);
        let (p, e) = pieces(&mut d, 1_000_000, 2_000_000);
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].0, 1.0);
        assert_eq!(
            e,
            vec![DriveEvent::Edge {
                time_s: 1.27e-3,
                on: true
            }]
        );
    }

    #[test]
    fn coincident_toggles_cancel() {
        let mut d = JointDrive::new(20.0);
        let prog = JointProgram::on_off(true, &[1e-3, 1e-3]).unwrap();
        let first = d.apply(0, &prog).unwrap();
        assert_eq!(
            first,
            Some(DriveEvent::Edge {
                time_s: 0.0,
                on: true
            })
        );
        let (p, e) = pieces(&mut d, 0, 2_000_000);
        assert!(e.is_empty());
        assert!(p.iter().all(|(u, _)| *u == 1.0));
    }

    #[test]
    fn analog_is_clamped_and_reported() {
        let mut d = JointDrive::new(15.0);
        let ev = d.apply(5, &JointProgram::analog(30.0)).unwrap();
        assert_eq!(
            ev,
            Some(DriveEvent::Analog {
                time_s: 5e-9,
                volts: 15.0
            })
        );
        assert_eq!(d.u(), 1.0);
        assert!(d.apply(5, &JointProgram::analog(f64::NAN)).is_err());
    }

    #[test]
    fn decreasing_instants_are_refused() {
        let mut d = JointDrive::new(15.0);
        let prog = JointProgram::on_off(false, &[2e-3, 1e-3]).unwrap();
        assert!(d.apply(0, &prog).unwrap_err().contains("non-decreasing"));
    }
}
