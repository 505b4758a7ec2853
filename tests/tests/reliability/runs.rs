//! Where runs write, how they commit, and replay.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use piezogait_tests::{hash, root, scratch, summary};

use crate::common::*;

/// Issue 16 (1): a scenario's `name` is one path component under `out/`; nothing outside
/// the run's own directory is written or deleted.
#[test]
fn scenario_name_never_escapes_the_output_directory() {
    let d = scratch("escape");
    let (x, victim) = (d.join("x"), d.join("victim"));
    std::fs::create_dir_all(&x).unwrap();
    std::fs::create_dir_all(&victim).unwrap();
    std::fs::write(victim.join("keep.csv"), "d\n").unwrap();
    let abs = d.join("abs");
    let bad = [
        "../../victim".to_owned(),
        abs.display().to_string(),
        String::new(),
    ];
    for (i, n) in bad.iter().enumerate() {
        let s = d.join(format!("s{i}.toml"));
        edited(
            "open-loop-mems",
            "name = \"open-loop-mems\"",
            &format!("name = {n:?}"),
            &s,
        );
        ok(&run_in(
            &x,
            &["run", s.to_str().unwrap(), "-q"],
            Duration::from_secs(60),
        )
        .unwrap());
    }
    assert_eq!(
        std::fs::read_to_string(victim.join("keep.csv")).unwrap(),
        "d\n"
    );
    assert_eq!(names(&victim), ["keep.csv"]);
    assert!(!abs.exists(), "an absolute name wrote {abs:?}");
    // Every run is in its own directory below x/out/<name>/.
    let out = x.join("out");
    assert_eq!(names(&x), ["out"]);
    let mut runs = 0;
    for scenario in names(&out) {
        assert!(!scenario.starts_with('.'), "{scenario}");
        for run in names(&out.join(&scenario)) {
            if run != "latest" {
                assert!(
                    out.join(&scenario)
                        .join(&run)
                        .join("summary.json")
                        .is_file()
                );
                runs += 1;
            }
        }
    }
    assert_eq!(runs, 3);
}

/// Issue 17 (2): two runs of one scenario with different `--set` values both keep their
/// results, each in its own directory, and `latest` names the newer.
#[test]
fn two_runs_of_one_scenario_keep_their_results() {
    let d = scratch("two-runs");
    for seed in ["3", "4"] {
        let set = format!("run.seed={seed}");
        let o = run_in(
            &d,
            &[
                "run",
                "saa-mems",
                "--set",
                &set,
                "--set",
                "plant.iterations=5",
                "-q",
            ],
            Duration::from_secs(60),
        )
        .unwrap();
        ok(&o);
    }
    let parent = d.join("out/saa-mems");
    let runs: Vec<String> = names(&parent)
        .into_iter()
        .filter(|n| n != "latest")
        .collect();
    assert_eq!(runs.len(), 2, "{runs:?}");
    let seeds: Vec<u64> = runs
        .iter()
        .map(|r| summary(&parent.join(r))["seed"].as_u64().unwrap())
        .collect();
    let mut sorted = seeds.clone();
    sorted.sort();
    assert_eq!(sorted, [3, 4]);
    assert_ne!(
        hash(&summary(&parent.join(&runs[0]))),
        hash(&summary(&parent.join(&runs[1])))
    );
    assert_eq!(summary(&parent.join("latest"))["seed"], 4);
}

/// Issue 16 (17): a re-run into the same `--out` replaces everything the earlier run wrote
/// (its plots too), and nothing else.
#[test]
fn a_rerun_into_the_same_directory_leaves_no_stale_plots() {
    let _robot = robot_lock();
    let d = scratch("stale");
    let out = d.join("run");
    let o = out.to_str().unwrap();
    ok(&pz(&[
        "run",
        "hexapod-tripod-open-loop",
        "--out",
        o,
        "-q",
        "--set",
        "plant.iterations=5",
    ]));
    assert!(out.join("trajectory.png").exists(), "{:?}", names(&out));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    ok(&pz(&["run", "open-loop-mems", "--out", o, "-q"]));
    let left: Vec<String> = names(&out)
        .into_iter()
        // response.{png,svg} is the joint run's own plot; the robot's plots must be gone.
        .filter(|n| !n.starts_with("response."))
        .filter(|n| n.ends_with(".png") || n.ends_with(".svg") || n == "body.csv")
        .collect();
    assert!(left.is_empty(), "stale files of the earlier run: {left:?}");
    assert_eq!(summary(&out)["scenario"], "open-loop-mems");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    // A file of a run's kind that piezogait did not write refuses the run, and stays.
    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("keep.csv"), "d").unwrap();
    let f = foreign.to_str().unwrap();
    refused(&pz(&["run", "open-loop-mems", "--out", f]), &["keep.csv"]);
    assert_eq!(names(&foreign), ["keep.csv"]);
}

