//! What `analyze bounds` prints, and the schedule as `bounds.json` records it.

use std::fmt::Write as _;

use serde_json::json;

use crate::analyze::args::Preset;
use crate::analyze::bounds::compute::Computed;
use crate::analyze::bounds::plan::{Form, Plan, SolverKind};

/// The schedule as `bounds.json` describes it.
pub fn schedule_json(p: &Plan, instants: &[f64]) -> serde_json::Value {
    match &p.form {
        Form::Ha { tau, fd } => json!({
            "form": "ha (3.20)", "tau_p_s": tau[0], "tau_s_s": tau[1], "tau_d_s": tau[2],
            "f_d_hz": fd, "initial_on": p.initial_on, "instants_s": instants}),
        Form::Instants(_) => json!({
            "form": "instants", "initial_on": p.initial_on, "instants_s": instants}),
    }
}

/// The printed report: the largest bound, the table of (3.27) at the samples, and what the
/// dissertation says.
pub fn text(p: &Plan, preset: Preset, solver: SolverKind, r: &Computed, unit: &str) -> String {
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
        solver.name(),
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
    s += &dissertation(preset, r);
    s
}

/// What the dissertation says about this case, next to the model's figure.
fn dissertation(preset: Preset, r: &Computed) -> String {
    let mut s = String::new();
    let ms = |v: f64| format!("{:.3}", v * 1e3);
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
