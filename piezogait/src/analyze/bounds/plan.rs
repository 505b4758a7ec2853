//! The flags of `analyze bounds` and their resolution against the preset's defaults (HA
//! (3.20) on macro-testbed, the SAA optimum on mems-leg) into a checked [`Plan`].

use std::path::PathBuf;

use analysis::HaConfig;
use analysis::ha_region::ha_instants;
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use controllers::ha::HaParams;
use controllers::saa::SaaParams;
use models::defaults::{HA_SAMPLE_PERIOD_S, SAA_FINAL_TIME_S, SAA_REPORTED_OPTIMUM_S};

use crate::analyze::args::{Level, Preset, finite, non_negative_s, on_grid, positive_s, require};

/// How (3.25b) is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverKind {
    /// Picard iteration of (3.25b) from 2·x_max, as §3.3.2.2 describes.
    FixedPoint,
    /// Forward marching of the same discrete equations (their fixed point in one pass).
    March,
}

/// The flags of `piezogait analyze bounds`.
#[derive(Debug, Args)]
pub struct BoundsArgs {
    /// Joint preset.
    #[arg(long, value_enum)]
    pub preset: Preset,
    /// Switching instants τ1,τ2,… (s, nondecreasing); the input toggles at each.
    #[arg(value_name = "T1,T2,..", long, value_delimiter = ',', value_parser = non_negative_s, conflicts_with = "ha")]
    pub schedule: Vec<f64>,
    /// The HA schedule (3.20) from τp,τs,τd (s): on to τp, off to τs, then on for τd at the
    /// start of every period 1/f_d, to --t-end.
    #[arg(value_name = "TP,TS,TD", long, value_delimiter = ',', value_parser = non_negative_s)]
    pub ha: Vec<f64>,
    /// Drive frequency f_d of (3.20) (Hz), for the HA schedule.
    #[arg(value_name = "HZ", long, default_value_t = 150.0, value_parser = positive_s)]
    pub fd_hz: f64,
    /// Input level on [0, τ1) (default: on for HA, off for SAA; on for macro-testbed).
    #[arg(long, value_enum)]
    pub initial: Option<Level>,
    /// End of the analysed interval (s).
    #[arg(value_name = "S", long, value_parser = positive_s)]
    pub t_end: Option<f64>,
    /// Grid step of the bounds (s); samples must be multiples of it.
    #[arg(value_name = "S", long, value_parser = positive_s)]
    pub step: Option<f64>,
    /// Changes of the schedule parameters from iteration k to k+1 (s, comma-separated).
    #[arg(value_name = "D1,D2,..", long, value_delimiter = ',', value_parser = finite, allow_hyphen_values = true)]
    pub shift: Vec<f64>,
    /// Measurement times (s, comma-separated, multiples of --step, at most --t-end).
    #[arg(value_name = "T1,T2,..", long, value_delimiter = ',', value_parser = positive_s)]
    pub samples: Vec<f64>,
    /// How (3.25b) is solved.
    #[arg(long, value_enum, default_value = "fixed-point")]
    pub solver: SolverKind,
    /// Output directory (default out/analyze-bounds).
    #[arg(value_name = "DIR", long)]
    pub out: Option<PathBuf>,
}

impl BoundsArgs {
    /// The command line's defaults for `preset` (see `--help`).
    pub fn new(preset: Preset) -> Self {
        Self {
            preset,
            schedule: Vec::new(),
            ha: Vec::new(),
            fd_hz: 150.0,
            initial: None,
            t_end: None,
            step: None,
            shift: Vec::new(),
            samples: Vec::new(),
            solver: SolverKind::FixedPoint,
            out: None,
        }
    }
}

impl SolverKind {
    /// `fixed-point` or `march`.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::FixedPoint => "fixed-point",
            SolverKind::March => "march",
        }
    }
}

/// The schedule family: HA (3.20) parameters or explicit instants.
#[derive(Debug, Clone)]
pub enum Form {
    Ha { tau: [f64; 3], fd: f64 },
    Instants(Vec<f64>),
}

/// Flags resolved against the preset's defaults and checked.
#[derive(Debug, Clone)]
pub struct Plan {
    pub form: Form,
    /// Input on over [0, τ1).
    pub initial_on: bool,
    /// End of the analysed interval (s).
    pub t_end: f64,
    /// Grid step (s).
    pub step: f64,
    /// Change of each schedule parameter from iteration k to k+1 (s).
    pub shift: Vec<f64>,
    /// Measurement times (s).
    pub samples: Vec<f64>,
}

const MAX_NODES: f64 = 20_000.0;

impl Form {
    /// The schedule parameters: (τp, τs, τd) or the instants.
    pub fn params(&self) -> Vec<f64> {
        match self {
            Form::Ha { tau, .. } => tau.to_vec(),
            Form::Instants(v) => v.clone(),
        }
    }

    /// Instants of the schedule with parameters `p`; HA schedules keep `count` instants so
    /// that instant q of iteration k pairs with instant q of k+1.
    pub fn instants(&self, p: &[f64], count: usize) -> Vec<f64> {
        match self {
            Form::Ha { fd, .. } => ha_instants([p[0], p[1], p[2]], *fd, count),
            Form::Instants(_) => p.to_vec(),
        }
    }

    /// Instants up to `t_end` (HA: at most `MAX_INSTANTS + 1`, so a too fine drive shows).
    pub fn count(&self, t_end: f64) -> usize {
        match self {
            Form::Ha { tau, fd } => ha_instants(*tau, *fd, MAX_INSTANTS + 1)
                .iter()
                .take_while(|t| **t <= t_end)
                .count(),
            Form::Instants(v) => v.len(),
        }
    }
}

const MAX_INSTANTS: usize = 10_000;

