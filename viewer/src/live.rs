//! The live forwarder (`piezogait-view live`), an independent process of a `run --view`: it
//! reads the plant's frames from the run's lossy iceoryx2 `frames` service
//! ([`ipc_types::frames`]) and logs them to a rerun viewer over gRPC. It is off the lockstep's
//! critical path: the plant never waits for it (safe overflow; the oldest unread frame is
//! lost when its buffer of [`FRAME_BUFFER`] frames is full), and nothing it does enters the
//! run's files or its hash.
//!
//! A viewer is found by probing its port first (rerun's `connect_grpc` never fails and would
//! buffer, then block, with nobody listening); if none answers and `rerun` is on PATH one is
//! spawned (its output to /dev/null: a viewer inheriting a pipe would hold it open); if
//! neither, the forwarder says so and exits, and the run goes on without a view.

use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use iceoryx2::prelude::*;
use ipc_types::frames::{FRAME_BUFFER, FrameMsg, open_frames};
use ipc_types::services::RunServices;
use plant_proc::robot::frames::FrameLayout;
use rerun::{LineStrips3D, RecordingStream, ViewCoordinates};

use crate::frame::log_frame;
use crate::scene::MM;

/// The viewer's default gRPC address (rerun's `DEFAULT_SERVER_PORT`).
pub const VIEWER_ADDR: &str = "127.0.0.1:9876";

/// How long a spawned viewer gets to open its port.
const SPAWN_WAIT: Duration = Duration::from_secs(15);

/// Whether something accepts connections at `addr`.
pub fn reachable(addr: &str) -> bool {
    addr.parse::<SocketAddr>()
        .is_ok_and(|a| TcpStream::connect_timeout(&a, Duration::from_millis(300)).is_ok())
}

/// Why there is no live view, or `None` when a viewer listens at `addr` (found or spawned).
pub fn find_viewer(addr: &str) -> Option<String> {
    if reachable(addr) {
        return None;
    }
    let spawned = Command::new("rerun")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn();
    if let Err(e) = spawned {
        return Some(format!(
            "no rerun viewer listens on {addr} and `rerun` could not be started ({e}): install \
             the viewer with `pip install rerun-sdk==0.36.3` (or start `rerun` yourself); the \
             run goes on without a live view"
        ));
    }
    let started = Instant::now();
    while started.elapsed() < SPAWN_WAIT {
        if reachable(addr) {
            return None;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    Some(format!(
        "started `rerun`, but nothing listened on {addr} within {SPAWN_WAIT:?}; the run goes on \
         without a live view"
    ))
}

/// Forwards run `run_id`'s frames (its staged directory `dir` holds `scenario.toml`) to the
/// viewer at `addr` until the plant's end-of-run marker, or until the plant has been gone
/// for `idle` (a run that failed). Returns the frames forwarded and lost.
pub fn forward(run_id: &str, dir: &Path, addr: &str, idle: Duration) -> anyhow::Result<(u64, u64)> {
    let names = RunServices::new(run_id).map_err(anyhow::Error::msg)?;
    // Subscribe before anything slow: frames sent before we connect are lost to the view.
    let node = NodeBuilder::new()
        .create::<ipc::Service>()
        .context("creating the forwarder's iceoryx2 node")?;
    let service = open_frames(&node, &names.frames()).map_err(anyhow::Error::msg)?;
    let subscriber = service
        .subscriber_builder()
        .create()
        .context("subscribing to the frames")?;
    if let Some(why) = find_viewer(addr) {
        anyhow::bail!("{why}");
    }
    let rec = rerun::RecordingStreamBuilder::new(crate::APP_ID)
        .recording_id(run_id)
        .with_blueprint(crate::layout::blueprint(true))
        .connect_grpc_opts(format!("rerun+http://{addr}/proxy"))
        .context("connecting to the viewer")?;
    rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Y_UP())?;
    let scenario = crate::record::load_scenario(dir)?;
    crate::record::log_scene(&rec, &scenario, None)?;
    let p = scenario.plant.robot_params();
    let radii = [
        (p.leg_width_m / 2.0 * MM) as f32,
        (p.foot_radius_m * MM) as f32,
    ];
    let (mut forwarded, mut lost, mut next_seq) = (0u64, 0u64, 0u64);
    let mut path: Vec<[f32; 3]> = Vec::new();
    let mut last = Instant::now();
    loop {
        let sample = subscriber.receive().context("receiving a frame")?;
        let Some(sample) = sample else {
            let plant_gone = service.dynamic_config().number_of_publishers() == 0;
            if plant_gone && last.elapsed() > idle {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
            continue;
        };
        last = Instant::now();
        let m: &FrameMsg = &sample;
        lost += m.seq.saturating_sub(next_seq);
        next_seq = m.seq + 1;
        if m.width == 0 {
            break;
        }
        let layout = FrameLayout {
            legs: m.legs as usize,
        };
        if m.row().len() != layout.width() {
            continue;
        }
        log_frame(&rec, layout, m.seq as i64, m.row(), radii)?;
        path.push([
            (m.row()[1] * MM) as f32,
            (m.row()[2] * MM) as f32,
            (m.row()[3] * MM) as f32,
        ]);
        // The path so far, now and then (it replaces the last one).
        if forwarded.is_multiple_of(50) {
            rec.log_static("world/path", &LineStrips3D::new([path.clone()]))?;
        }
        forwarded += 1;
    }
    rec.log_static("world/path", &LineStrips3D::new([path]))?;
    flush(&rec);
    Ok((forwarded, lost))
}

/// Hands what is buffered to the viewer, for at most a few seconds.
fn flush(rec: &RecordingStream) {
    if let Err(e) = rec.flush_with_timeout(Duration::from_secs(5)) {
        tracing_free_note(&format!("the viewer did not take every frame: {e}"));
    }
}

/// A note on stderr (a closed stderr is ignored).
pub fn tracing_free_note(msg: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "piezogait-view: {msg}");
}

/// The frame buffer's size, for the README and messages.
pub const BUFFERED_FRAMES: usize = FRAME_BUFFER;
