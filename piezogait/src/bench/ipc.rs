//! `piezogait bench ipc`: the lockstep's round trip (plant publishes an observation → the
//! controller's answer arrives) for both wait strategies, next to a bare iceoryx2 ping-pong of
//! the same message sizes between two processes, measured in the same run, under three
//! placements ([`Layout`]): the scheduler's default, pinned (plant / pinger on CPU 0,
//! controller / ponger and the monitor on CPU 1: `run.cpu_affinity`), and pinned + SCHED_FIFO
//! (`run.realtime_priority`, blocking waits only: a SCHED_FIFO process spinning on one of 2
//! cores starves whatever shares its core, the monitor included, for 950 ms of every second).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use hdrhistogram::Histogram;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use ipc_types::transport::iox;
use ipc_types::{Command, Header, Observation};
use serde_json::json;

use crate::run::launch::hosts::RunOptions;
use crate::run::launch::run;
use crate::say::{sayln, tellln};

/// The flags of `piezogait bench ipc`.
#[derive(Debug, Args)]
pub struct IpcArgs {
    /// Round trips per measurement (after 10% warm-up), 100..=10000000.
    #[arg(long, default_value_t = 20_000, value_parser = parse_rounds)]
    pub rounds: u64,
    /// Where to write the JSON report.
    #[arg(long, default_value = "out/bench-ipc.json")]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Quantiles {
    p50: f64,
    p99: f64,
    p999: f64,
    max: f64,
}

/// One side's measurement: its round-trip quantiles, the messages lost, and the wall time
/// per round (µs: the round trip plus whatever the pinger does between rounds; the lockstep's
/// plant integrates and records there). On a loaded host the tails are the host's
/// preemptions, and a side that spends longer per round meets more of them per round.
#[derive(Debug, Clone, Copy)]
struct Measured {
    q: Quantiles,
    lost: u64,
    wall_per_round_us: f64,
}

fn quantiles(h: &Histogram<u64>) -> Quantiles {
    let us = |v: u64| v as f64 / 1e3;
    Quantiles {
        p50: us(h.value_at_quantile(0.5)),
        p99: us(h.value_at_quantile(0.99)),
        p999: us(h.value_at_quantile(0.999)),
        max: us(h.max()),
    }
}

/// The range of `--rounds`: at 10 M round trips the slowest measurement (blocking, ~25 µs
/// each, twice) takes about ten minutes.
pub const ROUNDS: std::ops::RangeInclusive<u64> = 100..=10_000_000;

/// `--rounds`: an integer in [`ROUNDS`].
fn parse_rounds(s: &str) -> Result<u64, String> {
    let allowed = format!(
        "allowed an integer in {}..={}",
        ROUNDS.start(),
        ROUNDS.end()
    );
    match s.parse::<u64>() {
        Ok(n) if ROUNDS.contains(&n) => Ok(n),
        _ => Err(format!("{s}: {allowed}")),
    }
}

/// Where the bench's processes run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Wherever the scheduler puts them.
    Default,
    /// The plant (and the pinger) on CPU 0, the controller (the ponger) and the monitor on 1.
    Pinned,
    /// Pinned, at SCHED_FIFO priority [`FIFO_PRIORITY`], memory locked.
    PinnedFifo,
}

/// The SCHED_FIFO priority `bench ipc` asks for (low: above every normal task, below the
/// kernel's own realtime threads).
pub const FIFO_PRIORITY: u32 = 10;

impl Layout {
    pub const ALL: [Layout; 3] = [Layout::Default, Layout::Pinned, Layout::PinnedFifo];

    pub fn name(self) -> &'static str {
        match self {
            Layout::Default => "default",
            Layout::Pinned => "pinned",
            Layout::PinnedFifo => "pinned+fifo",
        }
    }

    /// (pinger CPU, ponger CPU, priority).
    fn cpus(self) -> (Option<usize>, Option<usize>, u32) {
        match self {
            Layout::Default => (None, None, 0),
            Layout::Pinned => (Some(0), Some(1), 0),
            Layout::PinnedFifo => (Some(0), Some(1), FIFO_PRIORITY),
        }
    }

    /// The run's `--set`s for this layout.
    fn sets(self) -> Vec<String> {
        let (ping, pong, rt) = self.cpus();
        let mut v = Vec::new();
        if let (Some(a), Some(b)) = (ping, pong) {
            v.push(format!("run.cpu_affinity.plant=[{a}]"));
            v.push(format!("run.cpu_affinity.controllers=[{b}]"));
            v.push(format!("run.cpu_affinity.monitor=[{b}]"));
        }
        if rt > 0 {
            v.push(format!("run.realtime_priority={rt}"));
        }
        v
    }

    /// Places the calling thread on `cpu` at `rt` (0: normal); `Err` names what was refused.
    pub fn place(cpu: Option<usize>, rt: u32) -> Result<()> {
        use ipc_types::placement::{CpuAffinity, Placement, Role};
        let p = Placement {
            cpu_affinity: CpuAffinity {
                plant: cpu.into_iter().collect(),
                ..CpuAffinity::default()
            },
            realtime_priority: rt,
        };
        let placed = p.apply(Role::Plant).map_err(anyhow::Error::msg)?;
        match placed.refused {
            Some(why) => bail!("{why}"),
            None => Ok(()),
        }
    }
}

