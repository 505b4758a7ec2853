//! Input that is bounded, checked before any work, and refused by name.

use std::process::Command;
use std::time::Duration;

use piezogait_tests::{root, scratch};

use crate::common::*;

/// Issue 16 (9): a `--set` key of 30 000 parts is refused, not a stack overflow.
#[test]
fn set_keys_are_bounded() {
    let key = format!("{}b=1", "a.".repeat(30_000));
    refused(
        &pz(&["validate", "saa-mems", "--set", &key]),
        &["--set", "at most"],
    );
}

/// Issue 16 (10): only regular scenario files of a sane size are read.
#[test]
fn non_regular_and_huge_scenario_files_are_refused() {
    let d = scratch("files");
    let fifo = d.join("fifo.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let big = d.join("big.toml");
    std::fs::write(&big, format!("# {}\n", "x".repeat(4 << 20))).unwrap();
    for (path, needle) in [
        ("/dev/zero", "character device"),
        (fifo.to_str().unwrap(), "FIFO"),
        (big.to_str().unwrap(), "larger than"),
        (d.to_str().unwrap(), "directory"),
    ] {
        let o = run_in(&root(), &["validate", path], Duration::from_secs(10))
            .unwrap_or_else(|| panic!("validate {path} did not finish within 10 s"));
        refused(&o, &[path, needle]);
    }
}

/// Issue 16 (11): grid flags are bounded by the work they imply, before anything is
/// allocated or run.
#[test]
fn grid_flags_are_bounded_by_their_work() {
    let d = scratch("grids");
    let out = d.join("o");
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 3] = [
        (
            &[
                "analyze",
                "saa-minima",
                "--preset",
                "mems-leg",
                "--tau-step",
                "1e-12",
            ],
            "--tau-step",
        ),
        (
            &[
                "analyze",
                "ha-region",
                "--preset",
                "macro-testbed",
                "--grid",
                "64",
            ],
            "--grid",
        ),
        (
            &[
                "analyze",
                "energy",
                "--controller",
                "saa",
                "--seeds",
                "1000",
                "--iterations",
                "100000",
            ],
            "--seeds",
        ),
    ];
    for (args, flag) in cases {
        let mut a = args.to_vec();
        a.extend(["--out", o]);
        let out_ = run_in(&root(), &a, Duration::from_secs(20))
            .unwrap_or_else(|| panic!("{args:?} was not refused within 20 s"));
        refused(&out_, &[flag, "allowed"]);
        assert!(!out.exists());
    }
}

/// Issue 16 (13): `run.seed` has one documented range, 0..=2^63 − 1, checked everywhere.
#[test]
fn seeds_have_one_documented_range() {
    ok(&pz(&[
        "validate",
        "saa-mems",
        "--set",
        "run.seed=9223372036854775807",
    ]));
    refused(
        &pz(&[
            "validate",
            "saa-mems",
            "--set",
            "run.seed=9223372036854775808",
        ]),
        &["run.seed", "0..=9223372036854775807"],
    );
    refused(
        &pz(&[
            "sweep",
            "saa-mems",
            "--seeds",
            "1",
            "--first-seed",
            "9223372036854775808",
            "--out",
            "/tmp/never",
        ]),
        &["--first-seed", "9223372036854775807"],
    );
}

/// Issue 16 (14): a switching instant beyond the step period is refused at validate time,
/// naming the key, the instant and the period.
#[test]
fn switching_instants_beyond_the_step_period_are_refused() {
    refused(
        &pz(&[
            "validate",
            "open-loop-mems",
            "--set",
            "controller.open_loop.toggles_s=[0.0005, 9.0]",
        ]),
        &["controller.open_loop.toggles_s", "9.0", "0.2"],
    );
    refused(
        &pz(&[
            "validate",
            "hexapod-tripod-flat",
            "--set",
            "joint_controller.1.saa.release_s=[0.03, 0.031, 0.032]",
        ]),
        &["joint_controller[1]", "release_s", "0.032", "0.02"],
    );
}

/// Issue 16 (16): `--debug-jitter-us` has an upper bound.
#[test]
fn debug_jitter_is_bounded() {
    let d = scratch("jitter");
    let out = d.join("o");
    refused(
        &pz(&[
            "run",
            "open-loop-mems",
            "--out",
            out.to_str().unwrap(),
            "--set",
            "plant.iterations=2",
            "--debug-jitter-us",
            "10001",
        ]),
        &["--debug-jitter-us", "10000"],
    );
    assert!(!out.exists());
}

