//! The ground as rapier colliders, and the friction every contact with it gets.
//!
//! Friction: rapier gives a contact the combination of its two colliders' coefficients
//! (by default their average), so a foot of 0.8 on ground of 0.3 would slide at 0.55. The
//! ground colliders use `CoefficientCombineRule::Max` (which outranks the robot's default
//! `Average`) and the robot's colliders have friction 0, so max(ground, 0) = the ground's
//! coefficient is exactly the contact's. Friction patches override that per contact manifold
//! through [`FrictionMap`], a contact-modification hook, by where the contact is. The hook is
//! switched on only once there is a patch: hooked pairs are never recycled by rapier (its
//! contact recycling skips the narrow phase for pairs that barely moved), so plain ground
//! keeps that speed-up and its exact trajectories.

use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;

use super::rough::RoughField;
use super::{FrictionPatch, TerrainKind, TerrainParams};

/// Thickness of the solid under every ground surface (m): far more than any foot sinks.
const BASE_M: f64 = 2e-3;

/// The friction of the ground by place: the base coefficient (held by the colliders) and the
/// patches on top (applied by the hook).
#[derive(Debug, Clone)]
pub struct FrictionMap {
    /// World → ground frame (the inverse of the slope's tilt).
    to_ground: Rotation,
    patches: Vec<FrictionPatch>,
}

impl FrictionMap {
    /// The patch friction at ground-frame (x, z), if a patch covers it (the last one wins).
    pub fn patch_friction(&self, x: f64, z: f64) -> Option<f64> {
        self.patches
            .iter()
            .rev()
            .find(|p| p.contains(x, z))
            .map(|p| p.friction)
    }

    pub fn patches(&self) -> &[FrictionPatch] {
        &self.patches
    }
}

impl PhysicsHooks for FrictionMap {
    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        // The ground's colliders are the only ones without a rigid body.
        let ground_first = ctx.rigid_body1.is_none();
        let Some(m) = ctx.rigid_mut() else {
            return;
        };
        let n = m.solver_contacts.len();
        if n == 0 {
            return;
        }
        // The manifold has one coefficient: take it at the mean of its contact points on the
        // ground (one point for a foot).
        let sum = m.solver_contacts.iter().fold(Vector::ZERO, |s, c| {
            s + if ground_first { c.anchor1 } else { c.anchor2 }
        });
        let p = self.to_ground * (sum / n as f64);
        if let Some(mu) = self.patch_friction(p.x, p.z) {
            *m.friction = mu;
        }
    }
}

/// The ground's colliders and friction, built into a world.
pub struct Ground {
    colliders: Vec<ColliderHandle>,
    friction: FrictionMap,
    field: Option<RoughField>,
    /// Each step's ground-frame rectangle and top height.
    steps: Vec<([f64; 4], f64)>,
}

impl Ground {
    /// Builds the ground of `t` (validated) into `set`, tilted by the slope, with base
    /// friction `mu`, in collision group `groups`. `seed` draws the rough field.
    pub fn build(
        set: &mut ColliderSet,
        t: &TerrainParams,
        mu: f64,
        groups: InteractionGroups,
        seed: u64,
    ) -> Self {
        let tilt = Rotation::from_rotation_z(t.tilt_rad());
        let e = t.half_extent_m;
        let mut shapes: Vec<(ColliderBuilder, Vector)> = Vec::new();
        // The lowest point of the ground's surface.
        let mut floor = 0.0;
        let mut field = None;
        match t.kind {
            TerrainKind::Flat | TerrainKind::Slope => {
                shapes.push(slab([-e, -e, e, e], 0.0, -BASE_M));
            }
            TerrainKind::Rough => {
                let f = RoughField::new(t, seed);
                let heights = f.grid(t.roughness_cell_m);
                field = Some(f);
                floor = heights.min().min(0.0);
                let r = t.roughness_half_extent_m;
                let hf = ColliderBuilder::heightfield_with_flags(
                    heights,
                    Vector::new(2.0 * r, 1.0, 2.0 * r),
                    HeightFieldFlags::FIX_INTERNAL_EDGES,
                );
                shapes.push((hf, Vector::ZERO));
                // Flat ground framing the rough square, not under it: a box there would stick
                // up through the field's valleys.
                for rect in [
                    [-e, -e, e, -r],
                    [-e, r, e, e],
                    [-e, -r, -r, r],
                    [r, -r, e, r],
                ] {
                    if rect[2] > rect[0] && rect[3] > rect[1] {
                        shapes.push(slab(rect, 0.0, -BASE_M));
                    }
                }
            }
        }
        // Steps reach below the lowest point of the ground so no gap opens under their sides.
        for s in &t.steps {
            shapes.push(slab(s.rect(e), s.height_m, floor - BASE_M));
        }
        let colliders = shapes
            .into_iter()
            .map(|(b, centre)| {
                set.insert(
                    b.position(Pose::from_parts(tilt * centre, tilt))
                        .friction(mu)
                        .friction_combine_rule(CoefficientCombineRule::Max)
                        .collision_groups(groups),
                )
            })
            .collect();
        let mut ground = Ground {
            colliders,
            friction: FrictionMap {
                to_ground: tilt.inverse(),
                patches: Vec::new(),
            },
            field,
            steps: t.steps.iter().map(|s| (s.rect(e), s.height_m)).collect(),
        };
        for p in &t.patches {
            ground.add_patch(set, *p);
        }
        ground
    }

    /// Height of the ground's top at ground-frame (x, z) (m): the rough field's (between its
    /// nodes the collider's facets differ by ~µm) or a step's, whichever is higher.
    pub fn height_at(&self, x: f64, z: f64) -> f64 {
        let base = self.field.as_ref().map_or(0.0, |f| f.height(x, z));
        self.steps
            .iter()
            .filter(|([x0, z0, x1, z1], _)| (*x0..=*x1).contains(&x) && (*z0..=*z1).contains(&z))
            .fold(base, |h, (_, top)| h.max(*top))
    }

    /// The contact hook to step the world with.
    pub fn friction_map(&self) -> &FrictionMap {
        &self.friction
    }

    /// The base friction of the whole ground becomes `mu`, patches included (they are
    /// dropped: the ground is uniform again until the next patch).
    pub fn set_friction(&mut self, set: &mut ColliderSet, mu: f64) {
        self.friction.patches.clear();
        for &h in &self.colliders {
            set[h].set_friction(mu);
        }
    }

    /// Lays a friction patch over whatever is there (it wins over earlier patches).
    pub fn add_patch(&mut self, set: &mut ColliderSet, patch: FrictionPatch) {
        self.friction.patches.push(patch);
        for &h in &self.colliders {
            set[h].set_active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
        }
    }
}

/// A box over ground-frame [x0, x1] × [z0, z1] from y = `bottom` to `top`, and its centre.
fn slab([x0, z0, x1, z1]: [f64; 4], top: f64, bottom: f64) -> (ColliderBuilder, Vector) {
    let half = Vector::new((x1 - x0) / 2.0, (top - bottom) / 2.0, (z1 - z0) / 2.0);
    let centre = Vector::new((x0 + x1) / 2.0, (top + bottom) / 2.0, (z0 + z1) / 2.0);
    (ColliderBuilder::cuboid(half.x, half.y, half.z), centre)
}
