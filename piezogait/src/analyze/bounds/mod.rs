//! `piezogait analyze bounds`: Δ(t) of (3.25b) around the nominal response to one schedule,
//! and the bounds Δ_DT, Δ_IC of (3.26)/(3.27) on the error in the change of response when the
//! schedule changes.

use std::fmt::Write as _;
use std::path::PathBuf;

use analysis::ha_region::ha_instants;
use analysis::{BoundAnalyzer, BoundModel, OnOffSchedule, Solver, TimeGrid};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use plotters::prelude::*;
use serde_json::json;

use crate::analyze::args::{
    Level, Preset, finite, non_negative_s, on_grid, positive_s, require, say,
};
use crate::plot::{Area, Figure, pe, write_both};
use crate::staging::Staged;

pub const LONG_ABOUT: &str = "Δ(t) of (3.25b) around the nominal response to one schedule, \
and the bounds Δ_DT, Δ_IC of (3.26)/(3.27) for a change of that schedule.\n\n\
Every plant within the bounds (3.3)/(3.4) of the preset, x_b' = A x_b + f_xb(x_b) + (B + \
f_u(x_b)) u with |f_xb| <= C_xb |x_b| and |f_u| <= C_u |x_b|, stays within Δ(t) of the nominal \
state x(t) (3.10):\n  Δ(t) = ∫₀ᵗ |e^{A(t−s)}| [C_xb + C_u u(s)] (|x(s)| + Δ(s)) ds   (3.25b)\n\
so its output lies in C x(t) ± |C|Δ(t). When the switching times change from iteration k to \
k+1, the true change of output differs from the nominal change z^{k+1} − z^k by at most \
|C|Δ_DT + |C|Δ_IC (3.27): Δ_DT from the moved switching instant, Δ_IC from the different state \
the later phases start from (Appendix B). A sample's direction of change is sure when \
|z^{k+1} − z^k| exceeds that bound: this is the test (3.28) the HA region is built from.";

pub const AFTER_HELP: &str = "Defaults: macro-testbed runs HA (3.20) with the ha-macro \
scenario's initial times τp 2 ms, τs 10 ms, τd 1 ms, f_d 150 Hz, input on at t = 0, over the \
step duration 50 ms of §3.3.4, samples every Ts = 8.3 ms, a 100 µs grid, and the change δτp = \
+100 µs (δτp,max of §3.3.3). mems-leg runs SAA (3.40) at the optimum of §3.4.3, τ = 0.5, 0.89, \
1.27 ms, input off at t = 0, to t_f = 2 ms, a 10 µs grid, and the change δτ1 = +50 µs (the SPSA \
perturbation c of §3.4.3).\n\n--shift gives one change per schedule parameter: (δτp, δτs, δτd) \
with --ha (or the macro-testbed default), one per instant with --schedule; missing ones are 0.\n\n\
Prints the largest |C|Δ(t), and per sample: nominal output z, its bound |C|Δ, the nominal change, \
|C|Δ_DT, |C|Δ_IC and whether the direction of change is sure. Writes bounds.json (every grid \
node: t, y, |C|Δ, Δ per state, the changed response, |C|Δ_IC; per switch |C|Δ_DT; per sample the \
table) and bounds.png/.svg: the nominal response with its ±|C|Δ(t) envelope above, the bounds \
below.\n\nExamples:\n  piezogait analyze bounds --preset macro-testbed\n  piezogait \
analyze bounds --preset macro-testbed --ha 0.001,0.009,0.003     # Figure 3.3's case\n  \
piezogait analyze bounds --preset mems-leg --shift 0,0.00002,-0.00002\n  piezogait analyze \
bounds --preset mems-leg --schedule 0.0007,0.0011,0.0017 --t-end 0.002";

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverKind {
    /// Picard iteration of (3.25b) from 2·x_max, as §3.3.2.2 describes.
    FixedPoint,
    /// Forward marching of the same discrete equations (their fixed point in one pass).
    March,
}

