//! Everything two piezogait processes must agree on: the fixed-size lockstep messages, the
//! service names (namespaced by run id), the capacities, the protocol version, and the
//! transport adapters that carry the messages over iceoryx2 shared memory (multi-process) or
//! crossbeam channels (`--in-process`), behind one small interface so the same lockstep logic
//! runs over both.
//!
//! - [`messages`]: the `#[repr(C)]` messages (observation, command, power batch, status, end
//!   of run, injection) and their header.
//! - [`capacity`]: the fixed capacities of the messages and the check that names them.
//! - [`frames`]: the live view's lossy frame stream (robot frames for `piezogait-view live`).
//! - [`services`]: the service names of one run.
//! - [`hash`]: the trajectory hash.
//! - [`record`]: CSV files written row by row as a run goes, and the error naming a file
//!   that could not be written.
//! - [`placement`]: where a role process runs (CPU affinity, SCHED_FIFO), applied by itself.
//! - [`run`]: what every process of a run is started with ([`run::RunParams`]) and the shared
//!   start of the role binaries ([`run::role_main`], [`run::load_host`]).
//! - [`transport`]: streams, bells and doorbells, and wait loops; `transport::iox` (iceoryx2)
//!   and `transport::channel` (crossbeam) implement them.

pub mod capacity;
pub mod columns;
pub mod frames;
pub mod hash;
pub mod messages;
pub mod placement;
pub mod record;
pub mod run;

pub mod services;
pub mod transport;

pub use capacity::*;
pub use messages::*;

/// Version of the wire protocol. Every message carries it; a receiver refuses a message of
/// another version with an error naming the stream and both versions. 2: injections are
/// requests with an id, each answered by an `InjectReply` (issue 23).
pub const PROTOCOL_VERSION: u32 = 2;
