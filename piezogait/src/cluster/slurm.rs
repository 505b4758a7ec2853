//! `piezogait slurm sweep|energy|compare|latency ...`: a sharded command as a Slurm job
//! array. Writes two sbatch scripts into `OUT/slurm/`: `shards.sbatch`, an array of M tasks
//! where task K runs `piezogait sweep ... --shard K/M` (or `analyze energy`, `compare`,
//! `analyze latency`; `--jobs` = the task's CPUs), and
//! `merge.sbatch`, submitted after every task has ended (`afterany`, so a failed task makes
//! the merge fail naming the missing shard instead of waiting forever), which runs
//! `piezogait merge OUT`. Nothing here schedules anything: Slurm does.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use super::shard::MAX_SHARDS;
use crate::analyze::sweep::{self, SweepArgs};
use crate::run::launch::safe_component;
use crate::say::sayln;

/// `piezogait slurm` subcommands.
#[derive(Debug, Subcommand)]
pub enum SlurmCmd {
    /// A sweep as a job array of --array shards plus a merge job.
    #[command(
        after_help = "Writes OUT/slurm/shards.sbatch (task K runs `piezogait sweep ... \
--shard K/M --out OUT`) and OUT/slurm/merge.sbatch (`piezogait merge OUT`, after every task), \
then submits both with sbatch and prints the job ids; with --dry-run prints the scripts \
instead. OUT must be on a file system every node sees. Progress: `piezogait status OUT`.\n\n\
Examples:\n  piezogait slurm sweep saa-mems --seeds 1000 --array 50 --time 00:30:00 --dry-run\n  \
piezogait slurm sweep saa-mems --seeds 100 --array 4 --out /shared/s --wait"
    )]
    Sweep(SlurmSweepArgs),
    /// `analyze energy` as a job array of --array shards of its (setting, seed) runs plus a
    /// merge job.
    #[command(
        after_help = "As `slurm sweep`, for `piezogait analyze energy`: task K runs \
`analyze energy ... --shard K/M --out OUT`, the merge job writes OUT/energy.json and its plots.\n\n\
Example:\n  piezogait slurm energy --controller saa --seeds 40 --array 8 --out /shared/e --dry-run"
    )]
    Energy(SlurmEnergyArgs),
    /// `compare` as a job array of --array shards of its three co-simulations plus a merge
    /// job.
    #[command(
        after_help = "As `slurm sweep`, for `piezogait compare`: task K runs `compare CASE ... \
--shard K/M --out OUT` (the three co-simulations LQG, PWM, HA or SAA are the items, so \
--array is at most 3), the merge job writes OUT/compare-CASE.{md,csv,json,svg,png}.\n\n\
Example:\n  piezogait slurm compare mems-leg --array 3 --out /shared/c --dry-run"
    )]
    Compare(SlurmCompareArgs),
    /// `analyze latency` as a job array of --array shards of its (controller, latency, seed)
    /// runs plus a merge job.
    #[command(
        after_help = "As `slurm sweep`, for `piezogait analyze latency`: task K runs `analyze \
latency ... --shard K/M --out OUT`, the merge job writes OUT/latency.{json,csv,png,svg}.\n\n\
Example:\n  piezogait slurm latency --controller ha,saa --seeds 3 --array 10 --out /shared/l --dry-run"
    )]
    Latency(SlurmLatencyArgs),
}

/// The flags of `piezogait slurm compare`.
#[derive(Debug, Args)]
pub struct SlurmCompareArgs {
    #[command(flatten)]
    pub compare: crate::analyze::compare::CompareArgs,
    #[command(flatten)]
    pub slurm: SlurmOpts,
}

/// The flags of `piezogait slurm latency`.
#[derive(Debug, Args)]
pub struct SlurmLatencyArgs {
    #[command(flatten)]
    pub latency: crate::analyze::latency::LatencyArgs,
    #[command(flatten)]
    pub slurm: SlurmOpts,
}

/// The flags of `piezogait slurm energy`.
#[derive(Debug, Args)]
pub struct SlurmEnergyArgs {
    #[command(flatten)]
    pub energy: crate::analyze::energy::EnergyArgs,
    #[command(flatten)]
    pub slurm: SlurmOpts,
}

