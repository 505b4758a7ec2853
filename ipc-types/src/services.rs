//! Service names. Every name lives under `piezogait/<run-id>/`, so two runs on one machine
//! never see each other's services.

/// The names of one run's services.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunServices {
    run_id: String,
}

impl RunServices {
    /// `run_id` must be non-empty ASCII alphanumerics, '-' or '_' (it becomes a path segment).
    pub fn new(run_id: &str) -> Result<Self, String> {
        let ok = !run_id.is_empty()
            && run_id.len() <= 64
            && run_id
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
        if ok {
            Ok(RunServices {
                run_id: run_id.to_owned(),
            })
        } else {
            Err(format!(
                "run id {run_id:?} must be 1 to 64 ASCII letters, digits, '-' or '_'"
            ))
        }
    }

    pub fn run_id(&self) -> &str {
        &self.run_id
    }

    fn name(&self, rest: &str) -> String {
        format!("piezogait/{}/{}", self.run_id, rest)
    }

    /// Plant → controller observations of one leg.
    pub fn observations(&self, leg: usize) -> String {
        self.name(&format!("leg/{leg}/obs"))
    }
    /// Controller → plant commands of one leg.
    pub fn commands(&self, leg: usize) -> String {
        self.name(&format!("leg/{leg}/cmd"))
    }
    /// Plant → monitor power-truth batches.
    pub fn power(&self) -> String {
        self.name("power")
    }
    /// Plant → monitor end-of-run counts.
    pub fn end_of_run(&self) -> String {
        self.name("end")
    }
    /// Controller process → monitor statuses.
    pub fn status(&self, proc_index: usize) -> String {
        self.name(&format!("ctl/{proc_index}/status"))
    }
    /// Event service that wakes the plant (blocking wait).
    pub fn plant_wake(&self) -> String {
        self.name("plant/wake")
    }
    /// Event service that wakes one controller process (blocking wait).
    pub fn controller_wake(&self, proc_index: usize) -> String {
        self.name(&format!("ctl/{proc_index}/wake"))
    }
    /// Event service that wakes the monitor (blocking wait).
    pub fn monitor_wake(&self) -> String {
        self.name("monitor/wake")
    }
    /// Event the monitor rings once it has read every message: publishers to the monitor
    /// stay alive until then.
    pub fn monitor_done(&self) -> String {
        self.name("monitor/done")
    }
    /// Runtime disturbance injection: a request-response service every multi-process run's
    /// plant serves, answering each injection (refusing all where the run does not allow
    /// them).
    pub fn inject(&self) -> String {
        self.name("inject")
    }
    /// Robot frames for the live view (lossy: see [`crate::frames`]).
    pub fn frames(&self) -> String {
        self.name("frames")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_namespaced_by_run() {
        let a = RunServices::new("run-a").unwrap();
        let b = RunServices::new("run-b").unwrap();
        assert_eq!(a.commands(3), "piezogait/run-a/leg/3/cmd");
        assert_ne!(a.observations(0), b.observations(0));
    }

    #[test]
    fn bad_run_ids_are_refused() {
        assert!(RunServices::new("").is_err());
        assert!(RunServices::new("a/b").is_err());
        assert!(RunServices::new("ok_1-2").is_ok());
    }
}
