//! Run-level parameters every process of a run is started with, and how a role binary
//! (`piezogait-plant`, `piezogait-controller`, `piezogait-monitor`) starts: [`role_main`] loads
//! its host file ([`load_host`]) and reports a failure as one `role: error` line.

use std::fmt::Display;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::transport::WaitMode;

/// What the launcher tells every child (and every in-process thread) about the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    pub run_id: String,
    /// Root seed; every random stream derives from it by name.
    pub seed: u64,
    /// How the plant and the controllers wait for each other.
    pub wait: WaitMode,
    /// Liveness timeout (wall clock) for any wait on a peer, s.
    pub timeout_s: f64,
    pub legs: usize,
    pub joints_per_leg: usize,
    /// `leg_host[leg]` = index of the controller process hosting that leg.
    pub leg_host: Vec<usize>,
    /// Debug: every controller sleeps a random 0..=N µs before answering (0 = off).
    #[serde(default)]
    pub jitter_us: u64,
    /// Paced mode: simulated seconds per wall second (None = as fast as possible).
    #[serde(default)]
    pub realtime: Option<f64>,
    /// Whether the plant opens the injection service (`run.allow_inject`): without it no
    /// other process can send this run a disturbance.
    #[serde(default)]
    pub allow_inject: bool,
    /// Robot frames for viewers per second of simulation time (`run.frames_hz`; 0 = none).
    /// Frames never enter the trajectory hash.
    #[serde(default)]
    pub frames_hz: f64,
    /// `run --view`: the plant offers its frames on the lossy `frames` service.
    #[serde(default)]
    pub view: bool,
    /// Where each role process runs (`run.cpu_affinity`, `run.realtime_priority`), applied by
    /// the process itself at start ([`role_main`]).
    #[serde(default)]
    pub placement: crate::placement::Placement,
    /// Whether the plant is the robot (CSV `joint` cells say `lift`/`swing`, else `joint0`).
    #[serde(default)]
    pub robot: bool,
    /// The unit of the joints' output, for CSV column names (`error_rad`, `error_1`).
    #[serde(default)]
    pub output_unit: crate::columns::OutputUnit,
}

impl RunParams {
    /// How long the plant waits for a controller's answer (and any process for a peer while
    /// starting up).
    pub fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.timeout_s)
    }

    /// How long the controllers and the monitor wait for the plant during the run: twice the
    /// plant's [`timeout`](Self::timeout) and a second more, so that when a controller stops
    /// answering, the plant, which knows which legs it is waiting for, fails first and names
    /// them (issue 16, defect 5), rather than a healthy controller that merely stopped hearing
    /// from the plant.
    pub fn follower_timeout(&self) -> Duration {
        self.timeout() * 2 + Duration::from_secs(1)
    }

    /// Number of controller processes.
    pub fn controller_procs(&self) -> usize {
        self.leg_host.iter().copied().max().map_or(0, |m| m + 1)
    }

    /// Legs hosted by controller process `p`, in leg order.
    pub fn legs_of(&self, p: usize) -> Vec<usize> {
        (0..self.legs).filter(|&l| self.leg_host[l] == p).collect()
    }

    /// Groups legs `legs_per_process` at a time: leg `l` goes to process `l / legs_per_process`.
    pub fn hosts(legs: usize, legs_per_process: usize) -> Vec<usize> {
        (0..legs).map(|l| l / legs_per_process.max(1)).collect()
    }
}

/// Why a role binary could not load its host file. Causes are part of the message, not a
/// `source()` (a chain printer would print them twice).
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    #[error("missing {flag} (usage: --host HOST.json --out DIR)")]
    MissingFlag { flag: &'static str },
    #[error("reading {path:?}: {cause}")]
    Read {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{path:?}: {cause}")]
    Parse {
        path: PathBuf,
        cause: serde_json::Error,
    },
}

/// The arguments `--host HOST.json --out DIR` of a role binary (as the launcher passes them,
/// `args[0]` being the program): the host file parsed as `T`, and the output directory.
pub fn load_host<T: DeserializeOwned>(args: &[String]) -> Result<(T, PathBuf), HostError> {
    let arg = |flag: &'static str| {
        args.windows(2)
            .find(|w| w[0] == flag)
            .map(|w| PathBuf::from(&w[1]))
            .ok_or(HostError::MissingFlag { flag })
    };
    let (path, out) = (arg("--host")?, arg("--out")?);
    let text = std::fs::read_to_string(&path).map_err(|cause| HostError::Read {
        path: path.clone(),
        cause,
    })?;
    let host = serde_json::from_str(&text).map_err(|cause| HostError::Parse { path, cause })?;
    Ok((host, out))
}

/// This process's peak resident memory (`VmHWM` of `/proc/self/status`), KiB: of this
/// executable only (a child's `getrusage` maximum also counts the launcher it was forked from).
pub fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The environment variable the launcher sets on its children: its pid (see [`role_main`]).
pub const LAUNCHER_PID_ENV: &str = "PIEZOGAIT_LAUNCHER_PID";

