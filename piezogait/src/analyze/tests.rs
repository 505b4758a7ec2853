//! The subcommands end to end on small grids: files and fields written, bad flags named, no
//! output left behind on error.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{CommandFactory, Parser};

use super::args::{Planned, Preset};
use super::{
    AnalyzeCmd, bounds, command as run, compare, energy, ha_region, rate, saa_minima, sweep,
};

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    cmd: AnalyzeCmd,
}

fn parse(args: &[&str]) -> Result<AnalyzeCmd, clap::Error> {
    Cli::try_parse_from(std::iter::once("analyze").chain(args.iter().copied())).map(|c| c.cmd)
}

/// A fresh directory path (not created) under the system temp dir.
fn scratch(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    std::env::temp_dir().join(format!(
        "piezogait-analyze-test-{}-{tag}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ))
}

fn run_args(args: &[&str], out: &Path) -> anyhow::Result<()> {
    let mut v: Vec<&str> = args.to_vec();
    let o = out.to_str().unwrap().to_owned();
    v.extend(["--out", &o]);
    run(&parse(&v)?)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn assert_plots(dir: &Path, stem: &str) {
    let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
    assert_eq!(&png[..4], b"\x89PNG", "{stem}.png");
    let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
    assert!(svg.contains("<svg"), "{stem}.svg");
}

#[test]
fn ha_region_small_grid_writes_json_and_plots() {
    let root = scratch("ha");
    let out = root.join("nested/ha");
    run_args(
        &[
            "ha-region",
            "--preset",
            "macro-testbed",
            "--grid",
            "2,2,2",
            "--shift-fractions",
            "-1,1",
        ],
        &out,
    )
    .unwrap();
    let j = json(&out.join("ha-region.json"));
    assert_eq!(j["points"].as_array().unwrap().len(), 8);
    assert_eq!(j["config"]["tau_p_s"].as_array().unwrap().len(), 2);
    for k in [
        "row_counts",
        "region_count",
        "r_bounds",
        "gains",
        "elapsed_s",
    ] {
        assert!(j.get(k).is_some(), "missing {k}");
    }
    assert_eq!(j["dissertation"]["gamma_p"], 0.011);
    assert_eq!(j["closed_set"]["members"].as_array().unwrap().len(), 8);
    assert_eq!(j["closed_set"]["law"]["r"], 0.5);
    assert_eq!(j["comparison"].as_array().unwrap().len(), 4);
    let p = &j["points"][0];
    for k in ["tau_s", "z", "c_delta", "rows_ok", "valid"] {
        assert!(p.get(k).is_some(), "point lacks {k}");
    }
    assert_plots(&out, "ha-region-map");
    // Nothing but the results: no staging directory left next to them.
    let left: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("ha")]);
    std::fs::remove_dir_all(root).unwrap();
}

#[test]
fn bounds_writes_json_and_plots_for_both_presets() {
    let root = scratch("bounds");
    for preset in ["macro-testbed", "mems-leg"] {
        let out = root.join(preset);
        run_args(&["bounds", "--preset", preset], &out).unwrap();
        let j = json(&out.join("bounds.json"));
        let n = j["grid"]["nodes"].as_u64().unwrap() as usize;
        for k in [
            "t_s",
            "y",
            "c_delta",
            "y_changed",
            "c_delta_ic",
            "delta_state",
        ] {
            assert_eq!(j["series"][k].as_array().unwrap().len(), n, "{preset} {k}");
        }
        let rows = j["samples"].as_array().unwrap();
        assert!(!rows.is_empty());
        for r in rows {
            assert!(r["c_delta"].as_f64().unwrap() >= 0.0);
            assert!(r["c_delta_dt"].as_f64().unwrap() >= 0.0);
            assert!(r["c_delta_ic"].as_f64().unwrap() >= 0.0);
        }
        assert!(j["max_c_delta"].as_f64().unwrap() > 0.0);
        assert_plots(&out, "bounds");
    }
    // An explicit schedule with per-instant shifts and the marching solver.
    let out = root.join("explicit");
    run_args(
        &[
            "bounds",
            "--preset",
            "mems-leg",
            "--schedule",
            "0.0007,0.0011,0.0017",
            "--shift",
            "0,0.00002,-0.00002",
            "--solver",
            "march",
        ],
        &out,
    )
    .unwrap();
    let j = json(&out.join("bounds.json"));
    assert_eq!(j["iterations"], 1);
    let moved = j["changed_schedule"]["instants_s"][1].as_f64().unwrap();
    assert!((moved - 0.00112).abs() < 1e-15, "{moved}");
    std::fs::remove_dir_all(root).unwrap();
}

#[test]
fn saa_minima_coarse_grid_writes_json_and_plots() {
    let root = scratch("saa");
    let out = root.join("saa");
    run_args(
        &["saa-minima", "--preset", "mems-leg", "--tau-step", "0.0002"],
        &out,
    )
    .unwrap();
    let j = json(&out.join("saa-minima.json"));
    // Axes 0.2..1.8 ms by 0.2 ms: C(9, 3) ordered points.
    assert_eq!(j["summary"]["points"], 84);
    assert_eq!(j["points"].as_array().unwrap().len(), 84);
    for k in [
        "stationary_points",
        "free_output_range",
        "initial_box",
        "dissertation_box",
        "dissertation",
    ] {
        assert!(j["summary"].get(k).is_some(), "summary lacks {k}");
    }
    assert!(!j["comparison"].as_array().unwrap().is_empty());
    assert_plots(&out, "saa-minima-slice");
    assert_plots(&out, "saa-minima-outputs");
    std::fs::remove_dir_all(root).unwrap();
}

/// Flags clap rejects: the message names the flag and what is allowed.
#[test]
fn bad_flags_are_named_by_the_parser() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["ha-region", "--preset", "macro-testbed", "--grid", "0"],
            &["--grid", "1..=64"],
        ),
        (
            &["ha-region", "--preset", "mems-leg"],
            &["--preset", "macro-testbed"],
        ),
        (
            &["bounds", "--preset", "mems-leg", "--t-end", "0"],
            &["--t-end", "> 0"],
        ),
        (
            &["bounds", "--preset", "mems-leg", "--step", "abc"],
            &["--step", "finite"],
        ),
        (
            &["saa-minima", "--preset", "mems-leg", "--instants", "7"],
            &["--instants", "1..=4"],
        ),
        (
            &[
                "ha-region",
                "--preset",
                "macro-testbed",
                "--gains",
                "0.01,-1,0",
            ],
            &["--gains", ">= 0"],
        ),
        (
            &[
                "bounds",
                "--preset",
                "mems-leg",
                "--ha",
                "0.001,0.002,0.001",
                "--schedule",
                "0.001",
            ],
            &["--schedule", "--ha"],
        ),
    ];
    for (args, needles) in cases {
        let e = parse(args)
            .err()
            .unwrap_or_else(|| panic!("{args:?} parsed"));
        let msg = e.to_string();
        for n in *needles {
            assert!(msg.contains(n), "{args:?}: {msg:?} lacks {n:?}");
        }
    }
}

