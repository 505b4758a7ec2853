use std::path::{Path, PathBuf};

use super::*;

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piezogait-staging-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

fn run_file(n: &str) -> bool {
    n.ends_with(".csv") || n.ends_with(".png")
}

fn host_file(n: &str) -> bool {
    n.ends_with(".host.json")
}

#[test]
fn dropped_uncommitted_leaves_nothing_it_created() {
    for how in 0..3 {
        let root = scratch(&format!("drop-{how}"));
        let out = root.join("a/b/out");
        {
            let s = match how {
                0 => Staging::beside(&out).unwrap(),
                1 => Staging::inside(&out, "r1", run_file).unwrap(),
                _ => Staging::new_run(&out, "r1", true).unwrap(),
            };
            s.write("x.json", b"{}").unwrap();
        }
        assert!(!root.exists(), "placement {how}: {root:?} left");
    }
}

/// Issue 16 (17): a re-run replaces every file the earlier run wrote (a stale plot too),
/// and leaves alone the files piezogait did not write.
#[test]
fn a_run_replaces_the_earlier_run_whole_and_nothing_else() {
    let out = scratch("rerun");
    let s = Staging::inside(&out, "r1", run_file)
        .unwrap()
        .skipping(host_file);
    s.write("old.csv", b"old").unwrap();
    s.write("plot.png", b"png").unwrap();
    s.write("plant.host.json", b"{}").unwrap();
    s.commit().unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let s = Staging::inside(&out, "r2", run_file)
        .unwrap()
        .skipping(host_file);
    s.write("new.csv", b"new").unwrap();
    s.commit().unwrap();
    assert_eq!(names(&out), [manifest::NAME, "new.csv", "notes.txt"]);
    let m = Manifest::read(&out).unwrap();
    assert_eq!(m.owned_by("run").collect::<Vec<_>>(), ["new.csv"]);
    std::fs::remove_dir_all(out).unwrap();
}

/// Issue 16 (1): a file of a run's kind that piezogait did not write is never deleted or
/// replaced: the run is refused before it starts.
#[test]
fn a_foreign_file_in_the_way_is_refused_and_kept() {
    let out = scratch("foreign");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.csv"), "d").unwrap();
    let e = Staging::inside(&out, "r1", run_file)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("keep.csv") && e.contains("not written by piezogait"),
        "{e}"
    );
    assert_eq!(names(&out), ["keep.csv"]);
    assert_eq!(std::fs::read_to_string(out.join("keep.csv")).unwrap(), "d");
    std::fs::remove_dir_all(out).unwrap();
}

/// Issue 16 (8): a commit that fails after it started moving files restores the earlier
/// results whole and names the path it failed on. The failure: the manifest's temporary
/// file cannot be written (a directory is in its place), after every new file moved in.
#[test]
fn a_failed_commit_restores_the_earlier_results() {
    let out = scratch("restore");
    let s = Staging::inside(&out, "r1", run_file).unwrap();
    s.write("a.csv", b"first").unwrap();
    s.write("b.csv", b"first").unwrap();
    s.commit().unwrap();
    let before = names(&out);
    let blocker = out.join(format!("{}.r2", manifest::NAME));
    std::fs::create_dir_all(blocker.join("x")).unwrap();
    let s = Staging::inside(&out, "r2", run_file).unwrap();
    s.write("a.csv", b"second").unwrap();
    s.write("c.csv", b"second").unwrap();
    let e = format!("{:#}", s.commit().unwrap_err());
    assert!(e.contains(&blocker.display().to_string()), "{e}");
    assert!(e.contains("nothing was changed"), "{e}");
    std::fs::remove_dir_all(&blocker).unwrap();
    assert_eq!(names(&out), before);
    assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "first");
    assert_eq!(std::fs::read_to_string(out.join("b.csv")).unwrap(), "first");
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_new_run_directory_is_renamed_into_place_and_latest_follows() {
    let parent = scratch("newrun");
    for id in ["r1", "r2"] {
        let s = Staging::new_run(&parent, id, true)
            .unwrap()
            .skipping(host_file);
        s.write("summary.json", id.as_bytes()).unwrap();
        s.write("plant.host.json", b"{}").unwrap();
        assert_eq!(s.commit().unwrap(), parent.join(id));
        assert_eq!(names(&parent.join(id)), [manifest::NAME, "summary.json"]);
        assert_eq!(
            std::fs::read_link(parent.join("latest")).unwrap(),
            Path::new(id)
        );
    }
    assert_eq!(names(&parent), ["latest", "r1", "r2"]);
    // A `latest` of the user's own is never replaced.
    std::fs::remove_file(parent.join("latest")).unwrap();
    std::fs::write(parent.join("latest"), "mine").unwrap();
    let s = Staging::new_run(&parent, "r3", true).unwrap();
    s.write("summary.json", b"r3").unwrap();
    s.commit().unwrap();
    assert_eq!(
        std::fs::read_to_string(parent.join("latest")).unwrap(),
        "mine"
    );
    std::fs::remove_dir_all(parent).unwrap();
}

