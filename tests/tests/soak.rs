//! Issue 16, defect 2, the soak (ignored: minutes; run it with
//! `cargo test --release -p piezogait-tests --test soak -- --ignored --nocapture`): blocking
//! 2-leg runs of `saa-mems --set plant.iterations=20000 --set plant.legs=2`, the command with
//! which about 15 % of runs stalled at 5–9 simulated s per wall s for ever (a swallowed
//! wake-up). A stalled run is one below 100 simulated s per wall s (healthy: ~1000–1800).
//! `SOAK_RUNS` runs (default 150).

use piezogait_tests::{run_ok, scratch};

#[test]
#[ignore]
fn blocking_runs_never_stall() {
    let runs: usize = std::env::var("SOAK_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(150);
    let (mut stalls, mut slowest) = (0, f64::INFINITY);
    for i in 0..runs {
        let d = scratch(&format!("soak-{i}"));
        let s = run_ok(
            "saa-mems",
            &d,
            &["--set", "plant.iterations=20000", "--set", "plant.legs=2"],
        );
        let rf = s["realtime_factor"].as_f64().unwrap();
        assert_eq!(s["wait"], "blocking");
        slowest = slowest.min(rf);
        if rf < 100.0 {
            stalls += 1;
            println!("run {i}: stalled at {rf:.1} simulated s per wall s");
        }
        let _ = std::fs::remove_dir_all(&d);
    }
    println!("{runs} blocking runs, {stalls} stalls; slowest {slowest:.0} simulated s per wall s");
    assert_eq!(stalls, 0);
}
