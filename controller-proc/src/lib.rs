//! The controller process's pure logic: HA (§3.3), SAA (§3.4), LQG and PWM (§5.1) and the
//! open-loop prober, all behind [`api::JointController`]. The binary in `src/bin/` only wires
//! iceoryx2 to it.
//!
//! Every controller keeps an immutable parameter struct (serde, validated in one place, see
//! [`config`]) apart from its mutable state, reads no clock and uses no global RNG: the same
//! inputs give bit-identical outputs.

pub mod api;
pub mod config;
pub mod ha;
pub mod host;
pub mod lqg;
pub mod open_loop;
pub mod pwm;
pub mod riccati;
pub mod saa;
pub mod sensing_off;
pub mod shell;
pub mod spsa;
