//! A child's process group (issue 25, defect 8): every child is started as the leader of its
//! own group, so what it starts in the background (`sleep 60 &` in an external controller's
//! script) can be stopped with it. A group is signalled only while its leader is unreaped (a
//! zombie keeps its pid, and so the group's id, from being reused).

use std::time::{Duration, Instant};

/// How long a group has between SIGTERM and SIGKILL.
pub(super) const GRACE: Duration = Duration::from_millis(200);

/// Sends `signal` to process group `pgid` (best effort: a group that is gone is no error).
pub(super) fn signal(pgid: u32, signal: libc::c_int) {
    // SAFETY: killpg takes a group id and a signal number and touches no memory.
    unsafe { libc::killpg(pgid as libc::pid_t, signal) };
}

/// Stops what is left of group `pgid` besides its leader, which has exited and is not yet
/// reaped: SIGTERM (and SIGCONT, so a stopped member can act on it), then SIGKILL to what is
/// still running after [`GRACE`].
pub(super) fn stop_members(pgid: u32) {
    if !has_members(pgid) {
        return;
    }
    signal(pgid, libc::SIGTERM);
    signal(pgid, libc::SIGCONT);
    let start = Instant::now();
    while has_members(pgid) && start.elapsed() < GRACE {
        std::thread::sleep(Duration::from_millis(5));
    }
    if has_members(pgid) {
        signal(pgid, libc::SIGKILL);
    }
}

/// Whether a live process other than the leader `pgid` is in group `pgid` (zombies, which
/// have ended and wait for their parent, do not count).
fn has_members(pgid: u32) -> bool {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return false;
    };
    dir.flatten().any(|e| {
        let pid = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok());
        pid.is_some_and(|pid| pid != pgid)
            && std::fs::read_to_string(e.path().join("stat"))
                .is_ok_and(|stat| live_member(&stat, pgid))
    })
}

/// Whether `/proc/PID/stat` text says a live process of group `pgid`: "pid (comm) S ppid pgrp
/// ...", the fields after the last ')' (a comm may hold spaces and parentheses).
fn live_member(stat: &str, pgid: u32) -> bool {
    let mut fields = stat.rsplit(')').next().unwrap_or("").split_whitespace();
    let state = fields.next().unwrap_or("Z");
    let pgrp = fields.nth(1).and_then(|g| g.parse::<u32>().ok());
    !matches!(state, "Z" | "X" | "x") && pgrp == Some(pgid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_lines_say_the_group_and_whether_the_process_lives() {
        assert!(live_member("42 (sleep) S 1 40 40 0 -1", 40));
        assert!(live_member("42 (a) b) c) R 1 40 40 0", 40));
        assert!(!live_member("42 (sleep) Z 1 40 40 0", 40));
        assert!(!live_member("42 (sleep) S 1 41 41 0", 40));
        assert!(!live_member("garbage", 40));
    }

    #[test]
    fn a_groups_background_member_is_stopped_and_the_leader_kept() {
        use std::os::unix::process::CommandExt;
        // The leader exits at once; its background `sleep` is the member left behind.
        let mut leader = std::process::Command::new("sh")
            .args(["-c", "sleep 30 >/dev/null & echo $!"])
            .process_group(0)
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut out = String::new();
        use std::io::Read;
        leader
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut out)
            .unwrap();
        let member: u32 = out.trim().parse().unwrap();
        let pgid = leader.id();
        assert!(has_members(pgid), "the sleep is in the leader's group");
        stop_members(pgid);
        let start = Instant::now();
        while has_members(pgid) {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "sleep {member} lives"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(leader.wait().unwrap().success());
    }
}
