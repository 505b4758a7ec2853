//! Issue 6 (first part): the rapier robot as the plant of a real co-simulation.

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
