//! Everything two piezogait processes must agree on: the fixed-size lockstep messages, the
//! service names (namespaced by run id), the capacities, the protocol version, and the
//! transport adapters that carry the messages over iceoryx2 shared memory (multi-process) or
//! crossbeam channels (`--in-process`), behind one small interface so the same lockstep logic
//! runs over both.

pub mod capacity;
pub mod hash;
pub mod messages;
pub mod run;

pub mod services;
pub mod transport;

pub use capacity::*;
pub use messages::*;

/// Version of the wire protocol. Every message carries it; a receiver refuses a message of
/// another version with an error naming the stream and both versions.
pub const PROTOCOL_VERSION: u32 = 1;
