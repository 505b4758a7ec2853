//! `piezogait inject --run RUN_ID <disturbance>`: sends a disturbance to a running robot
//! co-simulation whose scenario allows it (`run.allow_inject`) and prints the plant's answer
//! to it: the rendezvous and simulation time it landed at, or why the run refused it
//! ([`plant_proc::inject`] has both ends). The plant logs it, and `piezogait replay RUN_DIR`
//! ([`crate::run::replay`]) re-runs the run from that log bit for bit.

use std::time::Duration;

use anyhow::{Result, bail};
use clap::Args;
use iceoryx2::prelude::ipc;
use ipc_types::InjectOutcome;
use ipc_types::services::RunServices;
use ipc_types::transport::iox;
use plant_proc::disturbance::Disturbance;
use plant_proc::disturbance::kind::{KindDef, MAX_NUMBERS};
use plant_proc::disturbance::kinds;
use plant_proc::inject::{InjectError, Waits};

use crate::say::sayln;

/// The flags of `piezogait inject`.
#[derive(Debug, Args)]
#[command(after_help = examples())]
pub struct InjectArgs {
    /// Run id of a running multi-process robot run (printed when it starts; the name of its
    /// directory under out/<scenario>/).
    #[arg(long, value_name = "RUN_ID")]
    run: String,
    #[command(subcommand)]
    what: What,
}

/// `inject --help`'s closing lines: one example per kind.
fn examples() -> String {
    let mut out = "The run's scenario must allow it (run.allow_inject = true, as the shipped \
hexapod scenarios do); its run id is printed when it starts (and is in summary.json).\n\
Examples:"
        .to_owned();
    for (i, k) in kinds::REGISTRY.iter().enumerate() {
        let run = if i == 0 {
            "hexapod-tripod-flat-…"
        } else {
            "…"
        };
        out += &format!(
            "\n  piezogait inject --run {run} {} {}",
            k.cli.name, k.cli.example
        );
    }
    out
}

/// `piezogait inject <kind> --help`'s example.
fn example(k: &KindDef) -> String {
    let note = match k.cli.example_note {
        "" => String::new(),
        n => format!(" ({n})"),
    };
    let (name, args) = (k.cli.name, k.cli.example);
    format!("Example{note}:\n  piezogait inject --run RUN_ID {name} {args}")
}

/// The disturbance typed after `inject --run RUN_ID`: one subcommand per kind, made from the
/// kinds' descriptions ([`plant_proc::disturbance::kinds`]), so a kind is spelled there only.
#[derive(Debug, Clone, Copy)]
struct What(Disturbance);

/// `piezogait inject <kind>`, its arguments in the order they are typed.
fn kind_command(k: &'static KindDef) -> clap::Command {
    let mut c = clap::Command::new(k.cli.name)
        .about(k.cli.about)
        .after_help(example(k));
    for &i in k.cli.order {
        let n = &k.numbers[i];
        let a = clap::Arg::new(n.arg.id)
            .value_name(n.arg.value_name)
            .help(n.arg.help)
            .required(true);
        // Negative values need no `--`; an index is never negative.
        c = c.arg(if n.slot.whole() {
            a.value_parser(clap::value_parser!(usize))
        } else {
            a.value_parser(clap::value_parser!(f64))
                .allow_hyphen_values(true)
        });
    }
    c
}

impl clap::FromArgMatches for What {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        use clap::error::ErrorKind;
        let (name, sub) = m
            .subcommand()
            .ok_or_else(|| clap::Error::new(ErrorKind::MissingSubcommand))?;
        let def = (kinds::REGISTRY.iter().find(|k| k.cli.name == name))
            .ok_or_else(|| clap::Error::new(ErrorKind::InvalidSubcommand))?;
        let mut v = [0.0; MAX_NUMBERS];
        for (n, x) in def.numbers.iter().zip(&mut v) {
            let missing = || clap::Error::new(ErrorKind::MissingRequiredArgument);
            *x = if n.slot.whole() {
                *sub.get_one::<usize>(n.arg.id).ok_or_else(missing)? as f64
            } else {
                *sub.get_one::<f64>(n.arg.id).ok_or_else(missing)?
            };
        }
        let d = Disturbance::from_numbers(def, &v).expect("every registered kind has its variant");
        Ok(What(d))
    }

    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl clap::Subcommand for What {
    fn augment_subcommands(cmd: clap::Command) -> clap::Command {
        (kinds::REGISTRY.iter()).fold(cmd, |cmd, k| cmd.subcommand(kind_command(k)))
    }

    fn augment_subcommands_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_subcommands(cmd)
    }

    fn has_subcommand(name: &str) -> bool {
        kinds::REGISTRY.iter().any(|k| k.cli.name == name)
    }
}

