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
            let mut s = r.summary.clone();
            s.at_initial_guess = None;
            s.at_optimum = None;
            println!("== {gronwall:?} {form:?}: {el:.2?}\n{}", serde_json::to_string(&s).unwrap());
            println!("guess {}", serde_json::to_string(&r.summary.at_initial_guess).unwrap());
            println!("opt {}", serde_json::to_string(&r.summary.at_optimum).unwrap());
        }
    }
    let _ = (axis(0.0, 1.0, 0.5), SaaAnalyzer::new);
}
