//! A finished run directory as a rerun recording: the 3D scene and every frame of a robot run
//! ([`crate::frame`]), and, for every run, the time series of its CSVs:
//!
//! | entity | from | what |
//! |---|---|---|
//! | `world/terrain` | `scenario.toml` | the ground as a mesh coloured by μ ([`crate::scene`]) |
//! | `world/path` | `frames.csv` | the body's path |
//! | `joints/leg<i>/<joint>/edges` | `edges.csv` | the input level at each switching edge |
//! | `joints/leg<i>/<joint>/samples` | `samples.csv` | each measurement the controller got |
//! | `joints/leg<i>/<joint>/truth` | `truth.csv` | the noise-free probe (single-joint runs) |
//! | `joints/leg<i>/<joint>/target` | `scenario.toml` | the joint controller's target output r, a line over the run |
//! | `errors/leg<i>/<joint>` | `iterations.csv` | the controller's error per iteration, at the iteration's start |
//! | `power/leg<i>/<component>` | `power.csv` | average power so far (µW) at each iteration end |
//! | `events` | `events.csv` | each disturbance or injection as a text line at its simulation time |
//!
//! Robot joints are named `lift`/`swing`, a single-joint run's `joint0`.

use std::path::Path;

use anyhow::Context;
use plant_proc::robot::frames::Frames;
use rerun::{LineStrips3D, Mesh3D, RecordingStream, Scalars, TextLog, ViewCoordinates};

use crate::frame::{JOINT_NAMES, log_frame, set_sim_time};
use crate::scene::{MM, Scene};
use crate::table::Table;

/// The run directory's scenario, as it was resolved for the run.
pub fn load_scenario(dir: &Path) -> anyhow::Result<piezogait::run::scenario::Scenario> {
    let path = dir.join("scenario.toml");
    piezogait::run::scenario::Scenario::load(&path, &[])
        .with_context(|| format!("{} is not a piezogait run directory", dir.display()))
}

/// `frames.csv` of `dir`, if the run recorded frames.
pub fn load_frames(dir: &Path) -> anyhow::Result<Option<Frames>> {
    let path = dir.join("frames.csv");
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {path:?}"))?;
    Frames::parse(&text).map(Some).map_err(anyhow::Error::msg)
}

/// The name of joint slot `j` in a run with `joints` per leg.
fn joint_name(robot: bool, j: usize) -> String {
    match (robot, JOINT_NAMES.get(j)) {
        (true, Some(n)) => (*n).to_owned(),
        _ => format!("joint{j}"),
    }
}

/// Logs everything of run directory `dir` into `rec`.
pub fn log_run(rec: &RecordingStream, dir: &Path) -> anyhow::Result<()> {
    let scenario = load_scenario(dir)?;
    let robot = scenario.plant.is_robot();
    if robot {
        rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Y_UP())?;
        let frames = load_frames(dir)?;
        log_scene(rec, &scenario, frames.as_ref())?;
        if let Some(f) = &frames {
            let scene = scene_for(&scenario, Some(f));
            let radii = [scene.leg_radius_mm, scene.foot_radius_mm];
            for (i, row) in f.rows().enumerate() {
                log_frame(rec, f.layout, i as i64, row, radii)?;
            }
        }
    }
    log_series(rec, dir, robot, scenario.plant.step_period_s)?;
    log_targets(rec, &scenario, robot)?;
    Ok(())
}

/// Each joint's target r as a line from the run's start to its end, so the angle (or the
/// single joint's truth probe) is seen against what its controller steers it to: r is the
/// output the controller wants at the motion's final instant t_f of every step.
fn log_targets(
    rec: &RecordingStream,
    s: &piezogait::run::scenario::Scenario,
    robot: bool,
) -> anyhow::Result<()> {
    let end_s = s.plant.iterations as f64 * s.plant.step_period_s;
    for (j, (_, c)) in s.joint_controllers().into_iter().enumerate() {
        let Some(r) = c.reference() else { continue };
        for leg in 0..s.plant.legs {
            let path = format!("joints/leg{leg}/{}/target", joint_name(robot, j));
            for t in [0.0, end_s] {
                set_sim_time(rec, t);
                rec.log(path.as_str(), &Scalars::single(r))?;
            }
        }
    }
    Ok(())
}

fn scene_for(s: &piezogait::run::scenario::Scenario, frames: Option<&Frames>) -> Scene {
    // The mesh covers the body's path and 6 mm around it.
    let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
    for r in frames.into_iter().flat_map(Frames::rows) {
        for (k, v) in [r[1], r[3]].into_iter().enumerate() {
            lo[k] = lo[k].min(v * MM);
            hi[k] = hi[k].max(v * MM);
        }
    }
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let half = ((hi[0] - lo[0]).max(hi[1] - lo[1])) / 2.0 + 6.0;
    Scene::build(&s.plant, s.run.seed, centre, half)
}

