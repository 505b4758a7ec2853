//! Runtime injection: disturbances `piezogait inject` sends into a running multi-process run.
//! The plant takes them at its next rendezvous and applies, hashes and logs each exactly as a
//! scheduled disturbance (so `replay` reproduces the run from `events.csv`), then rings the
//! injector's ack bell; one that is malformed or not valid for this run is logged (`tracing`
//! warning), answered on the reject bell and otherwise ignored: it must not end a run.

use ipc_types::Inject;
use ipc_types::transport::{Bell, RawReceiver};

use crate::disturbance::Disturbance;

/// The plant's end of the injection service.
pub struct InjectPorts {
    /// Not sequence-checked: several injectors may publish.
    pub receiver: Box<dyn RawReceiver<Inject>>,
    /// Rung after each injection taken.
    pub ack: Box<dyn Bell>,
    /// Rung for an injection the plant refused.
    pub reject: Box<dyn Bell>,
}

impl InjectPorts {
    /// Takes every injection that arrived, handing each valid one (for a run of `legs` legs) to
    /// `apply`, which applies it or says why not. `reconnect` first picks up injectors that
    /// appeared since (their arrival time is not reproducible anyway; the log is what replay
    /// uses).
    pub fn take(
        &mut self,
        legs: usize,
        reconnect: bool,
        mut apply: impl FnMut(Disturbance) -> Result<(), String>,
    ) {
        if reconnect {
            let _ = self.receiver.connect();
        }
        while let Ok(Some(m)) = self.receiver.try_recv() {
            let taken = checked(&m, legs).and_then(&mut apply);
            let bell = match taken {
                Ok(()) => &mut self.ack,
                Err(e) => {
                    tracing::warn!("refused an injection: {e}");
                    &mut self.reject
                }
            };
            let _ = bell.ring();
        }
    }
}

/// The disturbance `m` asks for, valid for a run of `legs` legs, or why not.
fn checked(m: &Inject, legs: usize) -> Result<Disturbance, String> {
    let d = Disturbance::from_inject(m).map_err(|e| e.to_string())?;
    d.validate("", legs)
        .map_err(|e| format!("{}: {e}", d.kind()))?;
    Ok(d)
}