/// Flags only the run can check: a clear error naming the flag, and no output directory.
#[test]
fn bad_flags_fail_before_writing_anything() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &[
                "bounds",
                "--preset",
                "macro-testbed",
                "--ha",
                "0.002,0.010,0.008",
            ],
            &["--ha", "1/f_d"],
        ),
        (
            &[
                "bounds",
                "--preset",
                "macro-testbed",
                "--samples",
                "0.00833",
            ],
            &["--samples", "multiples of --step"],
        ),
        (
            &["bounds", "--preset", "mems-leg", "--shift", "0.001,0,0"],
            &["--shift", "nondecreasing"],
        ),
        (
            &["bounds", "--preset", "mems-leg", "--shift", "0,0,0,0"],
            &["--shift", "at most 3 values"],
        ),
        (
            &[
                "bounds", "--preset", "mems-leg", "--t-end", "1", "--step", "1e-6",
            ],
            &["--t-end/--step", "20000"],
        ),
        (
            &[
                "saa-minima",
                "--preset",
                "mems-leg",
                "--tau-step",
                "0.000015",
            ],
            &["--tau-step", "multiple of --step"],
        ),
        (
            &[
                "ha-region",
                "--preset",
                "macro-testbed",
                "--gains",
                "0.01,0.01",
            ],
            &["--gains", "three values"],
        ),
        (
            &["ha-region", "--preset", "macro-testbed", "--grid", "2,2"],
            &["--grid", "one number or three"],
        ),
        (
            &[
                "ha-region",
                "--preset",
                "macro-testbed",
                "--shift-fractions",
                "0,1",
            ],
            &["--shift-fractions", "non-zero"],
        ),
        (
            &[
                "ha-region",
                "--preset",
                "macro-testbed",
                "--shift-max",
                "0.1,0.1,0.1",
            ],
            &["--shift-max", "(0, 0.001]"],
        ),
    ];
    for (args, needles) in cases {
        let root = scratch("bad");
        let out = root.join("a/b/out");
        let e = run_args(args, &out)
            .err()
            .unwrap_or_else(|| panic!("{args:?} ran"));
        let msg = format!("{e:#}");
        for n in *needles {
            assert!(msg.contains(n), "{args:?}: {msg:?} lacks {n:?}");
        }
        assert!(!root.exists(), "{args:?} left {root:?}");
    }
}