/// The `main` of a role binary: ties the process's life to its launcher's ([`die_with_launcher`]),
/// logs to stderr through `tracing` (`RUST_LOG`, default `warn`), loads the host file
/// ([`load_host`] of the process arguments) and runs `serve` with it and the output directory.
/// A failure is printed as the one line `role: error` (with `{:#}`, so an `anyhow` error shows
/// its causes) and exits non-zero: this line is the binaries' final error print, the only direct
/// print of the role crates. Neither it nor a log line ever panics when stderr cannot be
/// written (a full disk under the `.stderr` file): the exit status stays 1.
pub fn role_main<T, E>(role: &str, serve: impl FnOnce(T, PathBuf) -> Result<(), E>) -> ExitCode
where
    T: DeserializeOwned,
    E: Display,
{
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(false)
        .without_time()
        // Its own report of a failed write is an `eprintln!`, which panics on a full disk.
        .log_internal_errors(false)
        .with_env_filter(filter)
        .try_init();
    let result = die_with_launcher().and_then(|()| {
        let args: Vec<String> = std::env::args().collect();
        match load_host::<T>(&args) {
            Ok((host, out)) => {
                place(role, &args)?;
                serve(host, out).map_err(|e| format!("{e:#}"))
            }
            Err(e) => Err(e.to_string()),
        }
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            use std::io::Write;
            // Best effort: if stderr cannot take it, the exit status still says "failed".
            let _ = writeln!(std::io::stderr(), "{role}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Applies this role's placement (`run.placement` of the host file, see
/// [`crate::placement`]); a refused realtime request is logged, not fatal.
fn place(role: &str, args: &[String]) -> Result<(), String> {
    let Some(r) = crate::placement::Role::from_name(role) else {
        return Ok(());
    };
    let path = args.windows(2).find(|w| w[0] == "--host").map(|w| &w[1]);
    let text = path.and_then(|p| std::fs::read_to_string(p).ok());
    let value: Option<serde_json::Value> = text.and_then(|t| serde_json::from_str(&t).ok());
    let placement = match value.as_ref().and_then(|v| v.get("run")?.get("placement")) {
        Some(p) => crate::placement::Placement::deserialize(p)
            .map_err(|e| format!("run.placement: {e}"))?,
        None => return Ok(()),
    };
    let placed = placement.apply(r)?;
    if let Some(why) = placed.refused {
        tracing::warn!("{role}: run.realtime_priority: {why}; running at normal priority");
    }
    Ok(())
}

/// Makes the kernel kill this process when the launcher that started it dies, however it dies
/// (SIGKILL included: issue 16, defect 4), so a run never leaves orphans; the next run's
/// dead-node cleanup removes what they left in shared memory. The launcher passes its pid in
/// [`LAUNCHER_PID_ENV`]; if it is already gone (it died before the request took effect), this
/// fails. Started by anything else (no variable), the process only asks for the signal.
pub fn die_with_launcher() -> Result<(), String> {
    // SAFETY: prctl(PR_SET_PDEATHSIG) takes a signal number and touches no memory.
    let r = unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong) };
    if r != 0 {
        return Err(format!(
            "asking to die with the launcher (prctl PR_SET_PDEATHSIG): {}",
            std::io::Error::last_os_error()
        ));
    }
    let Some(launcher) = std::env::var(LAUNCHER_PID_ENV).ok() else {
        return Ok(());
    };
    // SAFETY: getppid has no preconditions.
    let parent = unsafe { libc::getppid() };
    if launcher.trim() == parent.to_string() {
        Ok(())
    } else {
        Err(format!(
            "the launcher (pid {launcher}) is gone (parent is now pid {parent}): not starting"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn peak_memory_is_read_and_grows_with_what_is_touched() {
        let before = peak_rss_kib().expect("VmHWM");
        let mut big = vec![0u8; 64 << 20];
        big.iter_mut().step_by(4096).for_each(|b| *b = 1);
        let after = peak_rss_kib().unwrap();
        assert!(after >= before + 60 * 1024, "{before} → {after} KiB");
        drop(big);
    }

    #[test]
    fn host_loading_names_what_is_wrong() {
        let e = load_host::<RunParams>(&args(&["bin", "--out", "/tmp"])).unwrap_err();
        assert!(e.to_string().contains("missing --host"), "{e}");
        let e = load_host::<RunParams>(&args(&[
            "bin",
            "--host",
            "/no/such/host.json",
            "--out",
            "x",
        ]))
        .unwrap_err();
        assert!(e.to_string().contains("/no/such/host.json"), "{e}");
        let dir = std::env::temp_dir().join(format!("ipc-types-host-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("host.json");
        let run = RunParams {
            run_id: "r".into(),
            seed: 3,
            wait: WaitMode::Spin,
            timeout_s: 1.0,
            legs: 1,
            joints_per_leg: 1,
            leg_host: vec![0],
            jitter_us: 0,
            realtime: None,
            allow_inject: false,
            frames_hz: 0.0,
            view: false,
            placement: Default::default(),
            robot: false,
            output_unit: Default::default(),
        };
        let text = serde_json::to_string(&run).unwrap();
        assert!(text.contains(r#""wait":"spin""#), "{text}");
        std::fs::write(&path, text).unwrap();
        let p = path.to_str().unwrap();
        let (back, out) =
            load_host::<RunParams>(&args(&["bin", "--host", p, "--out", "o"])).unwrap();
        assert_eq!((back, out), (run, PathBuf::from("o")));
        std::fs::write(&path, r#"{"wait": "sometimes"}"#).unwrap();
        let e = load_host::<RunParams>(&args(&["bin", "--host", p, "--out", "o"])).unwrap_err();
        assert!(e.to_string().contains("sometimes"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
