//! Issue 6: the rapier robot as the plant of a real co-simulation, walking under its joints'
//! SAA controllers.

use piezogait_tests::{hash, run_ok, scratch};

#[test]
fn hexapod_runs_as_processes_and_in_process_with_the_same_hash() {
    let args = ["--set", "plant.iterations=2"];
    let a = run_ok("hexapod-tripod-flat", &scratch("hex-mp"), &args);
    let mut b_args = args.to_vec();
    b_args.push("--in-process");
    let b = run_ok("hexapod-tripod-flat", &scratch("hex-ip"), &b_args);
    assert_eq!(
        hash(&a),
        hash(&b),
        "rapier must be bit-identical across modes"
    );
    let r = &a["robot"];
    assert_eq!(r["legs"], 6);
    for k in ["distance_mm", "speed_mm_s", "heading_drift_deg", "mass_mg"] {
        assert!(
            r[k].as_f64().is_some_and(f64::is_finite),
            "robot.{k} = {}",
            r[k]
        );
    }
    assert_eq!(a["lost_messages"], 0);
    // 12 joints: both of every leg's joints switch.
    assert_eq!(a["legs"].as_array().unwrap().len(), 6);
}

/// The leg cap is reachable as processes: a robot of `MAX_LEGS` legs, one controller process
/// per leg, opens every wake-up service (iceoryx2's default allows 36 nodes per event
/// service; at 48 legs controller-37 was refused with `ExceedsMaxNumberOfNodes`) and ends
/// with nothing lost and no shared memory left.
#[test]
fn a_robot_of_the_leg_cap_runs_one_process_per_leg() {
    use iceoryx2::prelude::ipc;
    use ipc_types::transport::iox;
    let legs = ipc_types::MAX_LEGS;
    let dir = scratch("hex-cap");
    let set = format!("plant.legs={legs}");
    let s = run_ok(
        "hexapod-tripod-flat",
        &dir,
        &["--set", &set, "--set", "plant.iterations=3"],
    );
    assert_eq!(s["robot"]["legs"], legs);
    assert_eq!(s["legs"].as_array().unwrap().len(), legs);
    assert_eq!(s["lost_messages"], 0);
    let last = dir.join(format!("controller-{}.json", legs - 1));
    assert!(last.exists(), "one process per leg: {last:?}");
    iox::quiet_logs();
    let run_id = s["run_id"].as_str().unwrap();
    let left = iox::services_of_run::<ipc::Service>(run_id);
    assert!(left.is_empty(), "shared memory left: {left:?}");
}

#[test]
fn scheduled_disturbances_are_applied_logged_and_change_the_trajectory() {
    let base = ["--set", "plant.iterations=10"];
    let quiet = run_ok("hexapod-tripod-flat", &scratch("hex-calm"), &base);
    let d = scratch("hex-dist");
    let mut args = base.to_vec();
    args.extend_from_slice(&[
        "--set",
        "plant.disturbances=[{t_s = 0.05, kind = \"friction\", value = 0.3}, {t_s = 0.1, kind = \"payload\", value = 2e-5}]",
    ]);
    let s = run_ok("hexapod-tripod-flat", &d, &args);
    let dist = s["robot"]["disturbances"].as_array().unwrap();
    assert_eq!(dist.len(), 2);
    assert_eq!(dist[0]["kind"], "friction");
    assert!((dist[1]["t_s"].as_f64().unwrap() - 0.1).abs() < 1e-9);
    let log = std::fs::read_to_string(d.join("events.csv")).unwrap();
    assert_eq!(log.lines().count(), 3, "{log}");
    assert_ne!(hash(&s), hash(&quiet), "a disturbance must change the run");
    assert!(
        (s["robot"]["mass_mg"].as_f64().unwrap()
            - quiet["robot"]["mass_mg"].as_f64().unwrap()
            - 20.0)
            .abs()
            < 1e-6
    );
}

