//! The live view's stream (issue 13): the plant's robot frames (`plant_proc::robot::frames`)
//! for the forwarder process (`piezogait-view live`), which passes them on to a rerun viewer.
//!
//! Unlike every lockstep stream this one is **lossy for the plant**: its service has iceoryx2's
//! safe overflow on (a full subscriber buffer loses its oldest frame, the publisher never
//! waits) and a frame that cannot be loaned is dropped. A stuck or slow forwarder therefore
//! costs frames in the live view only, never a wait in the lockstep, and nothing here enters
//! the trajectory hash or the run's files.

use iceoryx2::prelude::*;

use iceoryx2::node::Node;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

use crate::capacity::MAX_LEGS;

/// Values of the widest frame: time, body pose (7), and 19 per leg.
pub const MAX_FRAME_VALUES: usize = 8 + 19 * MAX_LEGS;

/// Frames the forwarder's buffer holds before the oldest is overwritten.
pub const FRAME_BUFFER: usize = 256;

/// One frame; `width` values of `values` are used. `width == 0` marks the end of the run.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("piezogait::FrameMsg")]
pub struct FrameMsg {
    /// Frames the plant offered before this one (gaps are frames the view lost).
    pub seq: u64,
    pub width: u32,
    pub legs: u32,
    pub values: [f64; MAX_FRAME_VALUES],
}

impl FrameMsg {
    /// The frame of `row` (`legs` legs; at most [`MAX_FRAME_VALUES`] values, the rest cut).
    pub fn new(seq: u64, legs: usize, row: &[f64]) -> Self {
        let n = row.len().min(MAX_FRAME_VALUES);
        let mut values = [0.0; MAX_FRAME_VALUES];
        values[..n].copy_from_slice(&row[..n]);
        FrameMsg {
            seq,
            width: n as u32,
            legs: legs as u32,
            values,
        }
    }

    /// The end-of-run marker.
    pub fn end(seq: u64) -> Self {
        FrameMsg {
            seq,
            width: 0,
            legs: 0,
            values: [0.0; MAX_FRAME_VALUES],
        }
    }

    pub fn row(&self) -> &[f64] {
        &self.values[..self.width as usize]
    }
}

/// Opens (or creates) a run's lossy frame service `name` (both ends call this, so both agree
/// on its settings): safe overflow on, no history, one publisher and one subscriber.
pub fn open_frames<S: Service>(
    node: &Node<S>,
    name: &str,
) -> Result<PortFactory<S, FrameMsg, ()>, String> {
    let fail = |e: &dyn std::fmt::Debug| format!("{name}: {e:?}");
    let service_name = ServiceName::new(name).map_err(|e| fail(&e))?;
    node.service_builder(&service_name)
        .publish_subscribe::<FrameMsg>()
        .enable_safe_overflow(true)
        .history_size(0)
        .subscriber_max_buffer_size(FRAME_BUFFER)
        .max_publishers(1)
        .max_subscribers(1)
        .open_or_create()
        .map_err(|e| fail(&e))
}