/// Issue 16 (8): a commit that fails half-way leaves the earlier results whole and names
/// the path it failed on. The failure: one of the earlier run's files is immutable
/// (`chattr +i`, so even root cannot move it: "Operation not permitted").
#[test]
fn a_failed_commit_restores_the_earlier_results_and_names_the_path() {
    let d = scratch("commit");
    let out = d.join("run");
    let o = out.to_str().unwrap();
    ok(&pz(&["run", "open-loop-mems", "--out", o, "-q"]));
    let before: Vec<(String, Vec<u8>)> = names(&out)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(out.join(&n)).unwrap();
            (n, bytes)
        })
        .collect();
    let pinned = out.join("plant.json");
    let chattr = |flag: &str| {
        let st = Command::new("chattr")
            .args([flag, pinned.to_str().unwrap()])
            .status();
        assert!(
            st.is_ok_and(|s| s.success()),
            "chattr {flag} (needs root on ext4)"
        );
    };
    chattr("+i");
    let o2 = pz(&[
        "run",
        "open-loop-mems",
        "--out",
        o,
        "-q",
        "--set",
        "run.seed=9",
    ]);
    chattr("-i");
    refused(&o2, &[pinned.to_str().unwrap(), "Operation not permitted"]);
    let after: Vec<(String, Vec<u8>)> = names(&out)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(out.join(&n)).unwrap();
            (n, bytes)
        })
        .collect();
    assert!(
        before == after,
        "the earlier results changed: {:?}",
        names(&out)
    );
}

/// Issue 16 (7): a full disk is an error naming the file, never a panic; a stdout that
/// cannot be written (`> /dev/full`) does not turn a finished command into a panic.
#[test]
fn disk_full_is_reported_with_the_path_and_never_panics() {
    for args in [
        &["scenarios"][..],
        &["validate", "saa-mems"],
        &[
            "probe",
            "--preset",
            "mems-leg",
            "--instants",
            "0.0005",
            "--initial",
            "off",
            "--samples",
            "0.002",
        ],
    ] {
        let o = Command::new(bin())
            .args(args)
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?} > /dev/full: {:?} {}",
            o.status,
            stderr(&o)
        );
    }
    let d = scratch("enospc");
    let mnt = d.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let m = mnt.to_str().unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs", m])
        .status();
    assert!(
        mounted.is_ok_and(|s| s.success()),
        "mounting a tmpfs (needs root)"
    );
    // Fill it, so the launcher's first file (scenario.toml) finds no room.
    let mut filler = std::fs::File::create(mnt.join("filler")).unwrap();
    let _ = std::io::Write::write_all(&mut filler, &vec![1u8; 1 << 20]);
    drop(filler);
    let out = mnt.join("run");
    let o = pz(&["run", "open-loop-mems", "--out", out.to_str().unwrap()]);
    let _ = Command::new("umount").arg(m).status();
    refused(&o, &["No space left on device", out.to_str().unwrap()]);
}

/// A robot run with a friction drop at 0.05 s, 10 steps: a run to replay.
fn robot_run(out: &Path) {
    ok(&pz(&[
        "run",
        "hexapod-tripod-flat",
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--set",
        "plant.iterations=10",
        "--set",
        "plant.disturbances=[{t_s = 0.05, kind = \"friction\", value = 0.3}]",
    ]));
}