#[derive(Debug, Args)]
pub struct BoundsArgs {
    /// Joint preset.
    #[arg(long, value_enum)]
    preset: Preset,
    /// Switching instants τ1,τ2,… (s, nondecreasing); the input toggles at each.
    #[arg(value_name = "T1,T2,..", long, value_delimiter = ',', value_parser = non_negative_s, conflicts_with = "ha")]
    schedule: Vec<f64>,
    /// The HA schedule (3.20) from τp,τs,τd (s): on to τp, off to τs, then on for τd at the
    /// start of every period 1/f_d, to --t-end.
    #[arg(value_name = "TP,TS,TD", long, value_delimiter = ',', value_parser = non_negative_s)]
    ha: Vec<f64>,
    /// Drive frequency f_d of (3.20) (Hz), for the HA schedule.
    #[arg(value_name = "HZ", long, default_value_t = 150.0, value_parser = positive_s)]
    fd_hz: f64,
    /// Input level on [0, τ1) (default: on for HA, off for SAA; on for macro-testbed).
    #[arg(long, value_enum)]
    initial: Option<Level>,
    /// End of the analysed interval (s).
    #[arg(value_name = "S", long, value_parser = positive_s)]
    t_end: Option<f64>,
    /// Grid step of the bounds (s); samples must be multiples of it.
    #[arg(value_name = "S", long, value_parser = positive_s)]
    step: Option<f64>,
    /// Changes of the schedule parameters from iteration k to k+1 (s, comma-separated).
    #[arg(value_name = "D1,D2,..", long, value_delimiter = ',', value_parser = finite, allow_hyphen_values = true)]
    shift: Vec<f64>,
    /// Measurement times (s, comma-separated, multiples of --step, at most --t-end).
    #[arg(value_name = "T1,T2,..", long, value_delimiter = ',', value_parser = positive_s)]
    samples: Vec<f64>,
    /// How (3.25b) is solved.
    #[arg(long, value_enum, default_value = "fixed-point")]
    solver: SolverKind,
    /// Output directory (default out/analyze-bounds).
    #[arg(value_name = "DIR", long)]
    out: Option<PathBuf>,
}

/// The schedule family: HA (3.20) parameters or explicit instants.
#[derive(Debug, Clone)]
enum Form {
    Ha { tau: [f64; 3], fd: f64 },
    Instants(Vec<f64>),
}

/// Flags resolved against the preset's defaults and checked.
#[derive(Debug, Clone)]
struct Plan {
    form: Form,
    initial_on: bool,
    t_end: f64,
    step: f64,
    shift: Vec<f64>,
    samples: Vec<f64>,
}

const MAX_NODES: f64 = 20_000.0;

impl Form {
    fn params(&self) -> Vec<f64> {
        match self {
            Form::Ha { tau, .. } => tau.to_vec(),
            Form::Instants(v) => v.clone(),
        }
    }

    /// Instants of the schedule with parameters `p`; HA schedules keep `count` instants so
    /// that instant q of iteration k pairs with instant q of k+1.
    fn instants(&self, p: &[f64], count: usize) -> Vec<f64> {
        match self {
            Form::Ha { fd, .. } => ha_instants([p[0], p[1], p[2]], *fd, count),
            Form::Instants(_) => p.to_vec(),
        }
    }

