//! External controllers (`controller.kind = "external"`, issue 14): which program a
//! scenario's controller processes run instead of `piezogait-controller`, with which
//! per-joint params, and where that program is found.
//!
//! One controller process hosts every joint of its legs, so every external joint of a
//! scenario names the same program (joints of built-in kinds may sit beside them: the
//! program hosts those through `controller_proc::external::serve`).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use controllers::config::ControllerConfig;

/// The external program of a scenario and what each joint passes to it.
#[derive(Debug, Clone, PartialEq)]
pub struct External {
    /// `controller.external.command`: the program and its arguments, as written.
    pub command: Vec<String>,
    /// Per joint: its `external.params` as JSON if its kind is external, else None.
    pub params: Vec<Option<serde_json::Value>>,
    /// Which table set the command (for errors): `controller` or `joint_controller[j]`.
    pub key: String,
}

/// The scenario's external program, if any joint selects one: joint j's table is
/// `joints[j]` if given, else `controller`. Two different commands are refused by key.
pub fn of_scenario(
    controller: &ControllerConfig,
    joints: &[ControllerConfig],
    joints_per_leg: usize,
) -> Result<Option<External>, String> {
    let mut found: Option<External> = None;
    let mut params = Vec::with_capacity(joints_per_leg);
    for j in 0..joints_per_leg {
        let (cfg, key) = match joints.get(j) {
            Some(c) => (c, format!("joint_controller[{j}]")),
            None => (controller, "controller".to_owned()),
        };
        if cfg.params().built_here() {
            params.push(None);
            continue;
        }
        let json = serde_json::to_value(&cfg.external.params)
            .map_err(|e| format!("{key}.external.params: {e}; allowed: a table of TOML values"))?;
        params.push(Some(json));
        match &found {
            None => {
                found = Some(External {
                    command: cfg.external.command.clone(),
                    params: Vec::new(),
                    key,
                })
            }
            Some(first) if first.command != cfg.external.command => {
                return Err(format!(
                    "{key}.external.command: is {:?} but {}.external.command is {:?}; allowed: \
                     one program for every external joint (one controller process hosts all \
                     joints of its legs)",
                    cfg.external.command, first.key, first.command
                ));
            }
            Some(_) => {}
        }
    }
    Ok(found.map(|e| External { params, ..e }))
}

/// Where `program` (the first word of `controller.external.command`) is: a path with a `/`
/// relative to `base` (the scenario file's directory; None: the current directory), a bare
/// name in `bin_dir` (next to `piezogait`, where `cargo build --release` puts the workspace's
/// binaries, the shipped examples included) or else on `PATH`.
pub fn resolve(program: &str, base: Option<&Path>, bin_dir: &Path) -> Result<PathBuf> {
    let key = "controller.external.command";
    if program.contains('/') {
        let p = Path::new(program);
        let p = match base {
            Some(b) if p.is_relative() => b.join(p),
            _ => p.to_owned(),
        };
        if p.is_file() {
            return Ok(p);
        }
        bail!(
            "{key}: program {program:?} not found at {p:?} (a path with '/' is relative to the \
             scenario file's directory); allowed: an existing executable file, or a bare name \
             found next to piezogait or on PATH"
        );
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    let candidates = std::iter::once(bin_dir.to_owned()).chain(std::env::split_paths(&path));
    for dir in candidates {
        let p = dir.join(program);
        if p.is_file() {
            return Ok(p);
        }
    }
    bail!(
        "{key}: program {program:?} not found next to piezogait ({bin_dir:?}) nor on PATH; the \
         shipped example piezogait-example-bang-bang is built by `cargo build --release` \
         (examples/rust-controller); for your own program give a path relative to the \
         scenario file, or put it on PATH"
    )
}

/// `--in-process` runs the built-in controllers as threads; an external program cannot be
/// one.
pub fn refuse_in_process(external: Option<&External>) -> Result<()> {
    if let Some(e) = external {
        bail!(
            "--in-process: {}.kind = \"external\" ({:?}) runs as its own process; allowed: \
             built-in controllers only (run it without --in-process)",
            e.key,
            e.command
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(text: &str) -> ControllerConfig {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn joints_share_one_program_and_keep_their_params() {
        let ext = |p: &str| {
            cfg(&format!(
                "kind = \"external\"\n[external]\ncommand = [\"{p}\"]\n[external.params]\nk = 1\n"
            ))
        };
        let saa = cfg("kind = \"saa\"");
        assert_eq!(of_scenario(&saa, &[], 1).unwrap(), None);
        let e = of_scenario(&saa, &[ext("a"), saa.clone()], 2)
            .unwrap()
            .unwrap();
        assert_eq!(e.command, vec!["a".to_owned()]);
        assert_eq!(e.params[0], Some(serde_json::json!({"k": 1})));
        assert_eq!(e.params[1], None);
        let err = of_scenario(&saa, &[ext("a"), ext("b")], 2).unwrap_err();
        assert!(
            err.contains("joint_controller[1].external.command")
                && err.contains("joint_controller[0]"),
            "{err}"
        );
        let all = of_scenario(&ext("a"), &[], 2).unwrap().unwrap();
        assert_eq!(all.params.iter().flatten().count(), 2);
        assert_eq!(all.key, "controller");
    }

    #[test]
    fn programs_are_found_by_path_or_name_and_missing_ones_named() {
        let dir = std::env::temp_dir().join(format!("pg-ext-resolve-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("sub/prog"), "").unwrap();
        std::fs::write(dir.join("named"), "").unwrap();
        assert_eq!(
            resolve("sub/prog", Some(&dir), Path::new("/nonexistent")).unwrap(),
            dir.join("sub/prog")
        );
        assert_eq!(resolve("named", None, &dir).unwrap(), dir.join("named"));
        let e = resolve("./nope", Some(&dir), &dir).unwrap_err().to_string();
        assert!(
            e.contains("controller.external.command") && e.contains("nope"),
            "{e}"
        );
        let e = resolve("no-such-program-xyz", None, &dir)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("nor on PATH") && e.contains("cargo build --release"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
