//! The plant process's pure logic: the piezo joint models (`joint`), sensing, and the lockstep
//! engine that advances every leg between rendezvous (`barrier`, `engine`). The binary in
//! `src/bin/` only wires iceoryx2 to it.

pub mod bank;
pub mod barrier;
pub mod config;
pub mod disturbance;
pub mod drive;
pub mod fields;
pub mod host;
pub mod pacer;
pub mod probe;
pub mod robot;
pub mod truth;
