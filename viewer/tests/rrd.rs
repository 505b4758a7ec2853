//! Issue 13's acceptance for recordings: the `.rrd` of a short hexapod run, decoded with
//! rerun's own reader, has the entities the viewer shows, one `world/body` pose per row of
//! `frames.csv` over the same simulation-time range, and a replay of the run gives the same
//! recording content (everything but rerun's random row and chunk ids).

use std::collections::BTreeSet;
use std::path::Path;

use piezogait_tests::{piezogait_cmd, run_ok, scratch};
use plant_proc::robot::frames::Frames;
use rerun::{ChunkStore, ChunkStoreConfig, EntityPath, TimelineName};

fn recording(path: &Path) -> ChunkStore {
    let mut f = std::fs::File::open(path).unwrap();
    let stores = ChunkStore::from_rrd_reader(&ChunkStoreConfig::DEFAULT, &mut f).unwrap();
    let mut recordings: Vec<ChunkStore> = stores
        .into_values()
        .filter(|s| s.id().is_recording())
        .collect();
    assert_eq!(
        recordings.len(),
        1,
        "one recording store (and its blueprint)"
    );
    recordings.pop().unwrap()
}

/// Every row of every entity as text, sorted: what the recording holds, without ids.
fn content(store: &ChunkStore) -> Vec<String> {
    let (sim, frame) = (
        TimelineName::from_static_str("sim_time"),
        TimelineName::from_static_str("frame"),
    );
    let mut rows = Vec::new();
    for chunk in store.iter_physical_chunks() {
        let t = |name: &TimelineName, i: usize| {
            chunk
                .timelines()
                .get(name)
                .map_or(i64::MIN, |c| c.times_raw()[i])
        };
        let mut comps: Vec<_> = chunk.components().iter().collect();
        comps.sort_by_key(|(id, _)| id.to_string());
        for i in 0..chunk.num_rows() {
            let mut row = format!("{} {} {}", chunk.entity_path(), t(&sim, i), t(&frame, i));
            for (id, col) in &comps {
                row.push_str(&format!(" {id}={:?}", col.list_array.value(i)));
            }
            rows.push(row);
        }
    }
    rows.sort();
    rows
}

#[test]
fn a_hexapod_recording_has_every_frame_and_replays_identically() {
    let dir = scratch("view-rrd");
    let run = dir.join("run");
    run_ok(
        "hexapod-tripod-flat",
        &run,
        &["--set", "plant.iterations=10"],
    );
    let text = std::fs::read_to_string(run.join("frames.csv")).unwrap();
    let frames = Frames::parse(&text).unwrap();
    assert_eq!(frames.layout.legs, 6);
    // 1 kHz over the run (10 steps of 20 ms after the robot's settling time): one frame
    // per simulated millisecond.
    let (t0, t1) = (
        frames.rows().next().unwrap()[0],
        frames.rows().last().unwrap()[0],
    );
    assert!(t1 - t0 >= 0.19, "frames over {t0}..{t1} s");
    let expected = ((t1 - t0) * 1000.0).round() as usize + 1;
    assert!(
        frames.len().abs_diff(expected) <= 1,
        "{} frames over {t0}..{t1} s",
        frames.len()
    );

    let rrd = dir.join("run.rrd");
    viewer::write_rrd(&run, &rrd).unwrap();
    let store = recording(&rrd);
    let entities: BTreeSet<String> = store
        .all_entities_sorted()
        .iter()
        .map(|e| e.to_string())
        .collect();
    for e in [
        "/world/terrain",
        "/world/body",
        "/world/legs",
        "/world/feet",
        "/world/contacts",
        "/world/path",
        "/joints/leg0/lift/angle",
        "/joints/leg5/swing/input",
        "/joints/leg3/lift/edges",
        "/joints/leg3/lift/samples",
        "/joints/leg4/swing/target",
        "/errors/leg2/swing",
        "/power/leg1/sensing",
    ] {
        assert!(entities.contains(e), "{e} missing from {entities:?}");
    }
    let body = EntityPath::from("world/body");
    let frame = TimelineName::from_static_str("frame");
    let r = store.entity_time_range(&frame, &body).unwrap();
    assert_eq!(
        (r.min.as_i64(), r.max.as_i64()),
        (0, frames.len() as i64 - 1)
    );
    let poses: usize = store
        .iter_physical_chunks()
        .filter(|c| c.entity_path() == &body && !c.is_static())
        .map(|c| c.num_rows())
        .sum();
    assert_eq!(poses, frames.len());
    let sim = store
        .entity_time_range(&TimelineName::from_static_str("sim_time"), &body)
        .unwrap();
    let first = frames.rows().next().unwrap()[0];
    let last = frames.rows().last().unwrap()[0];
    assert_eq!(sim.min.as_i64(), (first * 1e9).round() as i64);
    assert_eq!(sim.max.as_i64(), (last * 1e9).round() as i64);

    // A replay writes the same frames, byte for byte, and the same recording.
    let again = dir.join("replay");
    let o = piezogait_cmd(&[
        "replay",
        run.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text2 = std::fs::read_to_string(again.join("frames.csv")).unwrap();
    assert!(text == text2, "frames.csv differs in the replay");
    let rrd2 = dir.join("replay.rrd");
    viewer::write_rrd(&again, &rrd2).unwrap();
    let (a, b) = (content(&store), content(&recording(&rrd2)));
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the replay's recording differs");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 25 (2): `piezogait view` never replaces a file piezogait did not write (a user's
/// own FILE.rrd is refused before the viewer runs, and kept); its own recording is replaced
/// by the next one.
#[test]
fn view_never_replaces_a_users_own_recording() {
    let dir = scratch("view-own-file");
    let run = dir.join("run");
    run_ok(
        "hexapod-tripod-flat",
        &run,
        &["--set", "plant.iterations=2"],
    );
    let out = dir.join("recordings");
    std::fs::create_dir_all(&out).unwrap();
    let mine = out.join("mine.rrd");
    std::fs::write(&mine, "mine").unwrap();
    let (run_s, mine_s) = (run.to_str().unwrap(), mine.to_str().unwrap());
    let o = piezogait_cmd(&["view", run_s, "--out", mine_s]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains(&format!("{mine_s} exists and was not written by piezogait")),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "mine");
    let own = out.join("own.rrd");
    let own_s = own.to_str().unwrap();
    for _ in 0..2 {
        let o = piezogait_cmd(&["view", run_s, "--out", own_s]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(!recording(&own).all_entities_sorted().is_empty());
    }
    let _ = std::fs::remove_dir_all(dir);
}