/// Resolves the flags against the preset's defaults and checks them, naming the flag.
pub fn plan(a: &BoundsArgs) -> Result<Plan> {
    let macro_ = a.preset == Preset::MacroTestbed;
    let ha = HaParams::default();
    let t_end = a.t_end.unwrap_or(if macro_ {
        ha.step_duration_s
    } else {
        SAA_FINAL_TIME_S
    });
    let step = a.step.unwrap_or(if macro_ {
        HA_SAMPLE_PERIOD_S / 83.0
    } else {
        10e-6
    });
    require(step <= t_end, "--step", step, "at most --t-end")?;
    require(
        t_end / step <= MAX_NODES,
        "--t-end/--step",
        format!("{t_end}/{step}"),
        "at most 20000 grid cells",
    )?;
    require(a.fd_hz <= 1e5, "--fd-hz", a.fd_hz, "(0, 100000] Hz")?;
    let form = form(a, macro_, t_end)?;
    let shift = shift(a, &form, macro_)?;
    let samples = samples(a, macro_, t_end, step)?;
    Ok(Plan {
        initial_on: a
            .initial
            .map_or(matches!(form, Form::Ha { .. }) || macro_, |l| {
                l == Level::On
            }),
        form,
        t_end,
        step,
        shift,
        samples,
    })
}

/// `--schedule`, else `--ha` (macro-testbed: the ha-macro scenario's initial times), else
/// the SAA optimum reported in §3.4.3.
fn form(a: &BoundsArgs, macro_: bool, t_end: f64) -> Result<Form> {
    if !a.schedule.is_empty() {
        require(
            a.schedule.windows(2).all(|w| w[0] <= w[1]),
            "--schedule",
            fmt_list(&a.schedule),
            "nondecreasing instants",
        )?;
        require(
            a.schedule.len() <= 1000,
            "--schedule",
            a.schedule.len(),
            "at most 1000 instants",
        )?;
        return Ok(Form::Instants(a.schedule.clone()));
    }
    if a.ha.is_empty() && !macro_ {
        return Ok(Form::Instants(SAA_REPORTED_OPTIMUM_S.to_vec()));
    }
    let tau = if a.ha.is_empty() {
        let d = HaParams::default();
        [d.tau_p_s, d.tau_s_s, d.tau_d_s]
    } else {
        require(
            a.ha.len() == 3,
            "--ha",
            fmt_list(&a.ha),
            "three values τp,τs,τd (s)",
        )?;
        [a.ha[0], a.ha[1], a.ha[2]]
    };
    check_ha(tau, a.fd_hz, "--ha")?;
    let form = Form::Ha { tau, fd: a.fd_hz };
    require(
        form.count(t_end) <= MAX_INSTANTS,
        "--fd-hz",
        a.fd_hz,
        "a drive with at most 10000 switching instants before --t-end",
    )?;
    Ok(form)
}

/// `--shift`, else δτp,max of §3.3.3 (macro-testbed) or the SPSA perturbation c of §3.4.3 on
/// the first parameter; the shifted schedule must still be one.
fn shift(a: &BoundsArgs, form: &Form, macro_: bool) -> Result<Vec<f64>> {
    let n_params = form.params().len();
    let shift = if a.shift.is_empty() {
        let mut s = vec![0.0; n_params.max(1)];
        s[0] = if macro_ {
            HaConfig::default().shift_max_s[0]
        } else {
            SaaParams::default().c
        };
        s.truncate(n_params);
        s
    } else {
        require(
            a.shift.len() <= n_params,
            "--shift",
            fmt_list(&a.shift),
            &format!("at most {n_params} values (one per schedule parameter)"),
        )?;
        let mut s = a.shift.clone();
        s.resize(n_params, 0.0);
        s
    };
    let shifted: Vec<f64> = form
        .params()
        .iter()
        .zip(&shift)
        .map(|(p, d)| p + d)
        .collect();
    match form {
        Form::Ha { fd, .. } => check_ha([shifted[0], shifted[1], shifted[2]], *fd, "--shift")?,
        Form::Instants(_) => require(
            shifted.iter().all(|t| *t >= 0.0) && shifted.windows(2).all(|w| w[0] <= w[1]),
            "--shift",
            fmt_list(&shift),
            "changes that keep the instants >= 0 and nondecreasing",
        )?,
    }
    Ok(shift)
}

/// `--samples`, else every Ts on the grid (macro-testbed) or t_end.
fn samples(a: &BoundsArgs, macro_: bool, t_end: f64, step: f64) -> Result<Vec<f64>> {
    let samples = if a.samples.is_empty() {
        if macro_ {
            (1..)
                .map(|n| n as f64 * HA_SAMPLE_PERIOD_S)
                .take_while(|t| *t <= t_end + 1e-12)
                .filter(|t| on_grid(*t, step))
                .collect()
        } else {
            vec![t_end]
        }
    } else {
        a.samples.clone()
    };
    for &t in &samples {
        require(
            t <= t_end + 1e-12 && on_grid(t, step),
            "--samples",
            t,
            "times at most --t-end and multiples of --step",
        )?;
    }
    if samples.is_empty() {
        bail!("--samples: none of the default sample times is on the grid; give --samples");
    }
    Ok(samples)
}

fn check_ha(tau: [f64; 3], fd: f64, flag: &str) -> Result<()> {
    let [tp, ts, td] = tau;
    require(
        tp <= ts && td > 0.0 && td < 1.0 / fd,
        flag,
        fmt_list(&tau),
        &format!(
            "τp <= τs and 0 < τd < 1/f_d = {:.6} s (else (3.20) is no on-off pattern)",
            1.0 / fd
        ),
    )
}

/// Comma-separated, as the flags take them.
pub fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}
