//! Issue 25 (2): no command replaces a file in its output directory that piezogait did not
//! write; the files piezogait wrote there earlier are replaced as before.

use std::path::Path;

use piezogait_tests::scratch;

use super::common::{names, ok, pz, refused};

/// A quick sweep (2 seeds of 5 motions) into `out`.
fn sweep_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "sweep",
        "saa-mems",
        "--seeds",
        "2",
        "--set",
        "plant.iterations=5",
    ];
    v.extend_from_slice(&["--out", out]);
    v.extend_from_slice(extra);
    v
}

/// `dir/name` holds the user's text, and the refusal named it.
fn kept_and_named(o: &std::process::Output, dir: &Path, name: &str) {
    let p = dir.join(name);
    refused(
        o,
        &[
            &format!("{} exists and was not written by piezogait", p.display()),
            "move it or choose another --out",
        ],
    );
    assert_eq!(std::fs::read_to_string(&p).unwrap(), "mine", "{p:?}");
}

#[test]
fn sweep_and_merge_never_replace_a_users_own_sweep_files() {
    let d = scratch("outdir-sweep");
    // A sweep's own files are replaced by the next sweep.
    let own = d.join("own");
    let own_s = own.to_str().unwrap();
    ok(&pz(&sweep_args(own_s, &[])));
    ok(&pz(&sweep_args(own_s, &[])));
    // A user's own sweep.json: refused before the runs, kept.
    let mine = d.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("sweep.json"), "mine").unwrap();
    kept_and_named(
        &pz(&sweep_args(mine.to_str().unwrap(), &[])),
        &mine,
        "sweep.json",
    );
    assert_eq!(names(&mine), ["sweep.json"]);
    // merge: the shards are there, but the user's sweep.csv is in the way.
    let sh = d.join("shards");
    let sh_s = sh.to_str().unwrap();
    ok(&pz(&sweep_args(sh_s, &["--shard", "0/1"])));
    std::fs::write(sh.join("sweep.csv"), "mine").unwrap();
    let before = names(&sh);
    kept_and_named(&pz(&["merge", sh_s]), &sh, "sweep.csv");
    assert_eq!(names(&sh), before);
    std::fs::remove_file(sh.join("sweep.csv")).unwrap();
    ok(&pz(&["merge", sh_s]));
    ok(&pz(&["merge", sh_s]));
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn compare_analyses_benches_and_slurm_never_replace_a_users_own_files() {
    let d = scratch("outdir-others");
    let mine = |sub: &str, name: &str| {
        let dir = d.join(sub);
        std::fs::create_dir_all(dir.join(name).parent().unwrap()).unwrap();
        std::fs::write(dir.join(name), "mine").unwrap();
        dir
    };
    let c = mine("compare", "compare-mems-leg.csv");
    let o = pz(&["compare", "mems-leg", "--out", c.to_str().unwrap()]);
    kept_and_named(&o, &c, "compare-mems-leg.csv");
    assert_eq!(names(&c), ["compare-mems-leg.csv"]);

    // An offline analysis refuses at its commit, leaving nothing changed.
    let b = mine("bounds", "bounds.png");
    let bounds = || {
        let out = b.to_str().unwrap();
        pz(&["analyze", "bounds", "--preset", "mems-leg", "--out", out])
    };
    kept_and_named(&bounds(), &b, "bounds.png");
    assert_eq!(names(&b), ["bounds.png"]);
    std::fs::remove_file(b.join("bounds.png")).unwrap();
    ok(&bounds());
    ok(&bounds());

    let s = mine("slurm", "slurm/merge.sbatch");
    let o = pz(&[
        "slurm",
        "sweep",
        "saa-mems",
        "--seeds",
        "4",
        "--array",
        "2",
        "--out",
        s.to_str().unwrap(),
        "--dry-run",
    ]);
    kept_and_named(&o, &s.join("slurm"), "merge.sbatch");
    assert_eq!(names(&s.join("slurm")), ["merge.sbatch"]);

    let r = mine("bench", "report.json");
    let report = r.join("report.json");
    let o = pz(&[
        "bench",
        "analyze",
        "--grid",
        "2,2,2",
        "--out",
        report.to_str().unwrap(),
    ]);
    kept_and_named(&o, &r, "report.json");
    let _ = std::fs::remove_dir_all(d);
}
