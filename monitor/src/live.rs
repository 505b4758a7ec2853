//! The live view the launcher draws while a run goes: `live.json` in the output directory,
//! average power per leg and component (display only; never part of a result).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::ledger::Ledger;

/// The live view the launcher draws: written atomically to `live.json` at most every
/// `every` of wall time (display only; never part of a result).
pub struct LiveFile {
    path: PathBuf,
    every: Duration,
    last: Option<Instant>,
}

impl LiveFile {
    pub fn new(dir: &Path) -> Self {
        LiveFile {
            path: dir.join("live.json"),
            every: Duration::from_millis(200),
            last: None,
        }
    }

    pub fn update(&mut self, ledger: &Ledger, sim_time_s: f64) {
        if self.last.is_some_and(|t| t.elapsed() < self.every) {
            return;
        }
        self.last = Some(Instant::now());
        let rows = ledger.snapshot(sim_time_s);
        let legs: Vec<serde_json::Value> = rows
            .chunks(4)
            .map(|c| {
                let mut m = serde_json::Map::new();
                m.insert("leg".into(), c[0].leg.into());
                for r in c {
                    m.insert(
                        format!("{}_uw", r.component.as_str()),
                        (r.avg_power_w * 1e6).into(),
                    );
                }
                serde_json::Value::Object(m)
            })
            .collect();
        let v = serde_json::json!({ "sim_time_s": sim_time_s, "legs": legs });
        let tmp = self.path.with_extension("json.tmp");
        if std::fs::write(&tmp, v.to_string()).is_ok() {
            let _ = std::fs::rename(&tmp, &self.path);
        }
    }
}