#[test]
fn manifests_never_name_another_directory() {
    for bad in ["../x", "a/b", "", ".", ".."] {
        assert!(!manifest::is_plain_name(bad), "{bad:?}");
    }
    let d = scratch("manifest");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join(manifest::NAME), "run\t../victim.csv\n").unwrap();
    assert!(Manifest::read(&d).is_err());
    std::fs::remove_dir_all(d).unwrap();
}

/// Issue 25 (2): an analysis's commit replaces its own earlier file of a name, and refuses
/// (before the work, and again at the commit) one of that name piezogait did not write.
#[test]
fn an_analysis_never_replaces_a_foreign_file_of_its_names() {
    let out = scratch("analysis-foreign");
    for text in ["first", "second"] {
        let s = Staging::beside(&out).unwrap();
        s.refuse_foreign(&["sweep.json"]).unwrap();
        s.write("sweep.json", text.as_bytes()).unwrap();
        s.commit().unwrap();
    }
    std::fs::write(out.join("sweep.csv"), "mine").unwrap();
    let s = Staging::beside(&out).unwrap();
    let e = s.refuse_foreign(&["sweep.json", "sweep.csv"]).unwrap_err();
    let named = format!(
        "{} exists and was not written",
        out.join("sweep.csv").display()
    );
    assert!(e.to_string().contains(&named), "{e}");
    s.write("sweep.json", b"third").unwrap();
    s.write("sweep.csv", b"third").unwrap();
    let e = format!("{:#}", s.commit().unwrap_err());
    assert!(e.contains(&named), "{e}");
    assert_eq!(names(&out), [manifest::NAME, "sweep.csv", "sweep.json"]);
    let read = |n: &str| std::fs::read_to_string(out.join(n)).unwrap();
    assert_eq!(
        (read("sweep.json"), read("sweep.csv")),
        ("second".into(), "mine".into())
    );
    std::fs::remove_dir_all(out).unwrap();
}

/// Issue 25 (2): a single result file (a benchmark's report) is written the same way.
#[test]
fn a_result_file_replaces_its_own_and_refuses_a_foreign_one() {
    let d = scratch("result-file");
    let report = d.join("out/bench.json");
    refuse_foreign_file(&report).unwrap();
    write_file(&report, b"1").unwrap();
    refuse_foreign_file(&report).unwrap();
    write_file(&report, b"2").unwrap();
    assert_eq!(std::fs::read_to_string(&report).unwrap(), "2");
    std::fs::write(d.join("out/mine.json"), "mine").unwrap();
    let mine = d.join("out/mine.json");
    assert!(refuse_foreign_file(&mine).is_err());
    assert!(write_file(&mine, b"x").is_err());
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "mine");
    assert_eq!(names(&d), ["out"]);
    std::fs::remove_dir_all(d).unwrap();
}

/// Issue 25 (3): while one staging holds a directory a second is refused at once, naming
/// the directory and the holder; the lock file is never a result and goes with the commit.
#[test]
fn a_second_writer_is_refused_while_the_first_holds_the_directory() {
    let out = scratch("locked");
    let held = format!(
        "{} is being written by another piezogait process (pid {})",
        out.display(),
        std::process::id()
    );
    let first = Staging::inside(&out, "r1", run_file).unwrap();
    for second in [
        Staging::inside(&out, "r2", run_file).err(),
        Staging::beside(&out).err(),
    ] {
        let e = second.expect("a second writer was let in").to_string();
        assert!(e.contains(&held), "{e}");
    }
    first.write("a.csv", b"1").unwrap();
    first.commit().unwrap();
    assert_eq!(names(&out), [manifest::NAME, "a.csv"]);
    // A lock file left by a killed writer has no holder: the next writer takes it.
    std::fs::write(out.join(lock::NAME), "4194303\n").unwrap();
    let s = Staging::beside(&out).unwrap();
    s.write("b.json", b"{}").unwrap();
    s.commit().unwrap();
    assert_eq!(names(&out), [manifest::NAME, "a.csv", "b.json"]);
    let m = Manifest::read(&out).unwrap();
    assert!(!m.lists(lock::NAME));
    std::fs::remove_dir_all(out).unwrap();
}
