//! Tests of the SAA local-minimum analysis (3.53)-(3.57), Appendix C.

use analysis::saa_minima::axis;
use analysis::{
    DerivativeForm, GronwallForm, MinimaModel, SaaAnalyzer, SaaMinimaConfig, analyze_saa_minima,
};
use plant_proc::joint::preset;

fn mems() -> MinimaModel {
    MinimaModel::from_preset(&preset("mems-leg").unwrap())
}

#[test]
#[ignore = "full default grid (~10^4 points); run with --ignored --nocapture for the report"]
fn mems_leg_default_grid_report() {
    for gronwall in [GronwallForm::Printed, GronwallForm::Kernel] {
        for form in [DerivativeForm::Printed, DerivativeForm::Jump, DerivativeForm::Intersection] {
            let cfg = SaaMinimaConfig {
                gronwall,
                form,
                ..SaaMinimaConfig::default()
            };
            let start = std::time::Instant::now();
            let r = analyze_saa_minima(&mems(), &cfg, &|_, _| {}).unwrap();
            let el = start.elapsed();
            let s = &r.summary;
            let j = |v: &dyn erased::Ser| v.json();
            println!(
                "== {gronwall:?} {form:?}: {el:.2?} points {} stationary {} certain {}\n  reachable {}\n  free {}\n  gaps {}\n  fig3.11 {}\n  box {}\n  monotone {}\n  diss box {}",
                s.points,
                s.stationary_points,
                s.certain_points,
                j(&s.reachable_output),
                j(&s.free_output_range),
                j(&s.free_output_gaps),
                j(&s.figure_3_11_gap),
                j(&s.initial_box),
                j(&s.monotone_box),
                j(&s.dissertation_box),
            );
        }
    }
    let _ = (axis(0.0, 1.0, 0.5), SaaAnalyzer::new);
}

mod erased {
    pub trait Ser {
        fn json(&self) -> String;
    }
    impl<T: serde::Serialize> Ser for T {
        fn json(&self) -> String {
            serde_json::to_string(self).unwrap()
        }
    }
}
