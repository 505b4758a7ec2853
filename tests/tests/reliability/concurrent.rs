//! Issue 25 (3): concurrent writers into one `--out` are told plainly that another process
//! holds it; the directory ends with one whole run.

use std::os::unix::io::AsRawFd;
use std::process::{Command, Stdio};

use piezogait_tests::{root, scratch};

use super::common::{bin, names, pz, refused, stderr};

const HELD: &str = "is being written by another piezogait process (pid ";

#[test]
fn concurrent_runs_into_one_out_are_refused_plainly_and_one_run_remains() {
    let d = scratch("concurrent-runs");
    let out = d.join("same");
    let args = ["run", "saa-mems", "--set", "plant.iterations=5", "--out"];
    let children: Vec<_> = (0..8)
        .map(|_| {
            Command::new(bin())
                .current_dir(root())
                .args(args)
                .arg(&out)
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("starting piezogait")
        })
        .collect();
    let outputs: Vec<_> = children
        .into_iter()
        .map(|c| c.wait_with_output().expect("waiting"))
        .collect();
    let mut succeeded = 0;
    for o in &outputs {
        if o.status.success() {
            succeeded += 1;
        } else {
            refused(
                o,
                &[&format!("{} {HELD}", out.display()), "choose another --out"],
            );
            assert_eq!(stderr(o).matches("error").count(), 1, "{}", stderr(o));
        }
    }
    assert!(succeeded >= 1, "no run got the directory");
    // One whole run: exactly the files its manifest lists, nothing half-moved or locked.
    let manifest = std::fs::read_to_string(out.join(".piezogait-manifest")).unwrap();
    let mut listed: Vec<String> = manifest
        .lines()
        .map(|l| l.split_once('\t').unwrap().1.to_owned())
        .collect();
    listed.push(".piezogait-manifest".to_owned());
    listed.sort();
    assert_eq!(names(&out), listed);
    assert!(listed.iter().any(|n| n == "summary.json"), "{listed:?}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_directory_locked_by_another_process_is_refused_and_left_alone() {
    let d = scratch("locked-out");
    let out = d.join("held");
    std::fs::create_dir_all(&out).unwrap();
    let lock = std::fs::File::create(out.join(".piezogait.lock")).unwrap();
    // SAFETY: flock on a descriptor this test owns.
    assert_eq!(
        unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) },
        0
    );
    std::fs::write(
        out.join(".piezogait.lock"),
        format!("{}\n", std::process::id()),
    )
    .unwrap();
    let o = out.to_str().unwrap();
    let held = format!("{o} {HELD}{})", std::process::id());
    for args in [
        vec!["run", "saa-mems", "--set", "plant.iterations=5", "--out", o],
        vec![
            "sweep",
            "saa-mems",
            "--seeds",
            "2",
            "--set",
            "plant.iterations=5",
            "--out",
            o,
        ],
    ] {
        refused(&pz(&args), &[&held]);
        assert_eq!(names(&out), [".piezogait.lock"]);
    }
    drop(lock);
    let _ = std::fs::remove_dir_all(d);
}
