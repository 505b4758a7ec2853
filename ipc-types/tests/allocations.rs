//! The lockstep's transport allocates nothing per message of its own (issue 15, point 4): a 3.2 KB
//! command loaned, filled in place and sent ([`OutStream::send_with`]), read where it lies
//! ([`InStream::try_recv_with`]), empty polls, and the small observation's copying paths, over
//! iceoryx2 between two nodes and over the in-process channels. Counted with a counting
//! global allocator on this thread only.

use std::time::Duration;

use iceoryx2::prelude::ipc;
use ipc_types::transport::iox::{self, IoxReceiver, IoxSender, StreamShape};
use ipc_types::transport::{InStream, OutStream, TransportError, channel};
use ipc_types::{Command, Header, MAX_JOINTS_PER_LEG, Observation};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

/// Allocations on this thread while `f` runs.
fn allocations(f: impl FnOnce()) -> u64 {
    alloc_count::counted(f).1
}

fn obs(t_ns: u64) -> Observation {
    Observation {
        header: Header::at(t_ns),
        leg: 0,
        kind: 2,
        iteration: 1,
        offset_ns: t_ns,
        sample_index: 0,
        n_joints: 1,
        y: [0.25; MAX_JOINTS_PER_LEG],
    }
}

/// `rounds` lockstep round trips over the four streams: an observation out by copy, polled
/// once empty and received by copy; a command built in place from `base` (two switching
/// instants) and read where it lies. Every message is checked, so nothing is skipped.
fn round_trips(
    rounds: u64,
    o: (&mut OutStream<Observation>, &mut InStream<Observation>),
    c: (&mut OutStream<Command>, &mut InStream<Command>),
) {
    let base = Command::keep(0, 1, 0, 0);
    for t in 0..rounds {
        assert!(o.1.try_recv().unwrap().is_none());
        o.0.send(obs(t)).unwrap();
        let seen = o.1.try_recv().unwrap().expect("the observation");
        assert!(c.1.try_recv_with(|_| ()).unwrap().is_none());
        c.0.send_with(&base, |m| {
            m.header.t_ns = seen.header.t_ns;
            m.joints[0].n_toggles = 2;
            m.joints[0].toggles_s[..2].copy_from_slice(&[1e-3, 2e-3]);
            Ok::<_, TransportError>(())
        })
        .unwrap();
        let read =
            c.1.try_recv_with(|m| (m.header.t_ns, m.joints[0].toggles().len()));
        assert_eq!(read.unwrap(), Some((t, 2)));
    }
}

#[test]
fn iceoryx2_round_trips_allocate_nothing_per_message() {
    iox::quiet_logs();
    let run = format!("piezogait/alloc-unit-{}", std::process::id());
    let (plant, ctl) = (
        iox::create_node::<ipc::Service>("alloc-plant").unwrap(),
        iox::create_node::<ipc::Service>("alloc-controller").unwrap(),
    );
    let shape = StreamShape::LOCKSTEP;
    let (on, cn) = (format!("{run}/obs"), format!("{run}/cmd"));
    let of = iox::open_stream::<_, Observation>(&plant, &on, shape).unwrap();
    let cf = iox::open_stream::<_, Command>(&ctl, &cn, shape).unwrap();
    let mut orx = InStream::new(&on, Box::new(IoxReceiver::new(&of, &on).unwrap()));
    let mut crx = InStream::new(&cn, Box::new(IoxReceiver::new(&cf, &cn).unwrap()));
    let mut otx = OutStream::new(&on, Box::new(IoxSender::new(&of, &on).unwrap()));
    let mut ctx = OutStream::new(&cn, Box::new(IoxSender::new(&cf, &cn).unwrap()));
    iox::wait_for_subscribers(&of, &on, 1, Duration::from_secs(5)).unwrap();
    iox::wait_for_subscribers(&cf, &cn, 1, Duration::from_secs(5)).unwrap();
    // Warm-up: connections and the ports' pools settle.
    round_trips(100, (&mut otx, &mut orx), (&mut ctx, &mut crx));
    let n = allocations(|| round_trips(2000, (&mut otx, &mut orx), (&mut ctx, &mut crx)));
    // iceoryx2 0.10's publisher itself allocates once per send (measured: `send_copy` and a
    // loan alike, nothing on receive); the adapters add nothing to that.
    let sends = 2 * 2000;
    assert!(
        n <= sends,
        "2000 round trips over iceoryx2 allocated {n} times (iceoryx2: {sends})"
    );
}

#[test]
fn channel_round_trips_allocate_nothing_per_message() {
    let (ot, or) = channel::pair::<Observation>(16);
    let (ct, cr) = channel::pair::<Command>(16);
    let mut otx = OutStream::new("obs", Box::new(ot));
    let mut orx = InStream::new("obs", Box::new(or));
    let mut ctx = OutStream::new("cmd", Box::new(ct));
    let mut crx = InStream::new("cmd", Box::new(cr));
    round_trips(100, (&mut otx, &mut orx), (&mut ctx, &mut crx));
    let n = allocations(|| round_trips(2000, (&mut otx, &mut orx), (&mut ctx, &mut crx)));
    assert_eq!(n, 0, "2000 round trips over channels allocated {n} times");
}

/// A fill that fails sends nothing and uses no sequence number: the next message is the
/// stream's next, and the reader sees no gap.
#[test]
fn a_failed_fill_sends_nothing() {
    let (ct, cr) = channel::pair::<Command>(16);
    let mut ctx = OutStream::new("cmd", Box::new(ct));
    let mut crx = InStream::new("cmd", Box::new(cr));
    let base = Command::keep(0, 1, 0, 0);
    let refused = ctx.send_with(&base, |_| {
        Err(TransportError::Disconnected {
            stream: "why".into(),
        })
    });
    assert!(matches!(refused, Err(TransportError::Disconnected { .. })));
    assert_eq!(ctx.sent(), 0);
    assert!(crx.try_recv_with(|_| ()).unwrap().is_none());
    let seq = ctx
        .send_with(&base, |m| {
            m.header.t_ns = 7;
            Ok::<_, TransportError>(())
        })
        .unwrap();
    assert_eq!(seq, 0);
    let got = crx
        .try_recv_with(|m| (m.header.seq, m.header.t_ns))
        .unwrap();
    assert_eq!(got, Some((0, 7)));
}
