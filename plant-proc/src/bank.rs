//! The `model = "joint"` plant: independent piezo joints, one per leg (and joint slot), each a
//! true plant (3.2) driven by its own [`JointDrive`].

use crate::drive::{DriveEvent, JointDrive};
use models::joint::{JointState, TruePlant};

/// Physics the lockstep engine can advance: every joint's output between rendezvous.
pub trait PlantBody {
    fn legs(&self) -> usize;
    fn joints_per_leg(&self) -> usize;
    fn u_max_v(&self, leg: usize, joint: usize) -> f64;
    /// Advances every joint from `from_ns` to `to_ns` under `drives` (indexed
    /// `leg * joints_per_leg + joint`), reporting the edges crossed. Past `horizon_ns[leg]`
    /// nothing will observe the leg before it is reset, so its physics may be skipped (the
    /// drive still runs: its edges cost energy).
    fn advance(
        &mut self,
        from_ns: u64,
        to_ns: u64,
        drives: &mut [JointDrive],
        horizon_ns: &[u64],
        events: &mut dyn FnMut(usize, DriveEvent),
    );
    /// Noise-free output C·x of one joint now.
    fn output(&self, leg: usize, joint: usize) -> f64;
    /// Puts a leg's joints back at rest (3.8).
    fn reset_leg(&mut self, leg: usize);
    /// The robot body's pose now: position (m), quaternion [x, y, z, w], velocity (m/s);
    /// `None` for plants without a body.
    fn body_state(&self) -> Option<[f64; 10]> {
        None
    }
    /// Total mass moved (kg), for the cost of transport; `None` without a body.
    fn mass_kg(&self) -> Option<f64> {
        None
    }
    /// Physics (rigid-body) steps taken so far, for performance reports; `None` for bodies
    /// integrated exactly between instants.
    fn physics_steps(&self) -> Option<u64> {
        None
    }
    /// The `frames.csv` header when this body records frames for viewers (robot with
    /// `run.frames_hz` > 0), else `None`.
    fn frame_header(&self) -> Option<String> {
        None
    }
    /// Hands the frames captured since the last call to `sink` (one row each, oldest first;
    /// see [`crate::robot::frames`]). Frames are never part of the trajectory hash.
    fn drain_frames(&mut self, _sink: &mut dyn FnMut(&[f64])) {}
    /// Applies a disturbance now.
    fn disturb(&mut self, d: &crate::disturbance::Disturbance) -> Result<(), String> {
        Err(format!(
            "this plant has no body to apply a {:?} disturbance to",
            d.kind()
        ))
    }
}

/// Independent joints.
pub struct JointBank {
    legs: usize,
    joints_per_leg: usize,
    plants: Vec<TruePlant>,
    states: Vec<JointState>,
}

impl JointBank {
    /// `plants` indexed `leg * joints_per_leg + joint`.
    pub fn new(legs: usize, joints_per_leg: usize, plants: Vec<TruePlant>) -> Self {
        assert_eq!(plants.len(), legs * joints_per_leg);
        let states = plants.iter().map(TruePlant::rest_state).collect();
        JointBank {
            legs,
            joints_per_leg,
            plants,
            states,
        }
    }
}

impl PlantBody for JointBank {
    fn legs(&self) -> usize {
        self.legs
    }

    fn joints_per_leg(&self) -> usize {
        self.joints_per_leg
    }

    fn u_max_v(&self, leg: usize, joint: usize) -> f64 {
        self.plants[leg * self.joints_per_leg + joint].u_max_v()
    }

    fn advance(
        &mut self,
        from_ns: u64,
        to_ns: u64,
        drives: &mut [JointDrive],
        horizon_ns: &[u64],
        events: &mut dyn FnMut(usize, DriveEvent),
    ) {
        for (i, drive) in drives.iter_mut().enumerate() {
            let (plant, state) = (&self.plants[i], &mut self.states[i]);
            let mid = horizon_ns[i / self.joints_per_leg].clamp(from_ns, to_ns);
            drive.run(
                from_ns,
                mid,
                |u, dt| plant.advance(state, u, dt),
                |e| events(i, e),
            );
            drive.run(mid, to_ns, |_, _| {}, |e| events(i, e));
        }
    }

    fn output(&self, leg: usize, joint: usize) -> f64 {
        let i = leg * self.joints_per_leg + joint;
        self.plants[i].output(&self.states[i])
    }

    fn reset_leg(&mut self, leg: usize) {
        for j in 0..self.joints_per_leg {
            let i = leg * self.joints_per_leg + j;
            self.states[i].reset_to_rest();
        }
    }
}