/// Issue 16 (18): an option a command would ignore or override is refused or warned about,
/// by name.
#[test]
fn ignored_options_are_refused_or_warned() {
    let d = scratch("ignored");
    let out = d.join("o");
    let o = out.to_str().unwrap();
    // A robot sweep would mix each leg's two joints in one row: refused, before a run of a
    // million steps could start.
    let cases: [(&[&str], &str); 3] = [
        (
            &[
                "sweep",
                "hexapod-tripod-flat",
                "--seeds",
                "2",
                "--set",
                "plant.iterations=1000000",
                "--out",
                o,
            ],
            "robot.convergence",
        ),
        (
            &[
                "compare",
                "mems-leg",
                "--set",
                "plant.iterations=0",
                "--out",
                o,
            ],
            "plant.iterations",
        ),
        (
            &[
                "analyze",
                "energy",
                "--controller",
                "ha",
                "--switches",
                "2",
                "--out",
                o,
            ],
            "--switches",
        ),
    ];
    for (args, needle) in cases {
        let r = run_in(&root(), args, Duration::from_secs(20))
            .unwrap_or_else(|| panic!("{args:?} was not refused within 20 s"));
        refused(&r, &[needle]);
        assert!(!out.exists());
    }
    // LQG's default r = 0.4 rad is beyond what the mems joint can hold (its DC gain is
    // 0.2255 rad): take the shipped lqg-mems target, so only the unread table is at issue.
    let v = pz(&[
        "validate",
        "saa-mems",
        "--set",
        "controller.kind=lqg",
        "--set",
        "controller.lqg.r=0.15",
    ]);
    ok(&v);
    assert!(
        stderr(&v).contains("warning: controller.saa"),
        "{}",
        stderr(&v)
    );
    // Keys no part of the run reads: [controller]'s tables when every joint has its own
    // [[joint_controller]], a robot's keys on independent joints.
    for (scenario, sets, needle) in [
        (
            "hexapod-tripod-flat",
            &["controller.saa.r=0.1"][..],
            "warning: controller.saa.r is set but not used",
        ),
        (
            "saa-mems",
            &["plant.robot.friction=0.5", "plant.gait=\"wave\""][..],
            "warning: plant.robot is set but not used",
        ),
        (
            "saa-mems",
            &["plant.gait=\"wave\""][..],
            "warning: plant.gait",
        ),
    ] {
        let mut args = vec!["validate", scenario];
        for s in sets {
            args.extend(["--set", s]);
        }
        let v = pz(&args);
        ok(&v);
        assert!(stderr(&v).contains(needle), "{args:?}: {}", stderr(&v));
    }
    // `sweep` prints them too, once.
    let sw = d.join("sweep-warned");
    let v = pz(&[
        "sweep",
        "saa-mems",
        "--seeds",
        "1",
        "--set",
        "plant.iterations=2",
        "--set",
        "controller.ha.r=0.1",
        "--out",
        sw.to_str().unwrap(),
    ]);
    ok(&v);
    assert_eq!(
        stderr(&v)
            .matches("warning: controller.ha is set but not used")
            .count(),
        1,
        "{}",
        stderr(&v)
    );
    for scenario in ["hexapod-tripod-flat", "external-rust-hexapod", "saa-mems"] {
        let v = pz(&["validate", scenario]);
        ok(&v);
        assert!(
            !stderr(&v).contains("warning"),
            "{scenario}: {}",
            stderr(&v)
        );
    }
}

/// Issue 16 (19): a command's `--out` that cannot be written is named before any work. Each
/// command is given work that takes far longer than the hang guard (a million iterations per
/// sweep run; compare's 100 motions each recording an hour of truth; ten million round trips):
/// refused in time means refused before the work.
#[test]
fn unwritable_out_is_named_before_the_work() {
    let cases: [&[&str]; 3] = [
        &[
            "sweep",
            "saa-mems",
            "--seeds",
            "2",
            "--set",
            "plant.iterations=1000000",
            "--out",
            "/proc/x",
        ],
        &[
            "compare",
            "mems-leg",
            "--set",
            "plant.step_period_s=3600",
            "--set",
            "plant.truth_probe_s=3599",
            "--out",
            "/proc/x",
        ],
        &["bench", "ipc", "--rounds", "10000000", "--out", "/proc/x"],
    ];
    for args in cases {
        let o = run_in(&root(), args, Duration::from_secs(60))
            .unwrap_or_else(|| panic!("{args:?}: did the work before refusing --out"));
        refused(&o, &["/proc/x"]);
    }
}

/// Issue 16 (20): errors read plainly: no doubled dot, no bare `.` key, no repeated cause,
/// no 300-digit number, the LQG period error naming the period.
#[test]
fn error_wording_is_clear() {
    let d = scratch("wording");
    let empty = d.join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    let binary = d.join("binary.toml");
    std::fs::write(&binary, b"\xff\xfe[plant]").unwrap();
    let nokind = d.join("nokind.toml");
    std::fs::write(
        &nokind,
        "[plant]\npreset = \"mems-leg\"\niterations = 3\n[controller]\n",
    )
    .unwrap();
    let o = pz(&["validate", nokind.to_str().unwrap()]);
    refused(&o, &["controller: missing field `kind`"]);
    assert!(!stderr(&o).contains(".."), "{}", stderr(&o));
    let o = pz(&["validate", empty.to_str().unwrap()]);
    refused(&o, &["empty"]);
    assert!(!stderr(&o).contains(".: "), "{}", stderr(&o));
    let o = pz(&["validate", binary.to_str().unwrap()]);
    refused(&o, &["not UTF-8"]);
    let o = pz(&["validate", "saa-mems", "--set", "plant.step_period_s=1e300"]);
    refused(&o, &["plant.step_period_s", "1e300"]);
    assert!(!stderr(&o).contains("0000000000"), "{}", stderr(&o));
    let o = pz(&[
        "validate",
        "lqg-mems",
        "--set",
        "controller.lqg.sample_period_ns=100000000",
    ]);
    refused(&o, &["controller.lqg.sample_period_ns"]);
}