/// Makes the replay of the run in `dir` a 100 000-step one (hours of robot simulation): a
/// replay refused within a hang guard was refused before it ran.
fn long_replay(dir: &Path) {
    let p = dir.join("scenario.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    let long = text.replace("\niterations = 10\n", "\niterations = 100000\n");
    assert_ne!(long, text, "{}: no `iterations = 10` line", p.display());
    std::fs::write(p, long).unwrap();
}

fn copy_run(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for n in names(from) {
        std::fs::copy(from.join(&n), to.join(&n)).unwrap();
    }
}

/// Issue 16 (3): replay reads and checks everything before it runs, never writes over the
/// original, leaves nothing when it fails, and passes only on an identical hash.
#[test]
fn replay_checks_everything_first_and_never_passes_falsely() {
    let _robot = robot_lock();
    let d = scratch("replay");
    let orig = d.join("orig");
    robot_run(&orig);
    let od = orig.to_str().unwrap();
    // The good replay: beside the original (never inside it), no inject hint.
    let o = pz(&["replay", od]);
    ok(&o);
    assert!(
        stdout(&o).contains("identical to the original"),
        "{}",
        stdout(&o)
    );
    assert!(!stderr(&o).contains("piezogait inject"), "{}", stderr(&o));
    assert!(!orig.join("replay").exists());
    assert_eq!(names(&d).len(), 2, "{:?}", names(&d));
    // An edited seed: the hash differs, even with --out naming the original.
    let seed = d.join("seed");
    copy_run(&orig, &seed);
    let text = std::fs::read_to_string(seed.join("scenario.toml")).unwrap();
    std::fs::write(
        seed.join("scenario.toml"),
        text.replace("seed = 1", "seed = 2"),
    )
    .unwrap();
    let sd = seed.to_str().unwrap();
    refused(&pz(&["replay", sd, "--out", sd]), &["--out"]);
    refused(&pz(&["replay", sd]), &["differs"]);
    assert_eq!(
        names(&d).len(),
        3,
        "a failed replay left output: {:?}",
        names(&d)
    );
    // A broken event log, and missing or invalid summaries, are refused before running.
    type Breaks = fn(&Path);
    let cases: [(&str, Breaks); 7] = [
        ("events.csv", |r| {
            std::fs::remove_file(r.join("events.csv")).unwrap()
        }),
        ("events.csv", |r| {
            std::fs::remove_file(r.join("events.csv")).unwrap();
            std::fs::create_dir(r.join("events.csv")).unwrap();
        }),
        ("events.csv", |r| {
            std::fs::remove_file(r.join("events.csv")).unwrap();
            std::os::unix::fs::symlink("/dev/zero", r.join("events.csv")).unwrap();
        }),
        ("events.csv", |r| {
            std::fs::remove_file(r.join("events.csv")).unwrap();
            let st = Command::new("mkfifo")
                .arg(r.join("events.csv"))
                .status()
                .unwrap();
            assert!(st.success());
        }),
        ("events.csv", |r| {
            std::fs::write(r.join("events.csv"), b"\x00\xff\xfe binary").unwrap()
        }),
        ("line 2", |r| {
            let t = std::fs::read_to_string(r.join("events.csv")).unwrap();
            let (head, rows) = t.split_once('\n').unwrap();
            let (_, rest) = rows.split_once(',').unwrap();
            std::fs::write(r.join("events.csv"), format!("{head}\nfifty,{rest}")).unwrap();
        }),
        ("summary.json", |r| {
            std::fs::remove_file(r.join("summary.json")).unwrap()
        }),
    ];
    for (i, (needle, breakit)) in cases.iter().enumerate() {
        let r = d.join(format!("broken-{i}"));
        copy_run(&orig, &r);
        long_replay(&r);
        breakit(&r);
        let before = names(&d);
        let o = run_in(
            &root(),
            &["replay", r.to_str().unwrap()],
            Duration::from_secs(20),
        )
        .unwrap_or_else(|| panic!("case {i} ({needle}): not refused before the replay ran"));
        refused(&o, &[needle]);
        assert_eq!(names(&d), before, "case {i} left output");
    }
    // Issue 16 (19): an invalid summary.json is named.
    let r = d.join("bad-summary");
    copy_run(&orig, &r);
    std::fs::write(r.join("summary.json"), "{1: 2}").unwrap();
    refused(
        &pz(&["replay", r.to_str().unwrap()]),
        &[r.join("summary.json").to_str().unwrap()],
    );
}