/// The flags of `piezogait slurm sweep`.
#[derive(Debug, Args)]
pub struct SlurmSweepArgs {
    #[command(flatten)]
    pub sweep: SweepArgs,
    #[command(flatten)]
    pub slurm: SlurmOpts,
}

/// What every Slurm command takes.
#[derive(Debug, Clone, Args)]
pub struct SlurmOpts {
    /// Tasks of the job array (shards): 1..=min(100000, the plan's items).
    #[arg(long, value_name = "M")]
    pub array: u64,
    /// Slurm partition (default: the cluster's default).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit per task, in Slurm's format (e.g. 30, 01:00:00, 1-00:00:00).
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs per task: co-simulations at once in each task (default 1).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: u32,
    /// Write and print the scripts, submit nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// After submitting, wait for the merge job to end (sbatch --wait) and report its result.
    #[arg(long)]
    pub wait: bool,
}

/// `'…'`: a word the shell takes literally.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

fn check(o: &SlurmOpts, items: u64) -> Result<()> {
    let most = items.min(MAX_SHARDS);
    if o.array == 0 || o.array > most {
        bail!(
            "--array {}: allowed 1..={most} (the plan has {items} items)",
            o.array
        );
    }
    if o.cpus_per_task == 0 || o.cpus_per_task > 4096 {
        bail!("--cpus-per-task {}: allowed 1..=4096", o.cpus_per_task);
    }
    if let Some(t) = &o.time
        && (t.is_empty()
            || !t
                .chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-'))
    {
        bail!("--time {t}: allowed Slurm's forms, e.g. 30, 01:00:00, 1-00:00:00");
    }
    if let Some(p) = &o.partition
        && (p.is_empty()
            || !p
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.,".contains(c)))
    {
        bail!("--partition {p}: allowed letters, digits and _-., (a partition name)");
    }
    Ok(())
}

/// The two scripts of a sharded command.
#[derive(Debug, Clone, PartialEq)]
pub struct Scripts {
    pub shards: String,
    pub merge: String,
}

/// The `#SBATCH` lines every script carries (`log` and `cwd` checked by [`script_path`]).
fn header(name: &str, log: &str, cwd: &str, cpus: u32, o: &SlurmOpts) -> String {
    let mut s = format!(
        "#!/bin/bash\n#SBATCH --job-name={}\n#SBATCH --output={}\n#SBATCH --chdir={}\n\
         #SBATCH --cpus-per-task={cpus}\n",
        directive_quote(name),
        directive_quote(log),
        directive_quote(cwd)
    );
    if let Some(p) = &o.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &o.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    s
}

/// `"…"`: a value as sbatch reads it from an `#SBATCH` line, where quotes (`'` or `"`) group
/// spaces and `#` (else the end of the directive) and a backslash escapes the next character.
/// A directive is one line: nothing can quote a newline ([`script_path`] refuses it).
fn directive_quote(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// What a path written into the scripts may hold, for the refusal.
const SCRIPT_PATH_ALLOWED: &str = "allowed: a UTF-8 path without control characters, \
     backslashes or the words hetjob/packjob (it is written into #SBATCH directives, one line \
     each, and into the script's commands)";

/// `p` as it may stand in an `#SBATCH` directive and a script line, or a refusal naming
/// `what`: UTF-8 (a script is text), no control character (a newline would end the
/// directive or comment and start a command), no backslash (in `--output` it turns Slurm's
/// `%a` off), no `hetjob`/`packjob` (sbatch reads either word in a directive as the start
/// of another job component).
fn script_path<'a>(what: &str, p: &'a Path) -> Result<&'a str> {
    let Some(s) = p.to_str() else {
        bail!("{what} {p:?}: not valid UTF-8; {SCRIPT_PATH_ALLOWED}");
    };
    if let Some(c) = s.chars().find(|c| c.is_control()) {
        let named = match c {
            '\n' => "a newline".to_owned(),
            '\r' => "a carriage return".to_owned(),
            '\t' => "a tab".to_owned(),
            _ => format!("the control character U+{:04X}", u32::from(c)),
        };
        bail!("{what} {s:?}: contains {named}; {SCRIPT_PATH_ALLOWED}");
    }
    if s.contains('\\') {
        bail!("{what} {s:?}: contains a backslash; {SCRIPT_PATH_ALLOWED}");
    }
    let lower = s.to_ascii_lowercase();
    if let Some(w) = ["hetjob", "packjob"]
        .into_iter()
        .find(|w| lower.contains(w))
    {
        bail!("{what} {s:?}: contains {w}; {SCRIPT_PATH_ALLOWED}");
    }
    Ok(s)
}

/// How `shards.sbatch` states its array (task ids 0..=M−1), which `status` reads back.
pub const ARRAY_DIRECTIVE: &str = "#SBATCH --array=0-";

/// The scripts for running `command` (the piezogait words before `--shard`) as `o.array`
/// shards into `out` and merging them; `exe`, `out` and `cwd` absolute. Refuses, naming it,
/// a path that the scripts cannot hold ([`script_path`]); every word in a command line is
/// shell-quoted, every directive value quoted as sbatch reads it.
pub fn scripts(
    exe: &Path,
    command: &[String],
    out: &Path,
    cwd: &Path,
    name: &str,
    o: &SlurmOpts,
) -> Result<Scripts> {
    // The directory first: a relative --out lies inside it and would be named for its fault.
    let cwd = script_path("the current directory (the scripts' --chdir)", cwd)?;
    let out_s = script_path("--out", out)?;
    let exe = quote(script_path("the piezogait executable", exe)?);
    let m = o.array;
    // `%` starts a Slurm filename pattern in --output; `%%` is a literal one.
    let log = |file: &str| format!("{}/slurm/{file}", out_s.replace('%', "%%"));
    let words: Vec<String> = command.iter().map(|w| quote(w)).collect();
    let mut shards = header(name, &log("shard-%a.log"), cwd, o.cpus_per_task, o);
    shards += &format!(
        "{ARRAY_DIRECTIVE}{}\n# piezogait: task K of this array runs shard K/{m}; \
         `piezogait status {}` shows progress.\nset -eu\nexec {exe} {} --out {} --shard \
         \"${{SLURM_ARRAY_TASK_ID}}/{m}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        m - 1,
        quote(out_s),
        words.join(" "),
        quote(out_s),
    );
    let mut merge = header(&format!("{name}-merge"), &log("merge.log"), cwd, 1, o);
    merge += &format!(
        "# piezogait: merges the {m} shards into {} once every task has ended.\n\
         set -eu\nexec {exe} merge {}\n",
        quote(out_s),
        quote(out_s),
    );
    Ok(Scripts { shards, merge })
}

/// `sbatch --parsable ARGS`: the job id.
fn sbatch(args: &[&str]) -> Result<String> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => anyhow::anyhow!(
                "sbatch not found on PATH: run on a Slurm login node, or use --dry-run"
            ),
            _ => anyhow::Error::new(e).context("running sbatch"),
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        bail!(
            "sbatch {} failed ({}): {}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    // --parsable prints "id" or "id;cluster"; --wait adds nothing on stdout.
    let id = stdout
        .lines()
        .next()
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("");
    if id.is_empty() {
        bail!("sbatch {} printed no job id", args.join(" "));
    }
    Ok(id.trim().to_owned())
}

/// What the array runs: the piezogait words before `--out`/`--shard`, the plan's item
/// count, its output directory and a job name.
struct Job {
    words: Vec<String>,
    items: u64,
    out: PathBuf,
    name: String,
}

fn sweep_job(s: &SweepArgs, cwd: &Path) -> Result<Job> {
    no_shard(s.shard)?;
    let plan = sweep::plan(s)?;
    let scenario = scenario_word(&s.scenario, cwd);
    let mut words = vec![
        "sweep".to_owned(),
        scenario,
        "--seeds".to_owned(),
        s.seeds.to_string(),
        "--first-seed".to_owned(),
        s.first_seed.to_string(),
    ];
    for set in &s.sets {
        words.extend(["--set".to_owned(), set.clone()]);
    }
    if let Some(t) = s.tolerance {
        words.extend(["--tolerance".to_owned(), t.to_string()]);
    }
    if s.in_process {
        words.push("--in-process".to_owned());
    }
    Ok(Job {
        words,
        items: plan.seeds,
        out: cwd.join(s.out_dir()?),
        name: format!("piezogait-sweep-{}", safe_component(&plan.scenario)),
    })
}

fn energy_job(e: &crate::analyze::energy::EnergyArgs, cwd: &Path) -> Result<Job> {
    no_shard(e.shard)?;
    let plan = crate::analyze::energy::plan(e)?;
    let list = |v: Vec<String>| v.join(",");
    let mut words = vec![
        "analyze".to_owned(),
        "energy".to_owned(),
        "--controller".to_owned(),
        e.controller.name().to_owned(),
        "--seeds".to_owned(),
        e.seeds.to_string(),
        "--iterations".to_owned(),
        e.iterations.to_string(),
    ];
    if let Some(sc) = &e.scenario {
        words.extend(["--scenario".to_owned(), scenario_word(sc, cwd)]);
    }
    if !e.rates_hz.is_empty() {
        let v = e.rates_hz.iter().map(f64::to_string).collect();
        words.extend(["--rates-hz".to_owned(), list(v)]);
    }
    if !e.switches.is_empty() {
        let v = e.switches.iter().map(usize::to_string).collect();
        words.extend(["--switches".to_owned(), list(v)]);
    }
    if e.drive_at_sample_rate {
        words.push("--drive-at-sample-rate".to_owned());
    }
    if e.processes {
        words.push("--processes".to_owned());
    }
    let out = e.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!("analyze-energy-{}", e.controller.name()))
    });
    Ok(Job {
        words,
        items: plan.items(e.seeds),
        out: cwd.join(out),
        name: format!("piezogait-energy-{}", e.controller.name()),
    })
}

