//! The monitor side of the run ([`run`]): drains the plant's power-truth stream and the
//! controllers' status streams into the [`Ledger`], and proves at the end that it received
//! every message the peers say they sent. Transport agnostic, like the other shells.

use std::collections::BTreeMap;
use std::time::Duration;

use ipc_types::transport::{Bell, Doorbell, InStream, Patience, TransportError, WaitMode, ring};
use ipc_types::{ControllerStatus, EndOfRun, PowerBatch, PowerEventKind};

use crate::ledger::{Ledger, PowerReport, PowerRow};
use ipc_types::record::WriteError;

pub struct MonitorPorts {
    pub power: InStream<PowerBatch>,
    pub end: InStream<EndOfRun>,
    /// One per controller process.
    pub statuses: Vec<InStream<ControllerStatus>>,
    pub doorbell: Box<dyn Doorbell>,
    /// Rung once every message is read: the publishers may go (an iceoryx2 publisher's
    /// unread samples go away with it).
    pub done: Box<dyn Bell>,
}

/// Optional live view: called after every batch with the ledger and the latest sim time.
pub type LiveView<'a> = &'a mut dyn FnMut(&Ledger, f64);

/// Where the `power.csv` rows go as they are made (one snapshot per iteration end).
pub type RowSink<'a> = &'a mut dyn FnMut(&[PowerRow]) -> Result<(), WriteError>;

pub struct MonitorOutcome {
    pub report: PowerReport,
    /// Received per stream name.
    pub received: BTreeMap<String, u64>,
    /// Messages the senders say they sent but that never arrived (must be 0).
    pub lost_messages: u64,
    pub end: EndOfRun,
    /// Controller statuses received (not counting the final ones).
    pub statuses: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("stream {stream}: {detail}")]
    Count { stream: String, detail: String },
    #[error(transparent)]
    Record(#[from] WriteError),
}

/// What the monitor has taken in so far (constant size: rows leave through the sink).
struct Intake<'a> {
    ledger: Ledger,
    end: Option<EndOfRun>,
    /// Per controller process: the count its final status announced.
    finals: Vec<Option<u64>>,
    statuses: u64,
    rows: RowSink<'a>,
    events: u64,
    now_s: f64,
}

/// Runs until the plant's end-of-run and every controller's final status have arrived, then
/// rings `ports.done`; the `power.csv` rows go to `rows` as they are made.
pub fn run(
    ledger: Ledger,
    ports: &mut MonitorPorts,
    wait: WaitMode,
    timeout: Duration,
    mut live: Option<LiveView>,
    rows: RowSink,
) -> Result<MonitorOutcome, MonitorError> {
    let mut intake = Intake {
        ledger,
        end: None,
        finals: vec![None; ports.statuses.len()],
        statuses: 0,
        rows,
        events: 0,
        now_s: 0.0,
    };
    let mut patience = Patience::new(wait, timeout);
    loop {
        let mut progressed = false;
        while let Some(b) = ports.power.try_recv()? {
            progressed = true;
            intake.power(&b, ports.power.name())?;
            if let Some(v) = live.as_mut() {
                v(&intake.ledger, intake.now_s);
            }
        }
        for (i, s) in ports.statuses.iter_mut().enumerate() {
            while let Some(st) = s.try_recv()? {
                progressed = true;
                if st.is_final != 0 {
                    intake.finals[i] = Some(st.sent);
                } else {
                    intake.statuses += 1;
                }
            }
        }
        if intake.end.is_none() {
            intake.end = ports.end.try_recv()?;
            progressed |= intake.end.is_some();
        }
        if let Some(e) = intake.end
            && intake.finals.iter().all(Option::is_some)
            && ports.power.received() >= e.power_batches
        {
            let outcome = finish(intake, ports, e)?;
            ring(ports.done.as_mut(), "monitor done")?;
            return Ok(outcome);
        }
        let what = "the plant's power stream or end of run";
        patience.after_pass(progressed, ports.doorbell.as_mut(), what, "monitor wake")?;
    }
}

impl Intake<'_> {
    /// Charges every event of one power batch from `stream`.
    fn power(&mut self, b: &PowerBatch, stream: &str) -> Result<(), MonitorError> {
        for e in b.events() {
            self.events += 1;
            let (l, j, t) = (e.leg as usize, e.joint as usize, e.time_s);
            self.now_s = t;
            let ledger = &mut self.ledger;
            match PowerEventKind::from_u32(e.kind) {
                Some(PowerEventKind::Edge) => ledger.on_edge(l, j, t, e.value != 0.0),
                Some(PowerEventKind::Analog) => ledger.on_analog(l, j, t, e.value),
                Some(PowerEventKind::Sample) => ledger.on_sample(l, j, t, e.value),
                Some(PowerEventKind::IterationEnd) => {
                    ledger.on_iteration_end(l, e.value as u64, t);
                    (self.rows)(&ledger.snapshot(t))?;
                }
                None => {
                    return Err(MonitorError::Count {
                        stream: stream.to_owned(),
                        detail: format!("unknown power event kind {}", e.kind),
                    });
                }
            }
        }
        Ok(())
    }
}

fn finish(
    intake: Intake,
    ports: &MonitorPorts,
    end: EndOfRun,
) -> Result<MonitorOutcome, MonitorError> {
    let mut received = BTreeMap::new();
    let mut lost = 0u64;
    let mut tally = |name: &str, got: u64, sent: u64| {
        received.insert(name.to_owned(), got);
        lost += sent.saturating_sub(got);
    };
    tally(
        ports.power.name(),
        ports.power.received(),
        end.power_batches,
    );
    tally(ports.end.name(), ports.end.received(), 1);
    for (s, f) in ports.statuses.iter().zip(&intake.finals) {
        // The final status itself is not counted in `sent`.
        let sent = f.unwrap_or(0) + 1;
        tally(s.name(), s.received(), sent);
    }
    if intake.events != end.power_events {
        return Err(MonitorError::Count {
            stream: ports.power.name().to_owned(),
            detail: format!(
                "received {} power events but the plant sent {}",
                intake.events, end.power_events
            ),
        });
    }
    // Dividing by 1e9 rounds once, so a scenario's 2.01 s reads 2.01 in summary.json; the
    // product with 1e-9 (itself inexact) gave 2.0100000000000002 (issue 25, item 15).
    let report = intake.ledger.finish(end.header.t_ns as f64 / 1e9);
    Ok(MonitorOutcome {
        report,
        received,
        lost_messages: lost,
        end,
        statuses: intake.statuses,
    })
}