/// `piezogait inject`: sends the disturbance and waits for the plant's answer to it.
pub fn inject(a: &InjectArgs) -> Result<()> {
    let d = a.what.0;
    // Errors name the argument as the user typed it (no scenario key); the run's own leg
    // count is the plant's to check.
    d.validate("", ipc_types::MAX_LEGS)
        .map_err(|e| anyhow::anyhow!("inject {} {e}", d.kind()))?;
    iox::quiet_logs();
    let names = RunServices::new(&a.run).map_err(anyhow::Error::msg)?;
    // Another user's run: its shared memory is not this user's to open.
    let node = iox::create_node::<ipc::Service>("piezogait-inject").map_err(|e| {
        anyhow::anyhow!(
            "run {:?} is not accessible to this user (uid {}): its iceoryx2 shared memory \
             cannot be opened ({e}); inject as the user who started it",
            a.run,
            euid()
        )
    })?;
    // Unique among the injectors alive on this machine, and what the plant's answer names.
    let id = u64::from(std::process::id());
    let reply = plant_proc::inject::request(&node, &names.inject(), d.to_inject(id), WAITS)
        .map_err(|e| not_answered(&a.run, d.kind(), e))?;
    match reply.outcome() {
        Some(InjectOutcome::Applied) => {
            sayln!(
                "injected {} into run {} (injection {id}): applied at rendezvous {}, simulation \
                 time {:.6} s (logged in its events.csv)",
                d.kind(),
                a.run,
                reply.rendezvous,
                reply.header.t_ns as f64 * 1e-9
            );
            Ok(())
        }
        Some(InjectOutcome::Refused) => bail!("run {} {}", a.run, reply.reason()),
        None => bail!(
            "run {}: the plant answered injection {id} with outcome {}, which this piezogait \
             does not know; nothing is known to have been applied",
            a.run,
            reply.outcome
        ),
    }
}

/// How long `inject` waits for a run just started to open its service, and for its answer.
const WAITS: Waits = Waits {
    appear: Duration::from_secs(5),
    answer: Duration::from_secs(10),
};

/// The error for an injection of `kind` into run `run` that got no answer.
fn not_answered(run: &str, kind: &str, e: InjectError) -> anyhow::Error {
    match e {
        InjectError::Absent(waited) => anyhow::anyhow!(
            "no running multi-process run {run:?} (its injection service did not appear within \
             {waited:?}; the run id is printed when a run starts and is in its summary.json)"
        ),
        InjectError::NotAccessible => anyhow::anyhow!(
            "run {run:?} exists but is not accessible to this user (uid {}): inject as the user \
             who started it",
            euid()
        ),
        e => anyhow::anyhow!("run {run}: the {kind} injection got no answer: {e}"),
    }
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

#[cfg(test)]
mod tests {
    use clap::Parser;
    use plant_proc::disturbance::kinds::REGISTRY;

    use super::*;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        inject: InjectArgs,
    }

    fn parsed(args: &[&str]) -> Result<Disturbance, String> {
        let argv = ["inject", "--run", "r"].iter().chain(args);
        Cli::try_parse_from(argv)
            .map(|c| c.inject.what.0)
            .map_err(|e| e.to_string())
    }

    /// Each kind's subcommand reads its numbers in the order its description types them.
    #[test]
    fn the_subcommands_are_the_kinds() {
        let d = parsed(&["patch", "0.01", "-0.005", "0.02", "0.005", "0.2"]).unwrap();
        assert_eq!(d.kind(), "terrain-patch");
        assert_eq!(d.numbers(), [0.2, 0.01, -0.005, 0.02, 0.005]);
        let d = parsed(&["joint", "2", "1", "0.9", "0.95"]).unwrap();
        assert_eq!(
            (d.kind(), d.numbers()),
            ("joint", [2.0, 1.0, 0.9, 0.95, 0.0])
        );
        let d = parsed(&["push", "0", "-1e-7", "2e-7"]).unwrap();
        assert_eq!(d.numbers()[..3], [0.0, -1e-7, 2e-7]);
        let e = parsed(&["joint", "-1", "1", "0.9", "0.95"]).unwrap_err();
        assert!(e.contains("unexpected argument '-1'"), "{e}");
        let e = parsed(&["friction", "x"]).unwrap_err();
        assert!(e.contains("invalid value 'x' for '<MU>'"), "{e}");
        let e = parsed(&["gust", "1"]).unwrap_err();
        assert!(e.contains("unrecognized subcommand 'gust'"), "{e}");
        for k in REGISTRY {
            let example: Vec<&str> = k.cli.example.split(' ').collect();
            let d = parsed(&[&[k.cli.name][..], &example[..]].concat()).unwrap();
            assert_eq!(d.kind(), k.name);
            d.validate("", 6).unwrap();
        }
    }

    /// The README's lists of kinds (the command table's `inject` line, the scenario keys of
    /// `[[plant.disturbances]]`) and the summary schema's are the registry's.
    #[test]
    fn the_readme_and_the_schema_list_the_registered_kinds() {
        let readme = include_str!("../../../README.md");
        let usage: Vec<String> = (REGISTRY.iter())
            .map(|k| {
                let args = k.cli.order.iter().map(|&i| k.numbers[i].arg.value_name);
                [k.cli.name]
                    .into_iter()
                    .chain(args)
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect();
        let line = format!("`piezogait inject --run RUN_ID {}`", usage.join(" \\| "));
        assert!(readme.contains(&line), "README.md lacks {line}");
        let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
        let keys = format!("`kind` = {},", Disturbance::KINDS.join(" | "));
        assert!(flat.contains(&keys), "README.md lacks {keys}");

        let schema: serde_json::Value =
            serde_json::from_str(include_str!("../../../schemas/summary.schema.json")).unwrap();
        let listed = &schema["properties"]["robot"]["properties"]["disturbances"]["items"]["properties"]
            ["kind"]["enum"];
        let listed: Vec<&str> = (listed.as_array().expect("the schema's kind list").iter())
            .filter_map(serde_json::Value::as_str)
            .collect();
        assert_eq!(listed, Disturbance::KINDS);
    }
}
