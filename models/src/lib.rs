//! The science of piezogait, with no IPC and no physics engine, so that the plant, the monitor,
//! the controllers' tests and the offline analyses compute with one copy of each equation.
//!
//! - [`joint`]: the piezo joint, nominal linear model (3.1), true plant (3.2) within the bounds
//!   (3.3)/(3.4), the presets (3.31)/(3.33) and (3.58)/Table 3.2, and exact integration through
//!   every switching instant.
//! - [`noise`]: measurement noise d_v of (3.5), scaled by a fixed σ or the circuit noise (2.32).
//! - [`power`]: Chapter 2's power models, one file per component, SI units.
//! - [`seed`]: the named, seeded ChaCha8 streams every random quantity comes from.
//! - [`defaults`]: constants of the dissertation used in more than one place.
//! - [`keys`]: the row type of the scenario key tables (unit, default, range, meaning).

pub mod defaults;
pub mod joint;
pub mod keys;
pub mod noise;
pub mod power;
pub mod seed;