/// A disturbance injected while running is applied, logged, and `replay` reproduces the run
/// bit for bit.
#[test]
fn runtime_injection_is_logged_and_replay_is_bit_identical() {
    use std::io::BufRead;
    let d = scratch("hex-inject").join("run");
    let mut child = std::process::Command::new(piezogait_tests::piezogait())
        .args([
            "run",
            "hexapod-tripod-flat",
            "--out",
            d.to_str().unwrap(),
            "--set",
            "plant.iterations=60",
        ])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    // Keep draining the launcher's stderr (progress lines) while it runs.
    let drain = std::thread::spawn(move || {
        let mut rest = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut rest);
        rest
    });
    let run_id = first
        .split_whitespace()
        .nth(2)
        .expect("run id on the first stderr line");
    // A joint of a leg the run does not have is refused, naming the leg and the run's range
    // (read from the scenario the run staged).
    let o =
        piezogait_tests::piezogait_cmd(&["inject", "--run", run_id, "joint", "10", "0", "1", "1"]);
    assert!(
        !o.status.success(),
        "a 6-leg run took an injection for leg 10"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("leg: is 10") && err.contains("0..=5") && err.contains("has 6 legs"),
        "{err}"
    );
    let o = piezogait_tests::piezogait_cmd(&["inject", "--run", run_id, "friction", "0.3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A friction patch, negative coordinates and all (x0 z0 x1 z1 μ).
    let patch = [
        "inject", "--run", run_id, "patch", "-0.01", "-0.02", "0.05", "0.02", "0.9",
    ];
    let o = piezogait_tests::piezogait_cmd(&patch);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ok = child.wait().unwrap().success();
    let rest = drain.join().unwrap();
    assert!(ok, "the run failed: {rest}");
    let log = std::fs::read_to_string(d.join("events.csv")).unwrap();
    assert_eq!(log.lines().count(), 3, "{log}");
    assert!(log.contains("friction,0.3"));
    assert!(log.contains("terrain-patch,0.9,") && log.ends_with("-0.01,-0.02,0.05,0.02\n"));
    let o = piezogait_tests::piezogait_cmd(&["replay", d.to_str().unwrap()]);
    assert!(
        o.status.success(),
        "replay: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("identical to the original"));
    // An injection for a run that does not exist is refused by name.
    let o = piezogait_tests::piezogait_cmd(&["inject", "--run", "no-such-run", "payload", "1e-5"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-run"));
}

/// Path speed (mm/s) of the body between two times, from `body.csv` (columns by name).
fn speed_between(dir: &std::path::Path, t0: f64, t1: f64) -> f64 {
    let text = std::fs::read_to_string(dir.join("body.csv")).unwrap();
    let col = |name| -> Vec<f64> {
        (piezogait_tests::csv_column(&text, name).iter())
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let (t, x, z) = (col("time_s"), col("x_m"), col("z_m"));
    let at = |t1: f64| {
        (0..t.len())
            .min_by(|&a, &b| (t[a] - t1).abs().total_cmp(&(t[b] - t1).abs()))
            .unwrap()
    };
    let (a, b) = (at(t0), at(t1));
    ((x[b] - x[a]).hypot(z[b] - z[a])) / (t[b] - t[a]) * 1e3
}

#[test]
fn hexapod_walks_at_a_steady_speed_under_its_saa_controllers() {
    let d = scratch("hex-walk");
    let s = run_ok("hexapod-tripod-flat", &d, &["--in-process"]);
    let r = &s["robot"];
    // Every one of the 12 joint controllers converged (its own criterion, on a measurement).
    let conv = r["convergence"].as_array().unwrap();
    assert_eq!(conv.len(), 12);
    assert!(
        conv.iter().all(|j| j["iterations"].as_u64().is_some()),
        "{conv:?}"
    );
    assert!(r["converge_iterations"].as_u64().unwrap() <= 50, "{r}");
    // Steady: the two halves after the controllers settle walk at the same speed.
    let (v1, v2) = (speed_between(&d, 0.5, 1.25), speed_between(&d, 1.25, 2.0));
    assert!(v1 > 10.0 && v2 > 10.0, "{v1} {v2} mm/s");
    assert!((v1 - v2).abs() < 0.15 * v1.max(v2), "{v1} vs {v2} mm/s");
    assert!(r["forward_mm"].as_f64().unwrap() > 0.0);
    assert!(r["heading_drift_deg"].as_f64().is_some_and(f64::is_finite));
    for plot in ["trajectory", "joint-errors", "power-per-leg"] {
        for ext in ["png", "svg"] {
            let p = d.join(format!("{plot}.{ext}"));
            assert!(std::fs::metadata(&p).is_ok_and(|m| m.len() > 1000), "{p:?}");
        }
    }
}

/// The acceptance: after a friction drop and a payload change every leg's
/// controllers re-converge, and the summary says how many iterations and measurements
/// each took.
#[test]
fn every_joint_reconverges_after_a_friction_drop_and_a_payload() {
    let s = run_ok(
        "hexapod-disturbances",
        &scratch("hex-reconv"),
        &["--in-process"],
    );
    let dist = s["robot"]["disturbances"].as_array().unwrap();
    assert_eq!(dist.len(), 2, "{dist:?}");
    let period_s = 0.02; // hexapod-disturbances' step period
    for (d, kind) in [(&dist[0], "friction"), (&dist[1], "payload")] {
        // The first step starting at or after t_s: tripod legs start at 0 or half a step,
        // and both disturbances fall on whole steps.
        let from = (d["t_s"].as_f64().unwrap() / period_s).round() as u64 + 1;
        assert_eq!(d["kind"], kind);
        let joints = d["joints"].as_array().unwrap();
        assert_eq!(joints.len(), 12);
        for j in joints {
            let (it, m) = (j["iterations"].as_u64(), j["measurements"].as_u64());
            assert!(
                it.is_some_and(|n| n >= 1) && m.is_some_and(|n| n >= 1),
                "{kind}: {j}"
            );
            assert!(m.unwrap() <= it.unwrap(), "one sample per SAA motion: {j}");
            // Counted from the first step made entirely under the disturbance.
            assert_eq!(j["from_iteration"], from, "{j}");
        }
        let slowest = joints.iter().filter_map(|j| j["iterations"].as_u64()).max();
        assert_eq!(d["reconverge_iterations"].as_u64(), slowest);
        // Re-converged before the next disturbance (50 steps later) or the end.
        assert!(slowest.unwrap() < 50, "{d}");
    }
}

/// `--realtime`: rendezvous are held to the wall clock, nothing else changes.
#[test]
fn paced_runs_keep_the_trajectory_and_report_their_pacing() {
    let args = ["--set", "plant.iterations=3"];
    let fast = run_ok("hexapod-tripod-flat", &scratch("hex-unpaced"), &args);
    let mut paced_args = args.to_vec();
    paced_args.extend_from_slice(&["--realtime", "0.5"]);
    let paced = run_ok("hexapod-tripod-flat", &scratch("hex-paced"), &paced_args);
    assert_eq!(hash(&paced), hash(&fast));
    assert!(fast["realtime"].is_null());
    let rt = &paced["realtime"];
    assert_eq!(rt["factor"], 0.5);
    // Every rendezvous was paced (the pacing arithmetic itself is unit-tested in
    // plant-proc/src/pacer.rs without a clock).
    assert_eq!(rt["rendezvous"], paced["rendezvous_count"], "{rt}");
    assert!(rt["overruns"].as_u64().is_some(), "{rt}");
    // A factor outside its range is refused by name before anything starts.
    let o = piezogait_tests::piezogait_cmd(&["run", "hexapod-tripod-flat", "--realtime", "nan"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--realtime"));
}