/// The static part of a robot's 3D view: terrain, body box, path.
pub fn log_scene(
    rec: &RecordingStream,
    s: &piezogait::run::scenario::Scenario,
    frames: Option<&Frames>,
) -> anyhow::Result<()> {
    let scene = scene_for(s, frames);
    let t = &scene.terrain;
    rec.log_static(
        "world/terrain",
        &Mesh3D::new(t.vertices.iter().copied())
            .with_triangle_indices(t.triangles.iter().copied())
            .with_vertex_colors(
                t.colors
                    .iter()
                    .map(|c| rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])),
            ),
    )?;
    rec.log_static(
        "world/body",
        &rerun::Boxes3D::from_half_sizes([scene.body_half_mm])
            .with_colors([rerun::Color::from_rgb(90, 120, 200)]),
    )?;
    if let Some(f) = frames {
        let path: Vec<[f32; 3]> = f
            .rows()
            .map(|r| [(r[1] * MM) as f32, (r[2] * MM) as f32, (r[3] * MM) as f32])
            .collect();
        rec.log_static("world/path", &LineStrips3D::new([path]))?;
    }
    Ok(())
}

/// The time series of the run's CSVs (see the module docs).
fn log_series(
    rec: &RecordingStream,
    dir: &Path,
    robot: bool,
    step_period_s: f64,
) -> anyhow::Result<()> {
    let scalar = |table: &Table,
                  name: &str,
                  time: &dyn Fn(&[String]) -> f64,
                  path: &dyn Fn(&[String]) -> Option<String>|
     -> anyhow::Result<()> {
        let Some(c) = table.col(name) else {
            return Ok(());
        };
        for row in &table.rows {
            if let Some(p) = path(row) {
                set_sim_time(rec, time(row));
                rec.log(p, &Scalars::single(Table::num(row, c)))?;
            }
        }
        Ok(())
    };
    let joint_path = |t: &Table, what: &'static str| {
        let (l, j) = (t.col("leg"), t.joint_col());
        move |row: &[String]| -> Option<String> {
            let leg = row.get(l?)?;
            let j: usize = row.get(j?)?.parse().ok()?;
            Some(format!("joints/leg{leg}/{}/{what}", joint_name(robot, j)))
        }
    };
    let time_col = |t: &Table, name: &str| {
        let c = t.col(name);
        move |row: &[String]| c.map_or(f64::NAN, |c| Table::num(row, c))
    };
    if let Some(t) = Table::read(dir, "edges.csv")? {
        scalar(
            &t,
            "level",
            &time_col(&t, "time_s"),
            &joint_path(&t, "edges"),
        )?;
    }
    if let Some(t) = Table::read(dir, "samples.csv")? {
        scalar(
            &t,
            t.output_name("measured").as_str(),
            &time_col(&t, "time_s"),
            &joint_path(&t, "samples"),
        )?;
    }
    if let Some(t) = Table::read(dir, "truth.csv")? {
        scalar(
            &t,
            t.output_name("truth").as_str(),
            &time_col(&t, "time_s"),
            &joint_path(&t, "truth"),
        )?;
    }
    if let Some(t) = Table::read(dir, "iterations.csv")? {
        let it = t.col("iteration");
        let start =
            move |row: &[String]| it.map_or(f64::NAN, |c| Table::num(row, c)) * step_period_s;
        let (l, j) = (t.col("leg"), t.joint_col());
        let path = move |row: &[String]| -> Option<String> {
            let j: usize = row.get(j?)?.parse().ok()?;
            Some(format!(
                "errors/leg{}/{}",
                row.get(l?)?,
                joint_name(robot, j)
            ))
        };
        scalar(&t, t.output_name("error").as_str(), &start, &path)?;
    }
    if let Some(t) = Table::read(dir, "power.csv")? {
        let (l, c) = (t.col("leg"), t.col("component"));
        let path = move |row: &[String]| -> Option<String> {
            Some(format!("power/leg{}/{}", row.get(l?)?, row.get(c?)?))
        };
        let uw = Table {
            header: t.header.clone(),
            rows: t
                .rows
                .iter()
                .map(|r| {
                    let mut r = r.clone();
                    if let Some(p) = t.col("avg_power_w") {
                        r[p] = (Table::num(&r, p) * 1e6).to_string();
                    }
                    r
                })
                .collect(),
        };
        scalar(&uw, "avg_power_w", &time_col(&t, "time_s"), &path)?;
    }
    if let Some(t) = Table::read(dir, "events.csv")? {
        let tc = t.col("t_ns");
        for row in &t.rows {
            let t_s = tc.map_or(f64::NAN, |c| Table::num(row, c)) * 1e-9;
            set_sim_time(rec, t_s);
            let text = t
                .header
                .iter()
                .zip(row)
                .filter(|(_, v)| !v.is_empty() && v.as_str() != "nan")
                .map(|(h, v)| format!("{h}={v}"))
                .collect::<Vec<_>>()
                .join(" ");
            rec.log(
                "events",
                &TextLog::new(text).with_level(rerun::TextLogLevel::INFO),
            )?;
        }
    }
    Ok(())
}
