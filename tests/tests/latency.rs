//! Issue 15: controller latency in simulation time, with the real binaries. A latency that
//! delays programs changes the trajectory and is deterministic across repeats, `--in-process`,
//! both wait strategies and debug jitter; one the rest between steps absorbs changes nothing;
//! bad values are refused naming the field; `analyze latency` writes what it promises.

use piezogait_tests::{hash, piezogait_cmd, run_ok, scratch};

/// Busy-waiting runs take this so they do not compete for the 2 cores.
static CPU: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// PWM closes the loop every 1 ms sample: 0.3 ms (+ up to 0.1 ms jitter) delays every command.
const LATE: [&str; 6] = [
    "--set",
    "controller.latency_s=3e-4",
    "--set",
    "controller.latency_jitter_s=1e-4",
    "--set",
    "plant.iterations=3",
];

#[test]
fn a_delaying_latency_changes_the_hash_identically_in_every_mode() {
    let _cpu = CPU.lock().unwrap_or_else(|e| e.into_inner());
    let none = hash(&run_ok("pwm-mems", &scratch("lat-none"), &LATE[4..]));
    let late = hash(&run_ok("pwm-mems", &scratch("lat-late"), &LATE));
    assert_ne!(late, none, "a delayed program changes the trajectory");
    let variants: [&[&str]; 4] = [
        &[],
        &["--in-process"],
        &["--set", "run.wait=spin"],
        &["--debug-jitter-us", "200"],
    ];
    for (i, v) in variants.iter().enumerate() {
        let mut a = LATE.to_vec();
        a.extend_from_slice(v);
        let h = hash(&run_ok("pwm-mems", &scratch(&format!("lat-{i}")), &a));
        assert_eq!(h, late, "{v:?}");
    }
    let mut other = LATE.to_vec();
    other.extend_from_slice(&["--set", "run.seed=2"]);
    let h = hash(&run_ok("pwm-mems", &scratch("lat-seed"), &other));
    assert_ne!(h, late, "another seed draws other jitter (and noise)");
}

#[test]
fn the_rest_between_steps_absorbs_an_iterative_controllers_latency() {
    // saa-mems samples at 2 ms of a 200 ms step: its next program is due 198 ms later.
    let sets = |l: &str| vec!["--set".to_owned(), format!("controller.latency_s={l}")];
    let run = |name: &str, l: &str| {
        let s = sets(l);
        let args: Vec<&str> = s.iter().map(String::as_str).collect();
        hash(&run_ok("saa-mems", &scratch(name), &args))
    };
    let zero = run("rest-0", "0");
    assert_eq!(
        run("rest-100ms", "0.1"),
        zero,
        "a latency inside the rest delays nothing"
    );
    assert_ne!(
        run("rest-199ms", "0.199"),
        zero,
        "past the rest the motion starts late"
    );
}

#[test]
fn bad_latencies_are_refused_naming_the_field() {
    for (value, want) in [
        ("controller.latency_s=-1e-3", "controller.latency_s"),
        (
            "controller.latency_jitter_s=nan",
            "controller.latency_jitter_s",
        ),
        ("controller.latency_s=0.2", "plant.step_period_s"),
    ] {
        let o = piezogait_cmd(&["validate", "saa-mems", "--set", value]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{value} accepted");
        assert!(err.contains(want), "{value}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn analyze_latency_writes_json_csv_plot_and_the_budget() {
    let _cpu = CPU.lock().unwrap_or_else(|e| e.into_inner());
    let out = scratch("an-lat").join("lat");
    let o = piezogait_cmd(&[
        "analyze",
        "latency",
        "--controller",
        "lqg",
        "--latencies-s",
        "2e-4,1e-3",
        "--seeds",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("| controller | compute p99.9 | round trip p99.9 |"),
        "{stdout}"
    );
    for f in ["latency.json", "latency.csv", "latency.png", "latency.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("latency.json")).unwrap()).unwrap();
    let line = &j["lines"][0];
    let cells = line["cells"].as_array().unwrap();
    let lat: Vec<f64> = cells
        .iter()
        .map(|c| c["latency_s"].as_f64().unwrap())
        .collect();
    assert_eq!(lat, [0.0, 2e-4, 1e-3], "0 is added and the grid sorted");
    // Feedback on every sample: the RMS error grows with the latency.
    let rms: Vec<f64> = cells
        .iter()
        .map(|c| c["mean_rms_error"].as_f64().unwrap())
        .collect();
    assert!(rms[0] < rms[1] && rms[1] < rms[2], "{rms:?}");
    assert!(line["budget"]["compute_p999_ns"].as_u64().is_some());
    assert!(line["budget"]["round_trip_p999_ns"].as_u64().is_some());
    assert_eq!(line["tolerated"]["latency_s"].as_f64(), Some(2e-4));
    let csv = std::fs::read_to_string(out.join("latency.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 1 + 3);
    let width = rows[0].split(',').count();
    assert!(rows.iter().all(|r| r.split(',').count() == width), "{csv}");
}
