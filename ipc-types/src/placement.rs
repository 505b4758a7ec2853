//! Where a role process runs (`run.cpu_affinity`, `run.realtime_priority`; issue 15): each
//! process applies its own placement at start ([`crate::run::role_main`] reads it from the
//! host file's `run.placement`), so the launcher spawns every role the same way.
//!
//! Placement never changes what a run computes (the lockstep is deterministic whatever the
//! scheduling), only how long its round trips take. `--in-process` runs ignore it: their roles
//! are threads of the launcher.
//!
//! `realtime_priority` > 0 asks for `SCHED_FIFO` at that priority and `mlockall` (no page
//! faults on the lockstep's path). Where the process may not (no `CAP_SYS_NICE`, an
//! `RLIMIT_RTPRIO` below it, a container that forbids it) it runs on at normal priority and says
//! so once on stderr, naming the error: an opt-in speed-up is not worth failing a run. A
//! SCHED_FIFO process that spins (`run.wait = "spin"`) holds its core: pin it to a core of
//! its own.

use serde::{Deserialize, Serialize};

/// Which role a process plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Plant,
    Controller,
    Monitor,
}

impl Role {
    /// From the role name `role_main` is called with (`piezogait-plant`, ...; the prefix is
    /// optional).
    pub fn from_name(name: &str) -> Option<Role> {
        match name.strip_prefix("piezogait-").unwrap_or(name) {
            "plant" => Some(Role::Plant),
            "controller" => Some(Role::Controller),
            "monitor" => Some(Role::Monitor),
            _ => None,
        }
    }
}

/// `[run.cpu_affinity]`: the CPUs each role may run on (empty: any).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CpuAffinity {
    pub plant: Vec<usize>,
    /// Every controller process.
    pub controllers: Vec<usize>,
    pub monitor: Vec<usize>,
}

/// The placement of a run's processes.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct Placement {
    pub cpu_affinity: CpuAffinity,
    /// 0: normal scheduling (default); 1..=[`MAX_RT_PRIORITY`]: SCHED_FIFO at that priority
    /// and mlockall.
    pub realtime_priority: u32,
}

/// The highest SCHED_FIFO priority Linux has.
pub const MAX_RT_PRIORITY: u32 = 99;

/// What placing a process did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Placed {
    /// The CPUs it was pinned to (empty: not pinned).
    pub cpus: Vec<usize>,
    /// SCHED_FIFO in force.
    pub realtime: bool,
    /// Why realtime was asked for but not granted.
    pub refused: Option<String>,
}

impl Placement {
    /// Checks the CPUs against `available` (this machine's CPU count) and the priority range;
    /// every error names the key and what is allowed.
    pub fn validate(&self, available: usize) -> Result<(), String> {
        let a = &self.cpu_affinity;
        for (key, cpus) in [
            ("plant", &a.plant),
            ("controllers", &a.controllers),
            ("monitor", &a.monitor),
        ] {
            if let Some(c) = cpus.iter().find(|&&c| c >= available) {
                return Err(format!(
                    "run.cpu_affinity.{key}: CPU {c}; allowed: CPUs 0..={} (this machine has {available})",
                    available.saturating_sub(1)
                ));
            }
        }
        if self.realtime_priority > MAX_RT_PRIORITY {
            return Err(format!(
                "run.realtime_priority: is {}; allowed: 0 (off) or 1..={MAX_RT_PRIORITY} (SCHED_FIFO)",
                self.realtime_priority
            ));
        }
        Ok(())
    }

    /// The CPUs of `role`.
    pub fn cpus(&self, role: Role) -> &[usize] {
        let a = &self.cpu_affinity;
        match role {
            Role::Plant => &a.plant,
            Role::Controller => &a.controllers,
            Role::Monitor => &a.monitor,
        }
    }

    /// Applies the placement of `role` to the calling thread (at a process's start: the whole
    /// process). A failed pin is an error; a refused realtime request is reported in
    /// [`Placed::refused`].
    pub fn apply(&self, role: Role) -> Result<Placed, String> {
        let cpus = self.cpus(role).to_vec();
        if !cpus.is_empty() {
            pin(&cpus)?;
        }
        let mut placed = Placed {
            cpus,
            ..Placed::default()
        };
        if self.realtime_priority > 0 {
            match realtime(self.realtime_priority) {
                Ok(()) => placed.realtime = true,
                Err(e) => placed.refused = Some(e),
            }
        }
        Ok(placed)
    }
}

/// Pins the calling thread to `cpus`.
fn pin(cpus: &[usize]) -> Result<(), String> {
    // SAFETY: cpu_set_t is plain data; CPU_ZERO/CPU_SET write inside it (CPUs are validated
    // below CPU_SETSIZE); sched_setaffinity reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_ZERO(&mut set);
        for &c in cpus {
            if c >= libc::CPU_SETSIZE as usize {
                return Err(format!("CPU {c}: allowed below {}", libc::CPU_SETSIZE));
            }
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(format!(
                "pinning to CPUs {cpus:?} (sched_setaffinity): {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

/// SCHED_FIFO at `priority` and every page locked in memory.
fn realtime(priority: u32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority as libc::c_int,
    };
    // SAFETY: sched_setscheduler reads `param`; mlockall takes flags only.
    unsafe {
        if libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) != 0 {
            return Err(format!(
                "SCHED_FIFO priority {priority} not permitted (sched_setscheduler: {}); needs \
                 root, CAP_SYS_NICE or an RLIMIT_RTPRIO of at least {priority}",
                std::io::Error::last_os_error()
            ));
        }
        if libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) != 0 {
            return Err(format!(
                "SCHED_FIFO granted but mlockall refused ({}): needs CAP_IPC_LOCK or a larger \
                 RLIMIT_MEMLOCK",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

/// The CPUs this thread may run on now.
pub fn current_cpus() -> Vec<usize> {
    // SAFETY: as in `pin`; sched_getaffinity writes the set.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_are_named_as_the_binaries_name_themselves() {
        assert_eq!(Role::from_name("piezogait-plant"), Some(Role::Plant));
        assert_eq!(
            Role::from_name("piezogait-controller"),
            Some(Role::Controller)
        );
        assert_eq!(Role::from_name("monitor"), Some(Role::Monitor));
        assert_eq!(Role::from_name("piezogait"), None);
    }

    #[test]
    fn validation_names_the_key_and_the_range() {
        let mut p = Placement::default();
        assert_eq!(p.validate(2), Ok(()));
        p.cpu_affinity.controllers = vec![1, 2];
        let e = p.validate(2).unwrap_err();
        assert!(
            e.contains("run.cpu_affinity.controllers") && e.contains("0..=1"),
            "{e}"
        );
        p.cpu_affinity.controllers = vec![1];
        p.realtime_priority = 100;
        let e = p.validate(2).unwrap_err();
        assert!(
            e.contains("run.realtime_priority") && e.contains("1..=99"),
            "{e}"
        );
    }

    #[test]
    fn pinning_a_thread_takes_effect() {
        // On a thread of its own, so the test harness's other threads keep their CPUs.
        std::thread::spawn(|| {
            let first = current_cpus()[0];
            let p = Placement {
                cpu_affinity: CpuAffinity {
                    plant: vec![first],
                    ..CpuAffinity::default()
                },
                realtime_priority: 0,
            };
            let placed = p.apply(Role::Plant).unwrap();
            assert_eq!(placed.cpus, vec![first]);
            assert_eq!(current_cpus(), vec![first]);
            assert!(!placed.realtime && placed.refused.is_none());
        })
        .join()
        .unwrap();
    }
}
