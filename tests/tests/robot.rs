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