/// A scenario argument as the array's tasks must see it: a file absolute (tasks run from
/// `--chdir`, but a merge may not), a shipped name as it is.
fn scenario_word(sc: &str, cwd: &Path) -> String {
    if Path::new(sc).exists() {
        cwd.join(sc).display().to_string()
    } else {
        sc.to_owned()
    }
}

fn no_shard(shard: Option<super::shard::ShardSpec>) -> Result<()> {
    if shard.is_some() {
        bail!("--shard: not allowed with slurm (each array task sets its own)");
    }
    Ok(())
}

fn compare_job(c: &crate::analyze::compare::CompareArgs, cwd: &Path) -> Result<Job> {
    no_shard(c.shard)?;
    let plan = crate::analyze::compare::plan(c)?;
    let mut words = vec!["compare".to_owned(), plan.name.to_owned()];
    for set in &c.sets {
        words.extend(["--set".to_owned(), set.clone()]);
    }
    Ok(Job {
        words,
        items: plan.scenarios.len() as u64,
        out: cwd.join(&c.out),
        name: format!("piezogait-compare-{}", plan.name),
    })
}

fn latency_job(l: &crate::analyze::latency::LatencyArgs, cwd: &Path) -> Result<Job> {
    no_shard(l.shard)?;
    let lines = crate::analyze::latency::lines(l)?;
    let items = crate::analyze::latency::grid::work(&lines, l.seeds).len() as u64;
    let mut words = vec!["analyze".to_owned(), "latency".to_owned()];
    if !l.controller.is_empty() {
        let names: Vec<&str> = l.controller.iter().map(|c| c.name()).collect();
        words.extend(["--controller".to_owned(), names.join(",")]);
    }
    if let Some(sc) = &l.scenario {
        words.extend(["--scenario".to_owned(), scenario_word(sc, cwd)]);
    }
    if !l.latencies_s.is_empty() {
        // Rust prints an f64 in the shortest form that reads back to the same value.
        let v: Vec<String> = l.latencies_s.iter().map(f64::to_string).collect();
        words.extend(["--latencies-s".to_owned(), v.join(",")]);
    }
    words.extend(["--seeds".to_owned(), l.seeds.to_string()]);
    if l.in_process {
        words.push("--in-process".to_owned());
    }
    let name = match &l.scenario {
        Some(s) => format!("piezogait-latency-{}", safe_component(s)),
        None => "piezogait-latency".to_owned(),
    };
    Ok(Job {
        words,
        items,
        out: cwd.join(l.out_dir()),
        name,
    })
}

