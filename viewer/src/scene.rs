//! What a robot run's scene is made of, from its resolved `scenario.toml`: the body box, the
//! leg and foot sizes, and the terrain as a mesh (the heightfield, slope and steps rebuilt from
//! the run's seed exactly as the plant built them; vertices coloured by friction μ).
//! Everything here is in millimetres ([`MM`]): the robot is a few mm across.

use plant_proc::config::PlantConfig;
use plant_proc::robot::RobotParams;
use plant_proc::robot::terrain::{Ground, TerrainKind};
use rapier3d_f64::prelude::{ColliderSet, Group, InteractionGroups, InteractionTestMode};

/// Millimetres per metre: the scene's unit.
pub const MM: f64 = 1e3;

/// The terrain as a triangle mesh (mm) with a colour per vertex.
pub struct TerrainMesh {
    pub vertices: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub colors: Vec<[u8; 4]>,
}

/// A robot run's static scene.
pub struct Scene {
    /// Half sizes of the body box (mm).
    pub body_half_mm: [f32; 3],
    pub leg_radius_mm: f32,
    pub foot_radius_mm: f32,
    pub terrain: TerrainMesh,
}

/// Colour of friction μ: blue (slippery, μ ≤ 0.1) through grey to brown (grippy, μ ≥ 1).
pub fn friction_color(mu: f64) -> [u8; 4] {
    let t = ((mu - 0.1) / 0.9).clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    [
        lerp(60.0, 150.0),
        lerp(110.0, 110.0),
        lerp(220.0, 70.0),
        255,
    ]
}

impl Scene {
    /// The scene of a robot run with `plant` and `seed`; the terrain mesh covers the square of
    /// half side `half_mm` around `centre_mm` (x, z), at most 120 × 120 cells.
    pub fn build(plant: &PlantConfig, seed: u64, centre_mm: [f64; 2], half_mm: f64) -> Scene {
        let p: RobotParams = plant.robot_params();
        let mut set = ColliderSet::new();
        let groups =
            InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
        let ground = Ground::build(&mut set, &p.terrain, p.friction, groups, seed);
        let terrain = terrain_mesh(&p, &ground, centre_mm, half_mm);
        Scene {
            body_half_mm: [
                (p.body_length_m / 2.0 * MM) as f32,
                (p.body_height_m / 2.0 * MM) as f32,
                (p.body_width_m / 2.0 * MM) as f32,
            ],
            leg_radius_mm: (p.leg_width_m / 2.0 * MM) as f32,
            foot_radius_mm: (p.foot_radius_m * MM) as f32,
            terrain,
        }
    }
}

fn terrain_mesh(
    p: &RobotParams,
    ground: &Ground,
    centre_mm: [f64; 2],
    half_mm: f64,
) -> TerrainMesh {
    let e_mm = p.terrain.half_extent_m * MM;
    let half = half_mm.min(e_mm);
    // Rough ground at its own cell size, as far as 120 cells allow; otherwise a coarse grid
    // (flat tops and steps: a step's edge is as sharp as the grid).
    let cell = match p.terrain.kind {
        TerrainKind::Rough => (p.terrain.roughness_cell_m * MM).max(2.0 * half / 120.0),
        _ => 2.0 * half / 120.0,
    };
    let n = ((2.0 * half / cell).ceil() as usize).clamp(1, 120);
    let (tilt_s, tilt_c) = p.terrain.tilt_rad().sin_cos();
    let map = ground.friction_map();
    let mut vertices = Vec::with_capacity((n + 1) * (n + 1));
    let mut colors = Vec::with_capacity(vertices.capacity());
    for i in 0..=n {
        for k in 0..=n {
            let x = (centre_mm[0] - half + 2.0 * half * i as f64 / n as f64).clamp(-e_mm, e_mm);
            let z = (centre_mm[1] - half + 2.0 * half * k as f64 / n as f64).clamp(-e_mm, e_mm);
            let (xm, zm) = (x / MM, z / MM);
            let y = ground.height_at(xm, zm) * MM;
            // The ground's frame tilted about z by the slope, as the plant placed it.
            let (wx, wy) = (x * tilt_c - y * tilt_s, x * tilt_s + y * tilt_c);
            vertices.push([wx as f32, wy as f32, z as f32]);
            let mu = map.patch_friction(xm, zm).unwrap_or(p.friction);
            colors.push(friction_color(mu));
        }
    }
    let mut triangles = Vec::with_capacity(2 * n * n);
    let at = |i: usize, k: usize| (i * (n + 1) + k) as u32;
    for i in 0..n {
        for k in 0..n {
            triangles.push([at(i, k), at(i, k + 1), at(i + 1, k)]);
            triangles.push([at(i + 1, k), at(i, k + 1), at(i + 1, k + 1)]);
        }
    }
    TerrainMesh {
        vertices,
        triangles,
        colors,
    }
}