    /// Instants up to `t_end` (HA: at most `MAX_INSTANTS + 1`, so a too fine drive shows).
    fn count(&self, t_end: f64) -> usize {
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

fn plan(a: &BoundsArgs) -> Result<Plan> {
    let macro_ = a.preset == Preset::MacroTestbed;
    let ts = models::defaults::HA_SAMPLE_PERIOD_S;
    let t_end = a.t_end.unwrap_or(if macro_ { 0.05 } else { 2e-3 });
    let step = a.step.unwrap_or(if macro_ { ts / 83.0 } else { 10e-6 });
    require(step <= t_end, "--step", step, "at most --t-end")?;
    require(
        t_end / step <= MAX_NODES,
        "--t-end/--step",
        format!("{t_end}/{step}"),
        "at most 20000 grid cells",
    )?;
    require(a.fd_hz <= 1e5, "--fd-hz", a.fd_hz, "(0, 100000] Hz")?;
    let form = if !a.schedule.is_empty() {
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
        Form::Instants(a.schedule.clone())
    } else if !a.ha.is_empty() || macro_ {
        let tau = if a.ha.is_empty() {
            [0.002, 0.010, 0.001]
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
        form
    } else {
        Form::Instants(vec![0.5e-3, 0.89e-3, 1.27e-3])
    };
    let n_params = form.params().len();
    let shift = if a.shift.is_empty() {
        let mut s = vec![0.0; n_params.max(1)];
        s[0] = if macro_ { 100e-6 } else { 50e-6 };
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
    match &form {
        Form::Ha { fd, .. } => check_ha([shifted[0], shifted[1], shifted[2]], *fd, "--shift")?,
        Form::Instants(_) => require(
            shifted.iter().all(|t| *t >= 0.0) && shifted.windows(2).all(|w| w[0] <= w[1]),
            "--shift",
            fmt_list(&shift),
            "changes that keep the instants >= 0 and nondecreasing",
        )?,
    }
    let samples = if a.samples.is_empty() {
        if macro_ {
            (1..)
                .map(|n| n as f64 * ts)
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

fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Everything the table, the JSON and the plot need.
struct Computed {
    t: Vec<f64>,
    y: Vec<f64>,
    cd: Vec<f64>,
    y1: Vec<f64>,
    cd1: Vec<f64>,
    ic: Vec<f64>,
    instants: Vec<f64>,
    instants1: Vec<f64>,
    dt_switch: Vec<f64>,
    rows: Vec<serde_json::Value>,
    delta_state: Vec<Vec<f64>>,
    iterations: usize,
}

fn compute(p: &Plan, preset: Preset, solver: Solver) -> Result<Computed> {
    let joint = preset.joint();
    let grid = TimeGrid::new(p.step, p.t_end)?;
    let an = BoundAnalyzer::new(BoundModel::from_preset(&joint), grid);
    let count = p.form.count(p.t_end);
    let params = p.form.params();
    let shifted: Vec<f64> = params.iter().zip(&p.shift).map(|(a, b)| a + b).collect();
    let sk = OnOffSchedule {
        initial_on: p.initial_on,
        instants_s: p.form.instants(&params, count),
    };
    let sk1 = OnOffSchedule {
        initial_on: p.initial_on,
        instants_s: p.form.instants(&shifted, count),
    };
    let traj = an.trajectory(&sk)?;
    let traj1 = an.trajectory(&sk1)?;
    let (d, d1) = (
        an.error_bound(&traj, solver),
        an.error_bound(&traj1, solver),
    );
    let cb = an.change_bound(&sk, &traj, &sk1, &traj1, &d1)?;
    let c: Vec<f64> = an.model().model.c.iter().copied().collect();
    let nodes = 0..grid.len;
    let mut r = Computed {
        t: nodes.clone().map(|j| grid.time(j)).collect(),
        y: nodes.clone().map(|j| traj.output(&c, j)).collect(),
        cd: nodes.clone().map(|j| an.output_bound(d.at(j))).collect(),
        y1: nodes.clone().map(|j| traj1.output(&c, j)).collect(),
        cd1: nodes.clone().map(|j| an.output_bound(d1.at(j))).collect(),
        // Δ_IC of the phase each node falls in, as (3.27) reads it at a sample there.
        ic: (0..grid.len)
            .map(|j| cb.at_sample(&an, grid.time(j)).map_or(f64::NAN, |s| s.ic))
            .collect(),
        delta_state: nodes.map(|j| d.at(j).to_vec()).collect(),
        instants: sk.instants_s.clone(),
        instants1: sk1.instants_s.clone(),
        dt_switch: cb
            .dt_at_switches
            .iter()
            .map(|v| an.output_bound(v))
            .collect(),
        rows: Vec::new(),
        iterations: d.iterations,
    };
    for &t in &p.samples {
        let j = grid.node_of(t)?;
        let s = cb.at_sample(&an, t)?;
        let dz = r.y1[j] - r.y[j];
        r.rows.push(json!({
            "t_s": t,
            "z": r.y[j],
            "c_delta": r.cd[j],
            "z_changed": r.y1[j],
            "c_delta_changed": r.cd1[j],
            "dz": dz,
            "c_delta_dt": s.dt,
            "c_delta_ic": s.ic,
            "sure_direction": dz.abs() > s.dt + s.ic,
        }));
    }
    Ok(r)
}

pub fn run(a: &BoundsArgs) -> Result<()> {
    let p = plan(a)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/analyze-bounds"));
    let mut staged = Staged::new(&out)?;
    let solver = match a.solver {
        SolverKind::FixedPoint => Solver::default(),
        SolverKind::March => Solver::March,
    };
    let r = compute(&p, a.preset, solver)?;
    let unit = a.preset.joint().output_unit;
    let text = report(&p, a.preset, a.solver, &r, unit);
    say(&text);
    let doc = json!({
        "preset": a.preset.name(),
        "output_unit": unit,
        "schedule": schedule_json(&p, &r.instants),
        "changed_schedule": {"shift_s": p.shift, "instants_s": r.instants1},
        "grid": {"step_s": p.step, "t_end_s": p.t_end, "nodes": r.t.len()},
        "solver": match a.solver { SolverKind::FixedPoint => "fixed-point", SolverKind::March => "march" },
        "iterations": r.iterations,
        "max_c_delta": r.cd.iter().copied().fold(0.0, f64::max),
        "samples": r.rows,
        "switches": r.instants.iter().zip(&r.instants1).zip(&r.dt_switch).enumerate().map(|(q, ((a, b), dt))| json!({
            "q": q + 1, "tau_k_s": a, "tau_k1_s": b, "c_delta_dt": dt})).collect::<Vec<_>>(),
        "series": {
            "t_s": r.t, "y": r.y, "c_delta": r.cd, "delta_state": r.delta_state,
            "y_changed": r.y1, "c_delta_changed": r.cd1, "c_delta_ic": r.ic,
        },
        "dissertation": "Figure 3.3 draws the bounds for macro-testbed at τp 1 ms, τs 9 ms, τd 3 ms; the text gives no values",
    });
    staged.write("bounds.json", &serde_json::to_vec_pretty(&doc)?)?;
    write_both(
        &BoundsFig {
            r: &r,
            unit,
            title: format!("{}: nominal output ± |C|Δ(t) (3.25b)", a.preset.name()),
        },
        &mut staged,
        "bounds",
    )?;
    let dir = staged.commit()?;
    say(&format!(
        "wrote {}/{{bounds.json,bounds.png,bounds.svg}}\n",
        dir.display()
    ));
    Ok(())
}

fn schedule_json(p: &Plan, instants: &[f64]) -> serde_json::Value {
    match &p.form {
        Form::Ha { tau, fd } => json!({
            "form": "ha (3.20)", "tau_p_s": tau[0], "tau_s_s": tau[1], "tau_d_s": tau[2],
            "f_d_hz": fd, "initial_on": p.initial_on, "instants_s": instants}),
        Form::Instants(_) => json!({
            "form": "instants", "initial_on": p.initial_on, "instants_s": instants}),
    }
}

fn report(p: &Plan, preset: Preset, solver: SolverKind, r: &Computed, unit: &str) -> String {
    let mut s = String::new();
    let ms = |v: f64| format!("{:.3}", v * 1e3);
    let what = match &p.form {
        Form::Ha { tau, fd } => format!(
            "HA (3.20) τp {} ms, τs {} ms, τd {} ms, f_d {fd} Hz",
            ms(tau[0]),
            ms(tau[1]),
            ms(tau[2])
        ),
        Form::Instants(v) => format!(
            "instants {} ms",
            v.iter().map(|t| ms(*t)).collect::<Vec<_>>().join(", ")
        ),
    };
    let _ = writeln!(
        s,
        "Δ(t) of (3.25b), {}: {what}, input {} at t = 0, {} instants to {} ms",
        preset.name(),
        if p.initial_on { "on" } else { "off" },
        r.instants.len(),
        ms(p.t_end)
    );
    let _ = writeln!(
        s,
        "  grid {} µs, {} nodes; {} solver, {} iteration(s)",
        p.step * 1e6,
        r.t.len(),
        match solver {
            SolverKind::FixedPoint => "fixed-point",
            SolverKind::March => "march",
        },
        r.iterations
    );
    let (jmax, cmax) =
        r.cd.iter()
            .enumerate()
            .fold((0, 0.0), |b, (j, v)| if *v > b.1 { (j, *v) } else { b });
    let _ = writeln!(
        s,
        "  largest |C|Δ(t) = {cmax:.4} ({unit}) at t = {} ms",
        ms(r.t[jmax])
    );
    let _ = writeln!(
        s,
        "Change of schedule: parameters shifted by ({}) ms; (3.27) at the samples:",
        p.shift
            .iter()
            .map(|v| format!("{:+.3}", v * 1e3))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        s,
        "  {:>9}  {:>9}  {:>9}  {:>11}  {:>9}  {:>9}  sure of direction",
        "t (ms)", "z^k", "|C|Δ^k", "z^k+1 − z^k", "|C|Δ_DT", "|C|Δ_IC"
    );
    for row in &r.rows {
        let g = |k: &str| row[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "  {:>9}  {:>9.4}  {:>9.4}  {:>+11.4}  {:>9.4}  {:>9.4}  {}",
            ms(g("t_s")),
            g("z"),
            g("c_delta"),
            g("dz"),
            g("c_delta_dt"),
            g("c_delta_ic"),
            if row["sure_direction"].as_bool() == Some(true) {
                "yes"
            } else {
                "no"
            }
        );
    }
    match preset {
        Preset::MacroTestbed => {
            let _ = writeln!(
                s,
                "Dissertation: Figure 3.3 draws these bounds at τp 1, τs 9, τd 3 ms (--ha \
0.001,0.009,0.003); its text gives no values, so there is nothing to compare numerically."
            );
        }
        Preset::MemsLeg => {
            let j = r.t.len() - 1;
            let _ = writeln!(
                s,
                "Dissertation: §3.4.3 reports τ = 0.5, 0.89, 1.27 ms as the optimum for r = 0.3 rad at \
t_f = 2 ms; here y({} ms) = {:.4} rad nominal, {:.4} – {:.4} rad for every plant{}.",
                ms(r.t[j]),
                r.y[j],
                r.y[j] - r.cd[j],
                r.y[j] + r.cd[j],
                if (r.y[j] - r.cd[j]..=r.y[j] + r.cd[j]).contains(&0.3) {
                    ""
                } else {
                    ": 0.3 rad is outside, the figures differ"
                }
            );
        }
    }
    s
}

struct BoundsFig<'a> {
    r: &'a Computed,
    unit: &'a str,
    title: String,
}

impl Figure for BoundsFig<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 720)
    }

    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let r = self.r;
        let (top, bottom) = root.split_vertically(440);
        let t_ms: Vec<f64> = r.t.iter().map(|t| t * 1e3).collect();
        let x_max = *t_ms.last().unwrap_or(&1.0);
        let lo =
            r.y.iter()
                .zip(&r.cd)
                .map(|(y, c)| y - c)
                .fold(f64::INFINITY, f64::min);
        let hi =
            r.y.iter()
                .zip(&r.cd)
                .map(|(y, c)| y + c)
                .fold(f64::NEG_INFINITY, f64::max);
        let pad = 0.05 * (hi - lo).max(1e-9);
        let mut ch = ChartBuilder::on(&top)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, (lo - pad)..(hi + pad))
            .map_err(pe)?;
        ch.configure_mesh()
            .light_line_style(WHITE)
            .x_desc("t (ms)")
            .y_desc(format!("output ({})", self.unit))
            .draw()
            .map_err(pe)?;
        let band: Vec<(f64, f64)> = t_ms
            .iter()
            .zip(r.y.iter().zip(&r.cd))
            .map(|(t, (y, c))| (*t, y + c))
            .chain(
                t_ms.iter()
                    .zip(r.y.iter().zip(&r.cd))
                    .rev()
                    .map(|(t, (y, c))| (*t, y - c)),
            )
            .collect();
        let blue = RGBColor(0x1f, 0x77, 0xb4);
        let orange = RGBColor(0xff, 0x7f, 0x0e);
        ch.draw_series(std::iter::once(Polygon::new(band, blue.mix(0.2).filled())))
            .map_err(pe)?
            .label("nominal ± |C|Δ(t)")
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 14, y + 5)], blue.mix(0.2).filled())
            });
        let violet = RGBColor(0x94, 0x67, 0xbd);
        ch.draw_series(
            r.instants
                .iter()
                .map(|q| q * 1e3)
                .filter(|q| *q <= x_max)
                .map(|q| PathElement::new([(q, lo - pad), (q, hi + pad)], violet.mix(0.5))),
        )
        .map_err(pe)?
        .label("switching instants, iteration k")
        .legend(move |(x, y)| PathElement::new([(x + 7, y - 6), (x + 7, y + 6)], violet));
        ch.draw_series(LineSeries::new(
            t_ms.iter().copied().zip(r.y.iter().copied()),
            blue.stroke_width(2),
        ))
        .map_err(pe)?
        .label("nominal z(t), iteration k")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 14, y)], blue.stroke_width(2)));
        ch.draw_series(LineSeries::new(
            t_ms.iter().copied().zip(r.y1.iter().copied()),
            orange.stroke_width(1),
        ))
        .map_err(pe)?
        .label("nominal z(t), changed schedule k+1")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 14, y)], orange));
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(pe)?;
        // Lower panel: the bounds themselves.
        let bmax =
            r.cd.iter()
                .chain(r.ic.iter().filter(|v| v.is_finite()))
                .chain(
                    r.rows
                        .iter()
                        .filter_map(|row| row["c_delta_dt"].as_f64())
                        .collect::<Vec<_>>()
                        .iter(),
                )
                .copied()
                .fold(1e-12, f64::max);
        let mut cb = ChartBuilder::on(&bottom)
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, 0.0..bmax * 1.08)
            .map_err(pe)?;
        cb.configure_mesh()
            .light_line_style(WHITE)
            .x_desc("t (ms)")
            .y_desc(format!("bound ({})", self.unit))
            .draw()
            .map_err(pe)?;
        cb.draw_series(LineSeries::new(
            t_ms.iter().copied().zip(r.cd.iter().copied()),
            blue.stroke_width(2),
        ))
        .map_err(pe)?
        .label("|C|Δ(t) (3.25b)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 14, y)], blue.stroke_width(2)));
        cb.draw_series(LineSeries::new(
            t_ms.iter()
                .copied()
                .zip(r.ic.iter().copied())
                .filter(|(_, v)| v.is_finite()),
            orange.stroke_width(2),
        ))
        .map_err(pe)?
        .label("|C|Δ_IC(t) (3.27)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 14, y)], orange.stroke_width(2)));
        cb.draw_series(r.rows.iter().filter_map(|row| {
            let t = row["t_s"].as_f64()? * 1e3;
            let v = row["c_delta_dt"].as_f64()?;
            Some(Cross::new((t, v), 6, RED.stroke_width(2)))
        }))
        .map_err(pe)?
        .label("|C|Δ_DT at the samples (3.27)")
        .legend(|(x, y)| Cross::new((x + 7, y), 5, RED.stroke_width(2)));
        cb.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(pe)?;
        Ok(())
    }
}
