//! Issue 17, a newcomer's path: what `run` prints (what ran, the target and tolerance, the
//! result, the files), the robot's figures, the files a run leaves, and `validate` refusing
//! a target the joint cannot reach.

use piezogait_tests::{piezogait_cmd, scratch};

fn stdout_of(args: &[&str]) -> String {
    piezogait_tests::ok_stdout(args)
}

#[test]
fn a_joint_run_prints_its_target_tolerance_result_and_files_and_draws_its_response() {
    let out = scratch("newcomer-joint");
    let dir = out.join("r");
    let d = dir.to_str().unwrap();
    let text = stdout_of(&[
        "run",
        "saa-mems",
        "--out",
        d,
        "--set",
        "plant.iterations=20",
    ]);
    for want in [
        "saa-mems: saa on mems-leg, 1 leg(s), 20 iterations of 0.2 s, seed 1",
        "target r = 0.3 rad at t_f = 2 ms; converged = error within 0.01 rad for 3",
        "leg 0 saa: final error",
        "response.png",
        "summary.json",
    ] {
        assert!(text.contains(want), "no {want:?} in:\n{text}");
    }
    assert!(dir.join("response.png").is_file() && dir.join("response.svg").is_file());
    // On-off control has no analog updates; processes that said nothing leave no log.
    assert!(!dir.join("analog.csv").exists());
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".stderr") {
            assert!(e.metadata().unwrap().len() > 0, "{name} is empty");
        }
    }
    // -q prints only the path of summary.json.
    let quiet = stdout_of(&[
        "run",
        "saa-mems",
        "--out",
        d,
        "-q",
        "--set",
        "plant.iterations=5",
    ]);
    assert_eq!(quiet.trim(), dir.join("summary.json").to_str().unwrap());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_robot_run_prints_speed_heading_cost_of_transport_and_each_joints_target() {
    let out = scratch("newcomer-robot");
    let d = out.join("r");
    let text = stdout_of(&[
        "run",
        "hexapod-tripod-flat",
        "--in-process",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "plant.iterations=20",
    ]);
    for want in [
        "joint 0 (lift) target r = 0.25 rad",
        "joint 1 (swing) target r = 0.2 rad",
        "robot (6 legs,",
        "mm/s",
        "heading drift",
        "cost of transport",
        "joints converged from the start:",
        "trajectory.png",
        // 20 steps of 0.02 s end at 0.41 s: the second tripod starts half a step later.
        "simulated 0.410 s",
        "the tripod gait starts the last legs' steps 0.01 s after leg 0's",
    ] {
        assert!(text.contains(want), "no {want:?} in:\n{text}");
    }
    assert!(
        !text.contains("leg 0 saa:"),
        "a robot leg has two joints:\n{text}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn validate_refuses_a_target_the_joint_cannot_reach() {
    let o = piezogait_cmd(&["validate", "saa-mems", "--set", "controller.saa.r=-5"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("controller.saa.r = -5.0 rad: allowed ["),
        "{err}"
    );
    let ok = stdout_of(&["validate", "saa-mems", "--set", "controller.saa.r=0.25"]);
    assert!(ok.contains("saa-mems: ok"), "{ok}");
}
