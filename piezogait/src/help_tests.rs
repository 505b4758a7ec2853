//! Every subcommand's `--help` teaches: it describes every argument and shows an example.
//! (Issue 17: `validate --help` described no arguments, `run --help` had no example.)

use clap::CommandFactory;

use crate::Cli;

/// The subcommands checked: every one present when the test was written. A new subcommand
/// is added here with its help.
const COMMANDS: &[&[&str]] = &[
    &[],
    &["run"],
    &["validate"],
    &["scenarios"],
    &["probe"],
    &["sweep"],
    &["compare"],
    &["replay"],
    &["inject"],
    &["inject", "friction"],
    &["inject", "payload"],
    &["inject", "push"],
    &["inject", "joint"],
    &["inject", "patch"],
    &["analyze"],
    &["analyze", "bounds"],
    &["analyze", "ha-region"],
    &["analyze", "saa-minima"],
    &["analyze", "rate"],
    &["analyze", "energy"],
    &["analyze", "latency"],
    &["merge"],
    &["slurm"],
    &["slurm", "sweep"],
    &["slurm", "energy"],
    &["slurm", "compare"],
    &["slurm", "latency"],
    &["status"],
    &["view"],
    &["bench"],
    &["bench", "ipc"],
    &["bench", "robot"],
    &["bench", "laws"],
    &["bench", "analyze"],
];

/// The subcommand at `path`, built (so its help renders as `--help` shows it).
fn find(path: &[&str]) -> clap::Command {
    let mut cmd = Cli::command();
    cmd.build();
    for name in path {
        cmd = cmd
            .find_subcommand(name)
            .unwrap_or_else(|| panic!("no subcommand {path:?}"))
            .clone();
    }
    cmd
}

/// Problems with one command's help: arguments without a description or not named in the
/// rendered help, and a missing example.
fn problems(path: &[&str]) -> Vec<String> {
    problems_of(path, find(path))
}

fn problems_of(path: &[&str], mut cmd: clap::Command) -> Vec<String> {
    let text = cmd.render_long_help().to_string();
    let mut out = Vec::new();
    for arg in cmd.get_arguments() {
        let id = arg.get_id().as_str();
        if arg.is_hide_set() || id == "help" || id == "version" {
            continue;
        }
        if arg.get_help().is_none() && arg.get_long_help().is_none() {
            out.push(format!("{path:?}: argument {id} has no description"));
        }
        let named = match arg.get_long() {
            Some(long) => format!("--{long}"),
            None => match arg.get_value_names() {
                Some([v, ..]) => format!("<{v}>"),
                _ => format!("<{}>", id.to_uppercase()),
            },
        };
        if !text.contains(&named) {
            out.push(format!("{path:?}: help does not name {named}"));
        }
    }
    let example = text.find("Example").is_some_and(|at| {
        text[at..]
            .lines()
            .any(|l| l.trim_start().starts_with("piezogait "))
    });
    if !example {
        out.push(format!(
            "{path:?}: help has no example (\"Example…\" then a command line)"
        ));
    }
    out
}

#[test]
fn every_subcommand_help_describes_every_argument_and_has_an_example() {
    let all: Vec<String> = COMMANDS.iter().flat_map(|p| problems(p)).collect();
    assert!(all.is_empty(), "help problems:\n{}", all.join("\n"));
}

#[test]
fn the_checked_list_covers_every_visible_subcommand() {
    // A subcommand missing from COMMANDS would escape the test above.
    fn walk(cmd: &clap::Command, path: &mut Vec<String>, found: &mut Vec<Vec<String>>) {
        found.push(path.clone());
        for sub in cmd.get_subcommands() {
            if sub.is_hide_set() || sub.get_name() == "help" {
                continue;
            }
            path.push(sub.get_name().to_owned());
            walk(sub, path, found);
            path.pop();
        }
    }
    let mut cmd = Cli::command();
    cmd.build();
    let mut found = Vec::new();
    walk(&cmd, &mut Vec::new(), &mut found);
    let listed: Vec<Vec<String>> = COMMANDS
        .iter()
        .map(|p| p.iter().map(|s| (*s).to_owned()).collect())
        .collect();
    let missing: Vec<_> = found.iter().filter(|p| !listed.contains(p)).collect();
    assert!(missing.is_empty(), "subcommands not checked: {missing:?}");
}

#[test]
fn a_missing_example_or_description_is_reported() {
    // The check itself can fail: `validate` stripped of its after-help and of one argument's
    // description is reported twice.
    let cmd = find(&["validate"])
        .after_help("")
        .after_long_help("")
        .mut_arg("sets", |a| a.help(None::<&str>).long_help(None::<&str>));
    let found = problems_of(&["validate"], cmd);
    assert_eq!(found.len(), 2, "{found:?}");
}
