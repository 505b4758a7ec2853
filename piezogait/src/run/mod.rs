//! One co-simulation run.

pub mod inject;
pub mod inproc;
pub mod iterations;
pub mod launch;
pub mod live;
pub mod procs;
pub mod reconverge;
pub mod robot_plots;
pub mod scenario;
pub mod shipped;
pub mod summary;