/// `piezogait slurm ...`.
pub fn command(cmd: &SlurmCmd) -> Result<()> {
    let cwd = std::env::current_dir().context("the current directory")?;
    let (job, opts) = match cmd {
        SlurmCmd::Sweep(a) => (sweep_job(&a.sweep, &cwd)?, &a.slurm),
        SlurmCmd::Energy(a) => (energy_job(&a.energy, &cwd)?, &a.slurm),
        SlurmCmd::Compare(a) => (compare_job(&a.compare, &cwd)?, &a.slurm),
        SlurmCmd::Latency(a) => (latency_job(&a.latency, &cwd)?, &a.slurm),
    };
    submit(&job, opts, &cwd)
}

fn submit(job: &Job, o: &SlurmOpts, cwd: &Path) -> Result<()> {
    check(o, job.items)?;
    let exe = std::env::current_exe().context("locating the piezogait executable")?;
    let out = &job.out;
    let sc = scripts(&exe, &job.words, out, cwd, &job.name, o)?;
    let dir = out.join("slurm");
    let staging = crate::staging::Staging::beside(&dir)?;
    staging.write("shards.sbatch", sc.shards.as_bytes())?;
    staging.write("merge.sbatch", sc.merge.as_bytes())?;
    staging.commit()?;
    let (shards_path, merge_path): (PathBuf, PathBuf) =
        (dir.join("shards.sbatch"), dir.join("merge.sbatch"));
    if o.dry_run {
        sayln!("# {}\n{}", shards_path.display(), sc.shards);
        sayln!("# {}\n{}", merge_path.display(), sc.merge);
        sayln!(
            "# submit with:\n#   id=$(sbatch --parsable {}) && sbatch --dependency=afterany:$id {}",
            quote(&shards_path.display().to_string()),
            quote(&merge_path.display().to_string())
        );
        return Ok(());
    }
    let array = sbatch(&[&shards_path.display().to_string()])?;
    sayln!(
        "submitted job array {array}: {} tasks (shards 0..{} of {} items), logs {}/shard-<K>.log",
        o.array,
        o.array - 1,
        job.items,
        dir.display()
    );
    let dep = format!("--dependency=afterany:{array}");
    let merge_file = merge_path.display().to_string();
    let mut merge_args = vec![dep.as_str()];
    if o.wait {
        merge_args.push("--wait");
    }
    merge_args.push(&merge_file);
    if o.wait {
        sayln!("waiting for the merge job (after every task) ...");
    }
    let merge = sbatch(&merge_args)?;
    sayln!(
        "merge job {merge} (after array {array}); progress: piezogait status {}",
        out.display()
    );
    sayln!("results: {} (when the merge job has run)", out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(array: u64) -> SlurmOpts {
        SlurmOpts {
            array,
            partition: Some("debug".into()),
            time: Some("00:10:00".into()),
            cpus_per_task: 2,
            dry_run: true,
            wait: false,
        }
    }

    #[test]
    fn the_array_script_runs_shard_k_of_m_in_task_k() {
        let sc = scripts(
            Path::new("/opt/pg/piezogait"),
            &[
                "sweep".into(),
                "saa-mems".into(),
                "--set".into(),
                "a.b='x y'".into(),
            ],
            Path::new("/shared/o"),
            Path::new("/home/u"),
            "pg",
            &opts(4),
        )
        .unwrap();
        assert!(sc.shards.starts_with("#!/bin/bash\n"));
        for line in [
            "#SBATCH --array=0-3\n",
            "#SBATCH --cpus-per-task=2\n",
            "#SBATCH --partition=debug\n",
            "#SBATCH --time=00:10:00\n",
            "#SBATCH --chdir=\"/home/u\"\n",
            "#SBATCH --output=\"/shared/o/slurm/shard-%a.log\"\n",
        ] {
            assert!(sc.shards.contains(line), "{line} missing:\n{}", sc.shards);
        }
        assert!(sc.shards.contains(
            "exec '/opt/pg/piezogait' 'sweep' 'saa-mems' '--set' 'a.b='\\''x y'\\''' --out \
             '/shared/o' --shard \"${SLURM_ARRAY_TASK_ID}/4\""
        ));
        assert!(
            sc.merge
                .contains("exec '/opt/pg/piezogait' merge '/shared/o'\n")
        );
        assert!(!sc.merge.contains("--array"));
    }

    #[test]
    fn slurm_flags_are_checked() {
        assert!(check(&opts(4), 10).is_ok());
        let e = check(&opts(11), 10).unwrap_err().to_string();
        assert!(e.contains("--array 11: allowed 1..=10"), "{e}");
        assert!(check(&opts(0), 10).is_err());
        let mut o = opts(2);
        o.time = Some("1h".into());
        assert!(check(&o, 10).unwrap_err().to_string().contains("--time 1h"));
        o.time = None;
        o.partition = Some("a b".into());
        assert!(
            check(&o, 10)
                .unwrap_err()
                .to_string()
                .contains("--partition")
        );
    }

    /// The words sbatch takes from an `#SBATCH` line, as its `_get_argument` reads them
    /// (src/sbatch/opt.c): whitespace separates, `'` or `"` quote, a backslash escapes the
    /// next character, an unquoted `#` ends the line.
    fn sbatch_words(line: &str) -> Vec<String> {
        let mut words = Vec::new();
        let mut chars = line.chars().peekable();
        loop {
            while chars.next_if(|c| c.is_whitespace()).is_some() {}
            if chars.peek().is_none() {
                return words;
            }
            let (mut w, mut quote) = (String::new(), None);
            while let Some(c) = chars.next() {
                match (quote, c) {
                    (_, '\\') => w.extend(chars.next()),
                    (Some(q), c) if c == q => quote = None,
                    (Some(_), c) => w.push(c),
                    (None, '\'' | '"') => quote = Some(c),
                    (None, '#') => {
                        words.push(w);
                        return words;
                    }
                    (None, c) if c.is_whitespace() => break,
                    (None, c) => w.push(c),
                }
            }
            assert!(quote.is_none(), "unmatched quote in {line:?}");
            words.push(w);
        }
    }

    /// The value sbatch reads for `--opt` from the script's directives.
    fn directive(script: &str, opt: &str) -> String {
        let prefix = format!("{opt}=");
        let found: Vec<String> = script
            .lines()
            .filter_map(|l| l.strip_prefix("#SBATCH"))
            .flat_map(sbatch_words)
            .filter_map(|w| w.strip_prefix(&prefix).map(str::to_owned))
            .collect();
        assert_eq!(found.len(), 1, "{opt} in\n{script}");
        found[0].clone()
    }

    /// The script's lines that bash runs (neither blank nor comments).
    fn commands(script: &str) -> Vec<&str> {
        (script.lines())
            .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
            .collect()
    }

    /// What the script's `exec` line would run, one word a line, as bash expands it (in a
    /// fresh directory, which must stay empty: nothing else ran).
    fn exec_words(script: &str, dir: &Path) -> Vec<String> {
        std::fs::create_dir_all(dir).unwrap();
        let printing = script.replace("\nexec ", "\nprintf '%s\\n' ");
        let path = dir.join("script.sh");
        std::fs::write(&path, &printing).unwrap();
        let syntax = Command::new("bash").arg("-n").arg(&path).status().unwrap();
        assert!(syntax.success(), "bash -n fails on\n{script}");
        let o = Command::new("bash")
            .arg(&path)
            .current_dir(dir)
            .env("SLURM_ARRAY_TASK_ID", "1")
            .env_remove("SLURM_CPUS_PER_TASK")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::remove_file(&path).unwrap();
        let left: Vec<_> = std::fs::read_dir(dir).unwrap().collect();
        assert!(left.is_empty(), "the script made files: {left:?}\n{script}");
        String::from_utf8(o.stdout)
            .unwrap()
            .lines()
            .map(str::to_owned)
            .collect()
    }

    #[test]
    fn hostile_paths_are_quoted_or_refused_naming_the_argument() {
        use std::os::unix::ffi::OsStrExt;
        let tmp = std::env::temp_dir().join(format!("piezogait-unit-slurm-{}", std::process::id()));
        let exe = Path::new("/opt/pg/piezogait");
        let words = ["sweep".to_owned(), "saa-mems".to_owned()];
        let good = Path::new("/shared/o");
        // Accepted: the directives read back as the path, the commands are the two expected
        // lines, and bash runs exactly piezogait with the path as one word.
        for hostile in [
            "o $(touch PWNED)",
            "o `touch PWNED`",
            "o'; touch PWNED; '",
            "o\"; touch PWNED; \"",
            "o a b",
            "o#c",
            "o%j%%",
            "o;touch PWNED",
            "o:x=y",
        ] {
            for (out, cwd) in [
                (format!("/shared/{hostile}"), "/home/u".to_owned()),
                ("/shared/o".to_owned(), format!("/home/{hostile}")),
            ] {
                let sc = scripts(
                    exe,
                    &words,
                    Path::new(&out),
                    Path::new(&cwd),
                    "pg",
                    &opts(4),
                )
                .unwrap_or_else(|e| panic!("{hostile:?}: {e}"));
                for (script, log) in [(&sc.shards, "shard-%a.log"), (&sc.merge, "merge.log")] {
                    let pct = out.replace('%', "%%");
                    assert_eq!(directive(script, "--output"), format!("{pct}/slurm/{log}"));
                    assert_eq!(directive(script, "--chdir"), cwd);
                    let c = commands(script);
                    assert_eq!(c.len(), 2, "{hostile:?}: {c:?}");
                    assert_eq!(c[0], "set -eu");
                    assert!(c[1].starts_with("exec '/opt/pg/piezogait' "), "{c:?}");
                }
                let run = exec_words(&sc.shards, &tmp.join("run"));
                let want = [
                    "/opt/pg/piezogait",
                    "sweep",
                    "saa-mems",
                    "--out",
                    out.as_str(),
                    "--shard",
                    "1/4",
                    "--jobs",
                    "1",
                ];
                assert_eq!(run, want, "{hostile:?}");
                let run = exec_words(&sc.merge, &tmp.join("run"));
                assert_eq!(
                    run,
                    ["/opt/pg/piezogait", "merge", out.as_str()],
                    "{hostile:?}"
                );
            }
        }
        // Refused, naming the argument and what is allowed.
        let lf = Path::new("/tmp/o\ntouch /tmp/PWNED\n");
        let not_utf8 = Path::new(std::ffi::OsStr::from_bytes(b"/tmp/o\xff"));
        for (out, cwd, named, why) in [
            (lf, Path::new("/home/u"), "--out", "a newline"),
            (
                Path::new("/tmp/o\rx"),
                Path::new("/home/u"),
                "--out",
                "a carriage return",
            ),
            (
                Path::new("/tmp/o\u{1b}[2J"),
                Path::new("/home/u"),
                "--out",
                "U+001B",
            ),
            (not_utf8, Path::new("/home/u"), "--out", "not valid UTF-8"),
            (
                Path::new("/tmp/o\\x"),
                Path::new("/home/u"),
                "--out",
                "a backslash",
            ),
            (
                Path::new("/tmp/my-HetJob"),
                Path::new("/home/u"),
                "--out",
                "hetjob",
            ),
            (
                good,
                Path::new("/home/cw\ntouch PWNED\n"),
                "the current directory",
                "a newline",
            ),
            (good, not_utf8, "the current directory", "not valid UTF-8"),
        ] {
            let e = scripts(exe, &words, out, cwd, "pg", &opts(4))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(named) && e.contains(why),
                "{out:?} {cwd:?}: {e}"
            );
            assert!(
                e.contains("allowed: a UTF-8 path without control characters"),
                "{e}"
            );
            assert!(!e.contains('\n'), "the refusal shows the path escaped: {e}");
        }
        let _ = std::fs::remove_dir_all(&tmp);
    }
}
