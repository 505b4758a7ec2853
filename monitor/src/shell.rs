//! The monitor side of the run: drains the plant's power-truth stream and the controllers'
//! status streams into the [`Ledger`], and proves at the end that it received every message
//! the peers say they sent. Transport agnostic, like the other shells.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use ipc_types::transport::{Doorbell, InStream, TransportError, WaitMode, idle};
use ipc_types::{ControllerStatus, EndOfRun, PowerBatch, PowerEventKind};

use crate::ledger::{Ledger, PowerReport, PowerRow};

pub struct MonitorPorts {
    pub power: InStream<PowerBatch>,
    pub end: InStream<EndOfRun>,
    /// One per controller process.
    pub statuses: Vec<InStream<ControllerStatus>>,
    pub doorbell: Box<dyn Doorbell>,
}

/// Optional live view: called after every batch with the ledger and the latest sim time.
pub type LiveView<'a> = &'a mut dyn FnMut(&Ledger, f64);

pub struct MonitorOutcome {
    pub report: PowerReport,
    /// Received per stream name.
    pub received: BTreeMap<String, u64>,
    /// Messages the senders say they sent but that never arrived (must be 0).
    pub lost_messages: u64,
    pub end: EndOfRun,
    pub statuses: Vec<ControllerStatus>,
    /// power.csv rows, one snapshot per iteration end.
    pub rows: Vec<PowerRow>,
}

#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("stream {stream}: {detail}")]
    Count { stream: String, detail: String },
}

/// Runs until the plant's end-of-run and every controller's final status have arrived.
pub fn monitor(
    mut ledger: Ledger,
    ports: &mut MonitorPorts,
    wait: WaitMode,
    timeout: Duration,
    live: Option<LiveView>,
) -> Result<MonitorOutcome, MonitorError> {
    let mut live = live;
    let mut end: Option<EndOfRun> = None;
    let mut finals: Vec<Option<u64>> = vec![None; ports.statuses.len()];
    let mut statuses = Vec::new();
    let mut rows = Vec::new();
    let mut events = 0u64;
    let mut last = Instant::now();
    let mut now_s = 0.0;
    loop {
        let mut progressed = false;
        while let Some(b) = ports.power.try_recv()? {
            progressed = true;
            for e in b.events() {
                events += 1;
                let (l, j, t) = (e.leg as usize, e.joint as usize, e.time_s);
                now_s = t;
                match PowerEventKind::from_u32(e.kind) {
                    Some(PowerEventKind::Edge) => ledger.on_edge(l, j, t, e.value != 0.0),
                    Some(PowerEventKind::Analog) => ledger.on_analog(l, j, t, e.value),
                    Some(PowerEventKind::Sample) => ledger.on_sample(l, j, t, e.value),
                    Some(PowerEventKind::IterationEnd) => {
                        ledger.on_iteration_end(l, e.value as u64, t);
                        rows.extend(ledger.snapshot(t));
                    }
                    None => {
                        return Err(MonitorError::Count {
                            stream: ports.power.name().to_owned(),
                            detail: format!("unknown power event kind {}", e.kind),
                        });
                    }
                }
            }
            if let Some(v) = live.as_mut() {
                v(&ledger, now_s);
            }
        }
        for (i, s) in ports.statuses.iter_mut().enumerate() {
            while let Some(st) = s.try_recv()? {
                progressed = true;
                if st.is_final != 0 {
                    finals[i] = Some(st.sent);
                } else {
                    statuses.push(st);
                }
            }
        }
        if end.is_none() {
            end = ports.end.try_recv()?;
            progressed |= end.is_some();
        }
        if let Some(e) = end
            && finals.iter().all(Option::is_some)
            && ports.power.received() >= e.power_batches
        {
            return finish(ledger, ports, e, &finals, events, statuses, rows);
        }
        if progressed {
            last = Instant::now();
            continue;
        }
        let waited = last.elapsed();
        if waited > timeout {
            return Err(TransportError::Timeout {
                what: "the plant's power stream or end of run".into(),
                waited,
            }
            .into());
        }
        idle(
            ports.doorbell.as_mut(),
            wait,
            timeout - waited,
            "monitor wake",
        )?;
    }
}

fn finish(
    ledger: Ledger,
    ports: &MonitorPorts,
    end: EndOfRun,
    finals: &[Option<u64>],
    events: u64,
    statuses: Vec<ControllerStatus>,
    rows: Vec<PowerRow>,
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
    for (s, f) in ports.statuses.iter().zip(finals) {
        // The final status itself is not counted in `sent`.
        let sent = f.unwrap_or(0) + 1;
        tally(s.name(), s.received(), sent);
    }
    if events != end.power_events {
        return Err(MonitorError::Count {
            stream: ports.power.name().to_owned(),
            detail: format!(
                "received {events} power events but the plant sent {}",
                end.power_events
            ),
        });
    }
    let report = ledger.finish(end.header.t_ns as f64 * 1e-9);
    Ok(MonitorOutcome {
        report,
        received,
        lost_messages: lost,
        end,
        statuses,
        rows,
    })
}
