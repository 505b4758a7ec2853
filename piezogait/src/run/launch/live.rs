//! The launcher's view of a running co-simulation: on a terminal, a progress bar in
//! simulation time and a refreshing table of average power per leg and component (from the
//! monitor's `live.json`); otherwise a plain log line every few seconds.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// Whether runs of this process show no live view: a command that prints its own table
/// over many inner runs (`bench`) sets it, so their progress lines do not land in the table.
static SILENT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// From now on, runs of this process show no progress bar and print no progress line.
pub fn silence() {
    SILENT.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// The live view of one run (its output directory's `live.json`).
pub struct Viewer {
    file: PathBuf,
    total_s: f64,
    bar: Option<ProgressBar>,
    last: Instant,
    every: Duration,
}

impl Viewer {
    /// A view of the run writing into `dir`, `total_s` simulated seconds long.
    pub fn new(dir: &std::path::Path, total_s: f64) -> Self {
        let silent = SILENT.load(std::sync::atomic::Ordering::Relaxed);
        let tty = std::io::stderr().is_terminal() && !silent;
        let bar = tty.then(|| {
            let b = ProgressBar::new((total_s * 1e3).ceil() as u64);
            b.set_style(
                ProgressStyle::with_template(
                    "{spinner} sim {pos}/{len} ms [{bar:30}] {elapsed_precise} (eta {eta})\n{msg}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        Viewer {
            file: dir.join("live.json"),
            total_s,
            bar,
            last: Instant::now(),
            every: if tty {
                Duration::from_millis(200)
            } else {
                Duration::from_secs(5)
            },
        }
    }

    /// Refreshes the view if it is due (every 200 ms on a terminal, 5 s otherwise).
    pub fn tick(&mut self) {
        if SILENT.load(std::sync::atomic::Ordering::Relaxed) || self.last.elapsed() < self.every {
            return;
        }
        self.last = Instant::now();
        let Some(v) = std::fs::read_to_string(&self.file)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        else {
            return;
        };
        let t = v["sim_time_s"].as_f64().unwrap_or(0.0);
        let legs = v["legs"].as_array().cloned().unwrap_or_default();
        let f = |l: &serde_json::Value, k: &str| l[k].as_f64().unwrap_or(0.0);
        match &self.bar {
            Some(b) => {
                let mut msg =
                    String::from("  leg   sensing µW   driving µW  actuator µW     total µW");
                for l in legs.iter().take(24) {
                    msg.push_str(&format!(
                        "\n  {:>3} {:>12.1} {:>12.2} {:>12.2} {:>12.1}",
                        l["leg"],
                        f(l, "sensing_uw"),
                        f(l, "driving_uw"),
                        f(l, "actuator_uw"),
                        f(l, "total_uw")
                    ));
                }
                b.set_position((t * 1e3) as u64);
                b.set_message(msg);
            }
            None => {
                let total: f64 = legs.iter().map(|l| f(l, "total_uw")).sum();
                // A closed stderr (e.g. a reader that went away) must not end the run.
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr(),
                    "piezogait: sim {t:.3} / {:.3} s ({:.0}%), average power {total:.1} µW",
                    self.total_s,
                    100.0 * t / self.total_s.max(1e-12)
                );
            }
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
