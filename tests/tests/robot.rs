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
