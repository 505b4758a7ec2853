//! The `model = "robot"` plant: a rigid-body micro-robot (rapier3d-f64) whose leg joints follow
//! the piezo joint model (3.58), stepped in the plant's lockstep through [`PlantBody`].
//!
//! - [`params`]: [`RobotParams`], the immutable geometry, masses and solver settings.
//! - [`error`]: [`RobotError`] and the range check behind every `plant.robot.*` error.
//! - [`coupling`]: how one piezo joint becomes a rapier joint motor ([`JointCoupling`]): the
//!   exact coupling (derived from rapier's motor substep, exact at every step end) or the
//!   averaged one before it ([`CouplingKind`]), both reading the applied input's pieces.
//! - [`fidelity`]: one joint driven alone against (3.58), for the tests and `bench robot`.
//! - [`terrain`]: the ground (flat, a slope or a seeded rough heightfield; friction patches and
//!   step obstacles).
//! - [`frames`]: what a frame for viewers holds (`frames.csv`) and when frames fall.
//! - [`gait`]: per-leg phase offsets (tripod, wave, ripple).
//! - [`laws`]: the physics law suite (free fall, momentum, Coulomb, rest, free oscillation).
//! - [`body`]: [`RobotBody`], stepping and reading the world (`body/build.rs`: building it).
//!
//! Frame: SI units, y up (gravity −y), the body's long axis is x (forward +x), legs stick out
//! along ±z. Leg `i` is pair `i / 2` counted from the front, on the right (+z) for even `i`.
//!
//! [`PlantBody`]: crate::bank::PlantBody

pub mod body;
pub mod coupling;
pub mod error;
pub mod fidelity;
pub mod frames;
pub mod gait;
pub mod laws;
pub mod params;
pub mod terrain;

pub use body::{BodyPose, Momentum, RobotBody};
pub use coupling::{CouplingKind, JointCoupling, LaggedInput, LinkInertia};
pub use error::RobotError;
pub use gait::{GaitKind, phase_offsets};
pub use params::RobotParams;
pub use terrain::{TerrainKind, TerrainParams};

/// Joint slot of the lift joint (about the leg's horizontal axis).
pub const LIFT: usize = 0;
/// Joint slot of the swing joint (about the vertical).
pub const SWING: usize = 1;
/// Joints per leg.
pub const JOINTS_PER_LEG: usize = 2;
