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

/// The `#SBATCH` lines every script carries.
fn header(name: &str, log: &Path, cwd: &Path, cpus: u32, o: &SlurmOpts) -> String {
    let mut s = format!(
        "#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --output={}\n#SBATCH --chdir={}\n\
         #SBATCH --cpus-per-task={cpus}\n",
        log.display(),
        cwd.display()
    );
    if let Some(p) = &o.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &o.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    s
}

/// How `shards.sbatch` states its array (task ids 0..=M−1), which `status` reads back.
pub const ARRAY_DIRECTIVE: &str = "#SBATCH --array=0-";

/// The scripts for running `command` (the piezogait words before `--shard`) as `o.array`
/// shards into `out` and merging them; `exe`, `out` and `cwd` absolute.
pub fn scripts(
    exe: &Path,
    command: &[String],
    out: &Path,
    cwd: &Path,
    name: &str,
    o: &SlurmOpts,
) -> Scripts {
    let m = o.array;
    let slurm = out.join("slurm");
    let words: Vec<String> = command.iter().map(|w| quote(w)).collect();
    let mut shards = header(name, &slurm.join("shard-%a.log"), cwd, o.cpus_per_task, o);
    shards += &format!(
        "{ARRAY_DIRECTIVE}{}\n# piezogait: task K of this array runs shard K/{m}; \
         `piezogait status {}` shows progress.\nset -eu\nexec {} {} --out {} --shard \
         \"${{SLURM_ARRAY_TASK_ID}}/{m}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        m - 1,
        quote(&out.display().to_string()),
        quote(&exe.display().to_string()),
        words.join(" "),
        quote(&out.display().to_string()),
    );
    let mut merge = header(
        &format!("{name}-merge"),
        &slurm.join("merge.log"),
        cwd,
        1,
        o,
    );
    merge += &format!(
        "# piezogait: merges the {m} shards into {} once every task has ended.\n\
         set -eu\nexec {} merge {}\n",
        out.display(),
        quote(&exe.display().to_string()),
        quote(&out.display().to_string()),
    );
    Scripts { shards, merge }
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
    let sc = scripts(&exe, &job.words, out, cwd, &job.name, o);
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
            shards_path.display(),
            merge_path.display()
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
        );
        assert!(sc.shards.starts_with("#!/bin/bash\n"));
        for line in [
            "#SBATCH --array=0-3\n",
            "#SBATCH --cpus-per-task=2\n",
            "#SBATCH --partition=debug\n",
            "#SBATCH --time=00:10:00\n",
            "#SBATCH --chdir=/home/u\n",
            "#SBATCH --output=/shared/o/slurm/shard-%a.log\n",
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
}