/// `piezogait bench ipc`: both wait strategies under every layout, printed and written to
/// `--out`.
pub fn command(a: &IpcArgs) -> Result<()> {
    parse_rounds(&a.rounds.to_string()).map_err(|e| anyhow::anyhow!("--rounds {e}"))?;
    // The inner runs' progress would interleave with the table.
    crate::run::launch::live::silence();
    let host = super::Host::start();
    if let Some(w) = host.load_warning() {
        tellln!("{w}");
    }
    let cpus = host.cores;
    let mut rows = Vec::new();
    sayln!("{}", header());
    for layout in Layout::ALL {
        if layout != Layout::Default && cpus < 2 {
            sayln!(
                "{:<12} skipped: needs 2 CPUs, this machine has {cpus}",
                layout.name()
            );
            continue;
        }
        for wait in ["spin", "blocking"] {
            if layout == Layout::PinnedFifo && wait == "spin" {
                continue;
            }
            match measure(layout, wait, a.rounds) {
                Ok(row) => rows.push(row),
                // Refused realtime (no CAP_SYS_NICE): said, and the other rows still run.
                Err(e) if layout == Layout::PinnedFifo => {
                    sayln!("{:<12} {wait:<9} not measured: {e:#}", layout.name());
                    rows.push(
                        json!({"layout": layout.name(), "wait": wait, "refused": format!("{e:#}")}),
                    );
                }
                Err(e) => return Err(e),
            }
        }
    }
    let host = host.finish();
    let warning = host.load_warning();
    let report = json!({
        "host": host,
        "load_warning": warning,
        "observation_bytes": std::mem::size_of::<Observation>(),
        "command_bytes": std::mem::size_of::<Command>(),
        "rounds": a.rounds,
        "fifo_priority": FIFO_PRIORITY,
        "results": rows,
    });
    crate::staging::write_file(&a.out, &serde_json::to_vec_pretty(&report)?)?;
    if let Some(w) = warning {
        tellln!("{w}");
    }
    sayln!("wrote {}", a.out.display());
    Ok(())
}

/// The table's column header: every row is one side (bare ping-pong or lockstep) of one
/// layout and wait strategy; the lockstep row adds its ratios to the bare row above it.
pub fn header() -> String {
    format!(
        "{:<12} {:<9} {:<4} {:>9} {:>9} {:>10} {:>11} {:>13}  lockstep/bare p50, p99, p99.9; lost",
        "layout", "wait", "side", "p50 µs", "p99 µs", "p99.9 µs", "max µs", "wall/round µs"
    )
}

/// One side's row under [`header`].
fn row(layout: &str, wait: &str, side: &str, m: &Measured) -> String {
    let q = m.q;
    format!(
        "{layout:<12} {wait:<9} {side:<4} {:>9.2} {:>9.2} {:>10.2} {:>11.1} {:>13.2}",
        q.p50, q.p99, q.p999, q.max, m.wall_per_round_us
    )
}

/// One layout and wait strategy: the bare ping-pong, then the lockstep, printed.
fn measure(layout: Layout, wait: &str, rounds: u64) -> Result<serde_json::Value> {
    let spin = wait == "spin";
    // The pinger places itself: on a thread of its own, so this process keeps its CPUs.
    let bare = std::thread::scope(|s| {
        s.spawn(|| {
            let (cpu, _, rt) = layout.cpus();
            Layout::place(cpu, rt)?;
            bare_ping_pong(spin, rounds, layout)
        })
        .join()
        .map_err(|_| anyhow::anyhow!("the pinger thread panicked"))?
    })?;
    let lockstep = lockstep(wait, rounds, layout)?;
    let name = layout.name();
    let (b, l) = (bare.q, lockstep.q);
    sayln!("{}", row(name, wait, "bare", &bare));
    sayln!(
        "{}  {:.2}, {:.2}, {:.2}; lost {} (bare {})",
        row(name, wait, "lock", &lockstep),
        l.p50 / b.p50,
        l.p99 / b.p99,
        l.p999 / b.p999,
        lockstep.lost,
        bare.lost
    );
    Ok(json!({
        "layout": name,
        "wait": wait,
        "bare_us": b,
        "lockstep_us": l,
        "ratio_p50": l.p50 / b.p50,
        "ratio_p99": l.p99 / b.p99,
        "ratio_p999": l.p999 / b.p999,
        "lost_messages": lockstep.lost,
        "bare_lost_messages": bare.lost,
        "bare_wall_per_round_us": bare.wall_per_round_us,
        "lockstep_wall_per_round_us": lockstep.wall_per_round_us,
    }))
}

