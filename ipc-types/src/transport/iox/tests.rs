//! Tests of the iceoryx2 adapters (local and ipc services in one process).

use super::*;
use crate::messages::{Header, Observation};
use crate::transport::{InStream, OutStream};

fn obs(t_ns: u64) -> Observation {
    Observation {
        header: Header::at(t_ns),
        leg: 0,
        kind: 2,
        iteration: 1,
        offset_ns: t_ns,
        sample_index: 0,
        n_joints: 1,
        y: [0.5; crate::MAX_JOINTS_PER_LEG],
    }
}

#[test]
fn local_service_streams_are_ordered_and_lossless() {
    let node = create_node::<local::Service>("iox-test").unwrap();
    let name = "piezogait/iox-unit-test/leg/0/obs";
    let f = open_stream::<_, Observation>(&node, name, StreamShape::LOCKSTEP).unwrap();
    let rx = IoxReceiver::new(&f, name).unwrap();
    let tx = IoxSender::new(&f, name).unwrap();
    wait_for_subscribers(&f, name, 1, Duration::from_secs(1)).unwrap();
    let mut out = OutStream::new(name, Box::new(tx));
    let mut inp = InStream::new(name, Box::new(rx));
    for t in 0..10 {
        out.send(obs(t)).unwrap();
    }
    for t in 0..10 {
        let m = inp.try_recv().unwrap().expect("message");
        assert_eq!(m.header.t_ns, t);
        assert_eq!(m.header.seq, t);
    }
    assert!(inp.try_recv().unwrap().is_none());
}

/// A slow reader makes the sender wait: ten buffers' worth, every message arrives in
/// order, none overwritten. Sender and receiver are separate nodes in separate threads,
/// as they are separate processes in a run.
#[test]
fn a_full_buffer_makes_the_sender_wait_instead_of_overwriting() {
    let name = format!("piezogait/iox-unit-test-{}/full/obs", std::process::id());
    let n = (StreamShape::LOCKSTEP.buffer * 10) as u64;
    let node = create_node::<ipc::Service>("iox-test-full-rx").unwrap();
    let f = open_stream::<_, Observation>(&node, &name, StreamShape::LOCKSTEP).unwrap();
    let mut inp = InStream::new(name.clone(), Box::new(IoxReceiver::new(&f, &name).unwrap()));
    let ready = std::sync::Barrier::new(2);
    std::thread::scope(|s| {
        s.spawn(|| {
            let node = create_node::<ipc::Service>("iox-test-full-tx").unwrap();
            let f = open_stream::<_, Observation>(&node, &name, StreamShape::LOCKSTEP).unwrap();
            let tx = IoxSender::new(&f, &name).unwrap();
            wait_for_subscribers(&f, &name, 1, Duration::from_secs(5)).unwrap();
            // Like the processes: the receiver connects once the sender exists.
            ready.wait();
            let mut out = OutStream::new(name.clone(), Box::new(tx));
            for t in 0..n {
                out.send(obs(t)).unwrap();
            }
        });
        wait_for_publishers(&f, &name, 1, Duration::from_secs(5)).unwrap();
        inp.connect().unwrap();
        ready.wait();
        let mut next = 0;
        let start = std::time::Instant::now();
        while next < n {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "stalled at {next}"
            );
            std::thread::sleep(Duration::from_micros(200));
            while let Some(m) = inp.try_recv().unwrap() {
                assert_eq!(m.header.t_ns, next);
                next += 1;
            }
        }
    });
}

/// Issue 16, defect 15: a run's stream takes exactly its one subscriber; another process's
/// is refused (before, two were allowed and a second one that never read stalled the run).
#[test]
fn a_second_subscriber_is_refused_naming_the_stream() {
    let node = create_node::<local::Service>("iox-test-refuse").unwrap();
    let name = "piezogait/iox-unit-test/refuse/obs";
    let f = open_stream::<_, Observation>(&node, name, StreamShape::LOCKSTEP).unwrap();
    let _ours = IoxReceiver::new(&f, name).unwrap();
    let e = IoxReceiver::new(&f, name)
        .err()
        .expect("a second subscriber is refused");
    let e = e.to_string();
    assert!(e.contains(name) && e.contains("refused"), "{e}");
    let _tx = IoxSender::new(&f, name).unwrap();
    let e = IoxSender::new(&f, name)
        .err()
        .expect("a second publisher is refused");
    assert!(e.to_string().contains("refused"), "{e}");
}

/// A subscriber that never reads makes a bounded send fail after its stall limit, naming
/// the stall, instead of blocking the publisher forever.
#[test]
fn a_subscriber_that_never_reads_fails_a_bounded_send() {
    let node = create_node::<local::Service>("iox-test-stall").unwrap();
    let name = "piezogait/iox-unit-test/stall/obs";
    let shape = StreamShape::LOCKSTEP.with_stall(Duration::from_millis(100));
    let f = open_stream::<_, Observation>(&node, name, shape).unwrap();
    let mut rx = IoxReceiver::new(&f, name).unwrap();
    let mut tx = IoxSender::with_stall(&f, name, shape.stall).unwrap();
    rx.connect().unwrap();
    let sent = (0..100).take_while(|t| tx.send(&obs(*t)).is_ok()).count();
    assert_eq!(sent, shape.buffer, "the buffer fills, then the send fails");
    let e = tx.send(&obs(0)).unwrap_err();
    assert!(e.contains("stalled"), "{e}");
}

#[test]
fn send_without_subscriber_fails_loudly() {
    let node = create_node::<local::Service>("iox-test-2").unwrap();
    let name = "piezogait/iox-unit-test/lonely";
    let f = open_stream::<_, Observation>(&node, name, StreamShape::LOCKSTEP).unwrap();
    let mut tx = IoxSender::new(&f, name).unwrap();
    let e = tx.send(&obs(0)).unwrap_err();
    assert!(e.contains("no subscriber"), "{e}");
}
