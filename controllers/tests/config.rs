//! `[controller]` parsing, defaults and validation errors naming the dotted field.
use controllers::config::{ConfigError, ControllerConfig, ControllerKind};
use controllers::ha::HaParams;
use controllers::lqg::{LqgParams, LqgPreset, NominalModel};
use controllers::saa::{SaaParams, SaaVariant};
use nalgebra::{DMatrix, DVector, RowDVector};

fn parse(text: &str) -> Result<ControllerConfig, String> {
    toml::from_str::<ControllerConfig>(text).map_err(|e| e.to_string())
}

fn field_of(e: ConfigError) -> String {
    match e {
        ConfigError::OutOfRange { field, .. } | ConfigError::Invalid { field, .. } => field,
        other => panic!("{other:?}"),
    }
}

fn model() -> NominalModel {
    NominalModel {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -38590.0, -12.1]),
        b: DVector::from_vec(vec![0.0, 32300.0]),
        c: RowDVector::from_vec(vec![1.0, 0.0]),
        u_max_v: 15.0,
    }
}

#[test]
fn defaults_and_partial_tables() {
    let c = parse("kind = \"saa\"\n[saa]\nr = 0.2\nvariant = \"plain\"\n").unwrap();
    assert_eq!(c.kind, ControllerKind::Saa);
    assert_eq!(c.saa.r, 0.2);
    assert_eq!(c.saa.variant, SaaVariant::Plain);
    assert_eq!(c.saa.tau_init_s, SaaParams::default().tau_init_s);
    assert_eq!(c.ha, HaParams::default());
    c.validate().unwrap();
    let c = parse("kind = \"lqg\"\n[lqg]\npreset = \"paper-mems-leg\"\nr_u = 0.5\n").unwrap();
    let w = c.lqg.weights().unwrap();
    assert_eq!(
        (w.q_x.clone(), w.r_u),
        (vec![0.0, 1.0], 0.5),
        "explicit field over the preset"
    );
    assert_eq!(
        parse("kind = \"open-loop\"").unwrap().kind,
        ControllerKind::OpenLoop
    );
}

#[test]
fn unknown_fields_are_rejected() {
    assert!(parse("kind = \"ha\"\n[ha]\ngama_p = 0.1\n").is_err());
    assert!(parse("kind = \"ha\"\nextra = 1\n").is_err());
    assert!(parse("kind = \"pid\"").is_err());
}

#[test]
fn errors_name_the_dotted_field() {
    let bad = |cfg: ControllerConfig| field_of(cfg.validate().unwrap_err());
    let mut c = parse("kind = \"ha\"").unwrap();
    c.ha.gamma_p = f64::NAN;
    assert_eq!(bad(c.clone()), "controller.ha.gamma_p");
    c.ha = HaParams {
        sample_period_ns: 20_000_000,
        ..HaParams::default()
    };
    assert_eq!(bad(c.clone()), "controller.ha.sample_period_ns");
    c.ha = HaParams {
        tau_d_s: 0.01,
        ..HaParams::default()
    };
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("controller.ha.tau_d_s") && e.contains("0.00666"),
        "{e}"
    );
    c.ha = HaParams::default();
    c.ha.sensing_off.tolerance = 0.0;
    assert_eq!(bad(c.clone()), "controller.ha.sensing_off.tolerance");
    let mut c = parse("kind = \"saa\"").unwrap();
    c.saa.tau_init_s = vec![1e-3, 0.5e-3];
    assert_eq!(bad(c.clone()), "controller.saa.tau_init_s");
    c.saa = SaaParams {
        c: f64::INFINITY,
        ..SaaParams::default()
    };
    assert_eq!(bad(c.clone()), "controller.saa.c");
    let mut c = parse("kind = \"pwm\"").unwrap();
    c.pwm.carrier_hz = -1.0;
    assert_eq!(bad(c.clone()), "controller.pwm.carrier_hz");
    c.pwm.carrier_hz = 5000.0;
    c.lqg = LqgParams {
        preset: None,
        ..LqgParams::default()
    };
    assert_eq!(bad(c.clone()), "controller.lqg.q_x");
    let mut c = parse("kind = \"open-loop\"\n[open_loop]\ntoggles_s = [0.002, 0.001]\n").unwrap();
    assert_eq!(bad(c.clone()), "controller.open_loop.toggles_s");
    c.open_loop.toggles_s.clear();
    c.validate().unwrap();
}

#[test]
fn build_every_kind() {
    for kind in ["ha", "saa", "lqg", "pwm", "open-loop"] {
        let c = parse(&format!("kind = \"{kind}\"")).unwrap();
        let ctrl = c.build(Some(&model()), 1).unwrap();
        assert_eq!(ctrl.kind(), kind);
    }
    let c = parse("kind = \"lqg\"").unwrap();
    assert!(matches!(
        c.build(None, 1),
        Err(ConfigError::MissingModel { kind: "lqg" })
    ));
    let mut c = parse("kind = \"lqg\"").unwrap();
    c.lqg = LqgParams {
        q_x: Some(vec![1.0]),
        ..LqgParams::with_preset(LqgPreset::TunedMacroTestbed)
    };
    assert!(
        c.build(Some(&model()), 1).is_err(),
        "q_x length must match the model"
    );
}