/// The lockstep round trip of a real run: one leg, open loop, a sample every 20 µs of
/// simulation time, so nearly every rendezvous is a sample; and the run's `lost_messages`.
fn lockstep(wait: &str, rounds: u64, layout: Layout) -> Result<Measured> {
    let per_iter: u64 = 1000;
    let iterations = rounds.div_ceil(per_iter);
    let mut sets: Vec<String> = [
        format!("run.wait={wait}"),
        format!("plant.iterations={iterations}"),
        "plant.step_period_s=0.025".into(),
        format!("controller.open_loop.sample_count={per_iter}"),
        "controller.open_loop.sample_first_ns=20000".into(),
        "controller.open_loop.sample_period_ns=20000".into(),
    ]
    .into();
    sets.extend(layout.sets());
    let s = crate::run::scenario::load("open-loop-mems", &sets)?;
    let out = crate::staging::scratch_dir("bench-ipc");
    let r = run(&s, &RunOptions::into_dir(out.clone()))?;
    let q = &r.summary["ipc_round_trip_us"];
    let get = |k: &str| q[k].as_f64().unwrap_or(f64::NAN);
    let lost = r.summary["lost_messages"].as_u64().unwrap_or(u64::MAX);
    let loop_s = r.summary["plant_loop_wall_s"].as_f64().unwrap_or(f64::NAN);
    let rendezvous = r.summary["rendezvous_count"].as_f64().unwrap_or(f64::NAN);
    let _ = std::fs::remove_dir_all(out);
    let q = Quantiles {
        p50: get("p50"),
        p99: get("p99"),
        p999: get("p999"),
        max: get("max"),
    };
    Ok(Measured {
        q,
        lost,
        wall_per_round_us: loop_s * 1e6 / rendezvous,
    })
}

type ObsFactory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, Observation, ()>;
type CmdFactory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, Command, ()>;

/// The ping-pong's services as one side opens them: its node, both streams, its own wake-up
/// event (to wait on) and its peer's (to ring).
struct Services {
    _node: Node<ipc::Service>,
    obs: ObsFactory,
    cmd: CmdFactory,
    me: iox::EventFactory<ipc::Service>,
    peer: iox::EventFactory<ipc::Service>,
}

fn services(prefix: &str, me: &str, peer: &str) -> Result<Services> {
    let node = iox::create_node::<ipc::Service>(&format!("bench-{me}"))?;
    let shape = iox::StreamShape::LOCKSTEP;
    Ok(Services {
        obs: iox::open_stream::<_, Observation>(&node, &format!("{prefix}/obs"), shape)?,
        cmd: iox::open_stream::<_, Command>(&node, &format!("{prefix}/cmd"), shape)?,
        me: iox::open_event(&node, &format!("{prefix}/{me}"))?,
        peer: iox::open_event(&node, &format!("{prefix}/{peer}"))?,
        _node: node,
    })
}

/// iceoryx2's port errors, as text.
fn port<T, E: std::fmt::Debug>(r: Result<T, E>) -> Result<T> {
    r.map_err(|e| anyhow::anyhow!("{e:?}"))
}

/// The pinger's ends: it publishes observations and receives commands.
struct Ends {
    obs: iceoryx2::port::publisher::Publisher<ipc::Service, Observation, ()>,
    cmd: iceoryx2::port::subscriber::Subscriber<ipc::Service, Command, ()>,
    wake_peer: Notifier<ipc::Service>,
    wake_me: Listener<ipc::Service>,
    services: Services,
}

fn open(prefix: &str) -> Result<Ends> {
    let sv = services(prefix, "ping", "pong")?;
    Ok(Ends {
        obs: port(sv.obs.publisher_builder().create())?,
        cmd: port(sv.cmd.subscriber_builder().create())?,
        wake_me: port(sv.me.listener_builder().create())?,
        wake_peer: port(sv.peer.notifier_builder().create())?,
        services: sv,
    })
}

