//! What `analyze saa-minima` prints: the counts of possible stationary and sign-certain
//! points, the output ranges, the boxes, and the model-vs-dissertation table.

use std::fmt::Write as _;

use analysis::SaaMinima;
use analysis::saa_minima::Interval;
use analysis::saa_minima::SaaMinimaSummary;
use clap::ValueEnum;

use crate::analyze::comparison::{Comparison, f3, table};
use crate::analyze::saa_minima::plan::{Form, Gronwall};

fn pair(i: Option<Interval>) -> Option<(f64, f64)> {
    i.map(|i| (i.lo, i.hi))
}

/// The model-vs-dissertation table.
pub fn comparison(r: &SaaMinima) -> Vec<Comparison> {
    let s = &r.summary;
    let d = s.dissertation;
    let ms = |v: f64| format!("{:.2}", v * 1e3);
    let mut rows = vec![
        Comparison::interval(
            "free y_f range (rad)",
            pair(s.free_output_range),
            (d.free_output_rad.lo, d.free_output_rad.hi),
            f3,
        ),
        Comparison::interval(
            "Figure 3.11 split, τ1 = 0.5 ms (rad)",
            pair(s.figure_3_11_gap),
            (d.figure_3_11_split_rad.lo, d.figure_3_11_split_rad.hi),
            f3,
        ),
    ];
    if let Some(b) = &s.dissertation_box {
        rows.push(Comparison::interval(
            "targets of the dissertation's box (rad)",
            pair(b.targets),
            (d.box_targets_rad.lo, d.box_targets_rad.hi),
            f3,
        ));
        rows.push(Comparison::text(
            "possible stationary points in that box",
            format!("{} of {}", b.stationary_points, b.points),
            "none".to_owned(),
            b.stationary_points > 0,
        ));
    }
    let diss = [d.tau1_s, d.tau2_s, d.tau3_s];
    if let Some(b) = &s.initial_box {
        for (q, (m, dq)) in b.tau_ranges_s.iter().zip(diss).enumerate() {
            rows.push(Comparison::interval(
                &format!("initial box τ{} (ms), largest free box", q + 1),
                Some((m.lo, m.hi)),
                (dq.lo, dq.hi),
                ms,
            ));
        }
    }
    rows
}

fn name(v: impl ValueEnum) -> String {
    v.to_possible_value()
        .map_or(String::new(), |p| p.get_name().to_owned())
}

fn iv(i: Option<Interval>, scale: f64, unit: &str) -> String {
    i.map_or("none".to_owned(), |i| {
        format!("{:.3} – {:.3}{unit}", i.lo * scale, i.hi * scale)
    })
}

/// The printed report: counts, ranges, boxes, and the table.
pub fn text(
    r: &SaaMinima,
    tau_step: f64,
    gronwall: Gronwall,
    form: Form,
    secs: f64,
    rows: &[Comparison],
) -> String {
    let s = &r.summary;
    let c = &r.config;
    let ax = &c.axes_s[0];
    let mut o = String::new();
    let _ = writeln!(
        o,
        "SAA local minima (3.50)-(3.57), mems-leg: Q = {}, t_f {} ms, τ axes {:.2}–{:.2} ms by {:.2} ms \
({} ordered points), grid {} µs, Gronwall {}, derivative {}; {secs:.2} s on {} thread(s)",
        c.axes_s.len(),
        c.t_f_s * 1e3,
        ax[0] * 1e3,
        ax[ax.len() - 1] * 1e3,
        tau_step * 1e3,
        s.points,
        c.step_s * 1e6,
        name(gronwall),
        name(form),
        c.threads
    );
    let _ = writeln!(
        o,
        "  possible stationary points (every ∂y_f/∂τ_q may vanish): {}; sign-certain points: {}",
        s.stationary_points, s.certain_points
    );
    let _ = writeln!(
        o,
        "  reachable y_f: {}; free output gaps: {}",
        iv(s.reachable_output, 1.0, " rad"),
        s.free_output_gaps
            .iter()
            .map(|g| iv(Some(*g), 1.0, ""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    o += &boxes(&r.summary);
    o += &table("Model vs dissertation (§3.4.2.2):", rows);
    o
}

/// The boxes (free of possible stationary points, sign-certain, the dissertation's) and the
/// outputs at the dissertation's initial guess and reported optimum.
fn boxes(s: &SaaMinimaSummary) -> String {
    let mut o = String::new();
    let boxes = [
        (
            "largest box free of possible stationary points",
            &s.initial_box,
        ),
        ("largest sign-certain (monotone) box", &s.monotone_box),
    ];
    for (what, b) in boxes {
        match b {
            Some(b) => {
                let _ = writeln!(
                    o,
                    "  {what}: {} ({} points); targets {}",
                    b.tau_ranges_s
                        .iter()
                        .enumerate()
                        .map(|(q, t)| format!("τ{} {}", q + 1, iv(Some(*t), 1e3, " ms")))
                        .collect::<Vec<_>>()
                        .join(", "),
                    b.points,
                    iv(b.targets, 1.0, " rad")
                );
            }
            None => {
                let _ = writeln!(o, "  {what}: none");
            }
        }
    }
    if let Some(b) = &s.dissertation_box {
        let _ = writeln!(
            o,
            "  dissertation's box (τ1 0.1–0.8, τ2 1–1.4, τ3 1.6–1.8 ms): {} points, {} possible stationary, \
{} with an uncertain sign; targets {}",
            b.points,
            b.stationary_points,
            b.uncertain_sign_points,
            iv(b.targets, 1.0, " rad")
        );
    }
    for (what, p) in [
        (
            "dissertation's initial guess 0.7, 1.1, 1.7 ms",
            &s.at_initial_guess,
        ),
        ("reported optimum 0.5, 0.89, 1.27 ms", &s.at_optimum),
    ] {
        if let Some(p) = p {
            let _ = writeln!(
                o,
                "  at the {what}: nominal y_f {:.4} rad, every plant in {}",
                p.y_f_nominal,
                iv(Some(p.y_f), 1.0, " rad")
            );
        }
    }
    o
}
