//! Issue 13's acceptance for the live view: with `--view`, a viewer that takes the connection
//! and never reads, or no viewer at all, leaves the run as it is without `--view` — the same
//! trajectory hash and the same `frames.csv` — because the plant offers frames on a lossy
//! stream it never waits on, and the launcher stops a stuck forwarder after
//! `FINISH_WITHIN`, removing what it held in shared memory. (Wall time: measured by hand and
//! reported in the README, never asserted.)

use std::net::TcpListener;

use piezogait_tests::{hash, run_ok, scratch};

#[test]
fn the_live_view_never_changes_the_run() {
    let dir = scratch("view-live");
    let args = ["--set", "plant.iterations=25"];
    let plain = run_ok("hexapod-tripod-flat", &dir.join("plain"), &args);
    let frames = |d: &str| std::fs::read(dir.join(d).join("frames.csv")).unwrap();

    // A "viewer" that accepts connections and never reads a byte.
    let deaf = TcpListener::bind("127.0.0.1:9876");
    let mut with_view = args.to_vec();
    with_view.push("--view");
    let stuck = run_ok("hexapod-tripod-flat", &dir.join("stuck"), &with_view);
    assert_eq!(hash(&stuck), hash(&plain), "a viewer that never reads");
    assert_eq!(frames("stuck"), frames("plain"));
    assert_eq!(stuck["lost_messages"], 0);
    if deaf.is_err() {
        eprintln!("port 9876 was taken: the first --view run met whatever listens there");
    }
    drop(deaf);

    // Nothing listens now (and `rerun` is not on the tests' PATH, or it starts one).
    let none = run_ok("hexapod-tripod-flat", &dir.join("none"), &with_view);
    assert_eq!(hash(&none), hash(&plain), "no viewer");
    assert_eq!(frames("none"), frames("plain"));
    let _ = std::fs::remove_dir_all(&dir);
}
