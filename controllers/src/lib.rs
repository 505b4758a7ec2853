//! The joint controllers as pure logic: HA (§3.3), SAA (§3.4), LQG and PWM (§5.1) and the
//! open-loop prober, all behind [`api::JointController`]. `controller-proc` hosts them in a
//! process (or a thread) and speaks the lockstep protocol for them; the offline analyses drive
//! them directly.
//!
//! Every controller keeps an immutable parameter struct (serde, validated in one place, see
//! [`fields`]) apart from its mutable state, reads no clock and uses no global RNG: the same
//! inputs give bit-identical outputs.
//!
//! - [`api`]: the trait, programs, sample plans and iteration reports.
//! - [`config`]: the `[controller]` table (its key rows, [`config::CONTROLLER`]),
//!   [`config::ControllerConfig::build`] and the [`config::REGISTRY`] of kinds; [`kind`]: the
//!   hooks of one kind ([`kind::ControllerParams`]), implemented in each kind's module;
//!   [`table`]: the static description of a kind's tables, whose rows are in [`keys`].
//!   Modules import only downwards: `api`, `table` and `keys` at the bottom, the kinds above
//!   them, `config` (the registry) on top.
//! - [`ha`] (3.18)–(3.20); [`saa`] (3.40)–(3.46) with the SPSA update in [`spsa`];
//!   [`lqg`] with the Riccati solver [`riccati`]; [`pwm`]; [`open_loop`];
//!   [`sensing_off`], the §5.1 policy that stops measuring once converged; [`external`], a
//!   program of the user's.

pub mod api;
pub mod config;
pub mod external;
pub mod fields;
pub mod ha;
pub mod keys;
pub mod kind;
pub mod lqg;
pub mod open_loop;
pub mod pwm;
pub mod riccati;
pub mod saa;
pub mod sensing_off;
pub mod spsa;
pub mod table;
