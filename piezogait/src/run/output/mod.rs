//! What a run leaves in its directory: [`summary`] (`summary.json` merged from what every
//! process wrote), [`reconverge`] (the robot's convergence and re-convergence after
//! disturbances), [`iterations`] (the merged `iterations.csv`), [`robot_plots`] and
//! [`joint_plots`], and [`written`] (the files a run wrote, as `run` lists them).

pub mod iterations;
pub mod joint_plots;
pub mod reconverge;
pub mod robot_plots;
pub mod summary;
pub mod written;