/// The next echo, or None after 10 s without one (a lost message).
fn recv_cmd(e: &Ends, spin: bool) -> Result<Option<Command>> {
    let start = Instant::now();
    loop {
        if let Some(s) = e.cmd.receive().map_err(|x| anyhow::anyhow!("{x:?}"))? {
            return Ok(Some(*s));
        }
        if start.elapsed() > Duration::from_secs(10) {
            return Ok(None);
        }
        if spin {
            std::hint::spin_loop();
        } else {
            e.wake_me
                .timed_wait(|_| {}, Duration::from_millis(50))
                .map_err(|x| anyhow::anyhow!("{x:?}"))?;
        }
    }
}

fn obs_msg(i: u64) -> Observation {
    Observation {
        header: Header::at(i),
        leg: 0,
        kind: 2,
        iteration: 1,
        offset_ns: i,
        sample_index: 0,
        n_joints: 1,
        y: [0.0; ipc_types::MAX_JOINTS_PER_LEG],
    }
}

/// The pinger: publishes an Observation-sized message, waits for a Command-sized echo; the
/// quantiles and the echoes that never came or answered another message (lost).
fn bare_ping_pong(spin: bool, rounds: u64, layout: Layout) -> Result<Measured> {
    iox::quiet_logs();
    let prefix = format!(
        "piezogait/bench-{}-{}-{}",
        std::process::id(),
        u8::from(spin),
        layout as u8
    );
    let e = open(&prefix)?;
    let warm = rounds / 10;
    let exe = std::env::current_exe()?;
    let mut child = std::process::Command::new(exe)
        .args(["bench", "pong", "--prefix", &prefix, "--count"])
        .arg((rounds + warm).to_string())
        .args(if spin { vec!["--spin"] } else { vec![] })
        .args(match layout.cpus() {
            (_, Some(c), rt) => vec![format!("--cpu={c}"), format!("--rt-priority={rt}")],
            _ => vec![],
        })
        .spawn()
        .context("starting the pong process")?;
    let t0 = Instant::now();
    while e.services.obs.dynamic_config().number_of_subscribers() == 0 {
        if t0.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            bail!("the pong process never connected");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut h = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3)?;
    let mut lost = 0;
    let mut measured_from = Instant::now();
    for i in 0..rounds + warm {
        if i == warm {
            measured_from = Instant::now();
        }
        let start = Instant::now();
        e.obs
            .send_copy(obs_msg(i))
            .map_err(|x| anyhow::anyhow!("{x:?}"))?;
        if !spin {
            e.wake_peer.notify().map_err(|x| anyhow::anyhow!("{x:?}"))?;
        }
        let Some(c) = recv_cmd(&e, spin)? else {
            let _ = child.kill();
            let _ = child.wait();
            bail!("message {i} of the bare ping-pong was lost: no echo within 10 s");
        };
        lost += u64::from(c.header.t_ns != i);
        if i >= warm {
            h.saturating_record(start.elapsed().as_nanos() as u64);
        }
    }
    let wall_per_round_us = measured_from.elapsed().as_secs_f64() * 1e6 / rounds as f64;
    let status = child.wait()?;
    if !status.success() {
        bail!("the pong process failed: {status}");
    }
    Ok(Measured {
        q: quantiles(&h),
        lost,
        wall_per_round_us,
    })
}

/// The echo side: answers every Observation with a Command.
pub fn pong(prefix: &str, spin: bool, count: u64) -> Result<()> {
    iox::quiet_logs();
    let sv = services(prefix, "pong", "ping")?;
    let sub = port(sv.obs.subscriber_builder().create())?;
    let publ = port(sv.cmd.publisher_builder().create())?;
    let listener = port(sv.me.listener_builder().create())?;
    let notifier = port(sv.peer.notifier_builder().create())?;
    iox::wait_for_subscribers(&sv.cmd, "bench cmd", 1, Duration::from_secs(10))?;
    let mut answered = 0;
    while answered < count {
        match sub.receive().map_err(|e| anyhow::anyhow!("{e:?}"))? {
            Some(s) => {
                let o: Observation = *s;
                publ.send_copy(Command::keep(0, 1, o.header.t_ns, o.header.seq))
                    .map_err(|e| anyhow::anyhow!("{e:?}"))?;
                if !spin {
                    notifier.notify().map_err(|e| anyhow::anyhow!("{e:?}"))?;
                }
                answered += 1;
            }
            None if spin => std::hint::spin_loop(),
            None => {
                listener
                    .timed_wait(|_| {}, Duration::from_millis(50))
                    .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            }
        }
    }
    Ok(())
}