#[test]
fn results_replace_only_their_own_files() {
    let out = scratch("keep");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // A bounds.json piezogait did not write is refused and left alone (issue 25 item 2).
    std::fs::write(out.join("bounds.json"), "old").unwrap();
    let e = run_args(&["bounds", "--preset", "mems-leg"], &out).unwrap_err();
    assert!(
        format!("{e:#}").contains("bounds.json exists and was not written by piezogait"),
        "{e:#}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("bounds.json")).unwrap(),
        "old"
    );
    std::fs::remove_file(out.join("bounds.json")).unwrap();
    run_args(&["bounds", "--preset", "mems-leg"], &out).unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(json(&out.join("bounds.json")).get("series").is_some());
    // A failing run leaves an existing directory as it was.
    let e = run_args(
        &["bounds", "--preset", "mems-leg", "--samples", "0.0021"],
        &out,
    );
    assert!(e.is_err());
    let mut names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            crate::staging::manifest::NAME,
            "bounds.json",
            "bounds.png",
            "bounds.svg",
            "notes.txt"
        ]
    );
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn help_teaches_equations_outputs_and_examples() {
    let mut cmd = Cli::command();
    for (sub, needles) in [
        (
            "bounds",
            &["(3.25b)", "(3.27)", "bounds.json", "Examples:"][..],
        ),
        (
            "ha-region",
            &[
                "(3.28)",
                "(3.30)",
                "(3.34)",
                "(3.29)",
                "ha-region.json",
                "Examples:",
            ],
        ),
        (
            "saa-minima",
            &["(3.50)", "Appendix C", "saa-minima.json", "Examples:"],
        ),
    ] {
        let help = cmd
            .find_subcommand_mut(sub)
            .unwrap()
            .render_long_help()
            .to_string();
        for n in needles {
            assert!(help.contains(n), "{sub} --help lacks {n:?}");
        }
    }
}

/// The Rust API's `new` gives what the command line gives without flags.
#[test]
fn new_gives_the_command_lines_defaults() {
    let same = |args: &[&str], new: AnalyzeCmd| {
        assert_eq!(
            format!("{:?}", parse(args).unwrap()),
            format!("{new:?}"),
            "{args:?}"
        );
    };
    same(
        &["bounds", "--preset", "mems-leg"],
        AnalyzeCmd::Bounds(bounds::BoundsArgs::new(Preset::MemsLeg)),
    );
    same(
        &["ha-region", "--preset", "macro-testbed"],
        AnalyzeCmd::HaRegion(ha_region::HaRegionArgs::new()),
    );
    same(
        &["saa-minima", "--preset", "mems-leg"],
        AnalyzeCmd::SaaMinima(saa_minima::SaaMinimaArgs::new()),
    );
    same(
        &["rate", "--controller", "saa"],
        AnalyzeCmd::Rate(rate::RateArgs::new(Planned::Saa)),
    );
    same(
        &["energy", "--controller", "saa"],
        AnalyzeCmd::Energy(energy::EnergyArgs::new(Planned::Saa)),
    );
    #[derive(Parser)]
    struct Sweep {
        #[command(flatten)]
        a: sweep::SweepArgs,
    }
    let s = Sweep::try_parse_from(["sweep", "saa-mems", "--seeds", "3"]).unwrap();
    assert_eq!(
        format!("{:?}", s.a),
        format!("{:?}", sweep::SweepArgs::new("saa-mems", 3))
    );
    #[derive(Parser)]
    struct Compare {
        #[command(flatten)]
        a: compare::CompareArgs,
    }
    let c = Compare::try_parse_from(["compare", "mems-leg"]).unwrap();
    assert_eq!(
        format!("{:?}", c.a),
        format!("{:?}", compare::CompareArgs::new(compare::Case::MemsLeg))
    );
}
