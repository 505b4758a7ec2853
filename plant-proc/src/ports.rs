//! The plant's ends of every stream of a run, transport-agnostic: iceoryx2 ports in the
//! plant process, crossbeam channel ports `--in-process` and in tests.

use std::collections::BTreeMap;

use ipc_types::transport::{Bell, Doorbell, InStream, OutStream};
use ipc_types::{Command, EndOfRun, Observation, PowerBatch};

use crate::inject::InjectPorts;

/// The plant's ends of every stream.
pub struct PlantPorts {
    /// Per leg.
    pub observations: Vec<OutStream<Observation>>,
    /// Per leg.
    pub commands: Vec<InStream<Command>>,
    /// Per controller process; `leg_host[leg]` indexes it.
    pub controller_bells: Vec<Box<dyn Bell>>,
    pub leg_host: Vec<usize>,
    pub doorbell: Box<dyn Doorbell>,
    pub power: OutStream<PowerBatch>,
    pub end: OutStream<EndOfRun>,
    pub monitor_bell: Box<dyn Bell>,
    /// Runtime injections (`piezogait inject`): multi-process runs only.
    pub inject: Option<InjectPorts>,
}

impl PlantPorts {
    /// Messages sent or received so far, per stream name (`summary.json.messages`).
    pub fn message_counts(&self) -> BTreeMap<String, u64> {
        let mut messages = BTreeMap::new();
        for s in &self.observations {
            messages.insert(s.name().to_owned(), s.sent());
        }
        for s in &self.commands {
            messages.insert(s.name().to_owned(), s.received());
        }
        messages.insert(self.power.name().to_owned(), self.power.sent());
        messages.insert(self.end.name().to_owned(), self.end.sent());
        messages
    }
}
