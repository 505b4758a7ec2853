//! Issue 25: the Slurm scripts `piezogait slurm sweep ... --dry-run` writes when `--out` or
//! the working directory holds shell or sbatch metacharacters: every directive value quoted
//! as sbatch reads it and every command word as bash does, or the path refused naming the
//! argument (a newline, which no directive or comment can hold, ran `touch`). Needs no Slurm.
//! `PIEZOGAIT_UNDER_TEST=/path/to/piezogait` runs these against another build.

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use piezogait_tests::scratch;

fn bin() -> PathBuf {
    piezogait_tests::under_test()
}

/// `piezogait slurm sweep saa-mems --seeds 4 --array 2 --dry-run --out OUT`, run in `cwd`.
fn slurm_dry(cwd: &Path, out: &OsStr) -> Output {
    Command::new(bin())
        .current_dir(cwd)
        .args(["slurm", "sweep", "saa-mems", "--seeds", "4", "--array", "2"])
        .args(["--dry-run", "--out"])
        .arg(out)
        .output()
        .expect("running piezogait")
}

/// Every file named PWNED under `d` (what an injected `touch PWNED` makes).
fn pwned(d: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(d).unwrap().filter_map(|e| e.ok()) {
        let p = e.path();
        if p.is_dir() {
            found.extend(pwned(&p));
        } else if e.file_name() == "PWNED" {
            found.push(p);
        }
    }
    found
}

#[test]
fn a_path_no_directive_can_hold_is_refused_naming_it() {
    let d = scratch("scripts-refused");
    let lf = d.join("o\ntouch PWNED\n");
    let not_utf8 = d.join(OsStr::from_bytes(b"o\xff"));
    for (out, why) in [(&lf, "a newline"), (&not_utf8, "not valid UTF-8")] {
        let o = slurm_dry(&d, out.as_os_str());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{out:?} accepted");
        assert!(e.contains("--out") && e.contains(why), "{out:?}: {e}");
        assert!(e.contains("allowed: a UTF-8 path"), "{e}");
        assert!(!out.exists(), "a refused --out is not created");
    }
    // The working directory is each script's --chdir.
    let cw = d.join("cw\ntouch PWNED\n");
    std::fs::create_dir_all(&cw).unwrap();
    let o = slurm_dry(&cw, d.join("o").as_os_str());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a newline in the directory accepted");
    assert!(
        e.contains("the current directory") && e.contains("a newline"),
        "{e}"
    );
    assert!(!d.join("o").exists());
    assert!(pwned(&d).is_empty());
    let _ = std::fs::remove_dir_all(&d);
}

/// The lines bash runs (neither blank nor comments).
fn commands(script: &str) -> Vec<&str> {
    (script.lines())
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .collect()
}

/// The words the script's `exec` line runs, as bash expands them, in the empty directory
/// `dir` (which must stay empty: nothing else ran).
fn exec_words(script: &str, dir: &Path) -> Vec<String> {
    std::fs::create_dir_all(dir).unwrap();
    let file = dir.join("script.sh");
    std::fs::write(&file, script.replace("\nexec ", "\nprintf '%s\\n' ")).unwrap();
    let syntax = Command::new("bash").arg("-n").arg(&file).status().unwrap();
    assert!(syntax.success(), "bash -n fails on\n{script}");
    let o = Command::new("bash")
        .arg(&file)
        .current_dir(dir)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env_remove("SLURM_CPUS_PER_TASK")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_file(&file).unwrap();
    assert_eq!(std::fs::read_dir(dir).unwrap().count(), 0, "{script}");
    let text = String::from_utf8(o.stdout).unwrap();
    text.lines().map(str::to_owned).collect()
}

/// `"…"` as sbatch reads a directive's value (a backslash escapes the next character).
fn directive_value(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

#[test]
fn metacharacters_in_out_and_the_directory_stay_one_word() {
    let d = scratch("scripts-quoted");
    for (n, hostile) in [
        "o $(touch PWNED)",
        "o `touch PWNED`",
        "o'; touch PWNED; '",
        "o\"; touch PWNED; \"",
        "o a b",
        "o#c;touch PWNED",
        "o%j",
    ]
    .into_iter()
    .enumerate()
    {
        let cwd = d.join(format!("cw {hostile}"));
        std::fs::create_dir_all(&cwd).unwrap();
        let o = slurm_dry(&cwd, OsStr::new(hostile));
        assert!(
            o.status.success(),
            "{hostile:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let out = cwd.join(hostile);
        let (cwd_s, out_s) = (cwd.to_str().unwrap(), out.to_str().unwrap());
        let read = |f: &str| std::fs::read_to_string(out.join("slurm").join(f)).unwrap();
        let (shards, merge) = (read("shards.sbatch"), read("merge.sbatch"));
        for (script, log) in [(&shards, "shard-%a.log"), (&merge, "merge.log")] {
            let logs = format!("{}/slurm/{log}", out_s.replace('%', "%%"));
            for line in [
                format!("#SBATCH --chdir={}\n", directive_value(cwd_s)),
                format!("#SBATCH --output={}\n", directive_value(&logs)),
            ] {
                assert!(
                    script.contains(&line),
                    "{hostile:?}: no {line:?} in\n{script}"
                );
            }
            let c = commands(script);
            assert!(c.len() == 2 && c[0] == "set -eu", "{hostile:?}: {c:?}");
        }
        let run = d.join(format!("run-{n}"));
        let words = exec_words(&shards, &run);
        let want = [
            "sweep",
            "saa-mems",
            "--seeds",
            "4",
            "--first-seed",
            "1",
            "--out",
            out_s,
            "--shard",
            "1/2",
            "--jobs",
            "1",
        ];
        assert_eq!(words[1..], want, "{hostile:?}");
        assert_eq!(exec_words(&merge, &run)[1..], ["merge", out_s]);
    }
    assert!(pwned(&d).is_empty(), "{:?}", pwned(&d));
    let _ = std::fs::remove_dir_all(&d);
}
