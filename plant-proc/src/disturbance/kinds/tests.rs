use super::*;
use crate::disturbance::csv;
use crate::disturbance::kind::MAX_NUMBERS;

/// A disturbance of kind `def` with distinct numbers (whole ones whole).
fn sample(def: &KindDef) -> Disturbance {
    let mut v = [0.0; MAX_NUMBERS];
    for (i, (n, x)) in def.numbers.iter().zip(&mut v).enumerate() {
        *x = if n.slot.whole() {
            i as f64
        } else {
            0.25 + i as f64 / 8.0
        };
    }
    Disturbance::from_numbers(def, &v).unwrap_or_else(|| panic!("{} has no variant", def.name))
}

/// Every registered kind is a variant spelled as its name, with its own wire number and
/// subcommand; each of its numbers has a row, a slot and a column of its own, whole where the
/// wire and the log carry whole numbers; `inject` types each number once.
#[test]
fn every_kind_is_registered_once_and_consistent() {
    for (i, def) in REGISTRY.iter().enumerate() {
        let d = sample(def);
        assert_eq!(d.def().name, def.name);
        let json = serde_json::to_value(d).unwrap();
        assert_eq!(
            json["kind"], def.name,
            "the variant's kebab-case name is its kind's"
        );
        for other in &REGISTRY[..i] {
            assert_ne!(other.name, def.name);
            assert_ne!(other.wire, def.wire, "{}", def.name);
            assert_ne!(other.cli.name, def.cli.name, "{}", def.name);
        }
        assert!(def.numbers.len() <= MAX_NUMBERS, "{}", def.name);
        let mut order = def.cli.order.to_vec();
        order.sort_unstable();
        let all: Vec<usize> = (0..def.numbers.len()).collect();
        assert_eq!(order, all, "{}: each number typed once", def.name);
        for (j, n) in def.numbers.iter().enumerate() {
            assert!(
                def.rows.iter().any(|r| r.key == n.key),
                "{}: {}",
                def.name,
                n.key
            );
            assert_eq!(
                n.slot.whole(),
                n.column.whole(),
                "{}: {}",
                def.name,
                n.field
            );
            for m in &def.numbers[..j] {
                assert_ne!(m.slot, n.slot, "{}: {}", def.name, n.field);
                assert_ne!(m.column, n.column, "{}: {}", def.name, n.field);
                assert_ne!(m.arg.id, n.arg.id, "{}: {}", def.name, n.field);
            }
        }
        assert_eq!(DISTURBANCE_KINDS[i].0, def.name);
        assert_eq!(KINDS[i], def.name);
        assert_eq!(by_name(def.name).map(|k| k.wire), Some(def.wire));
        assert_eq!(by_wire(def.wire).map(|k| k.name), Some(def.name));
    }
    assert!(by_name("gust").is_none() && by_wire(0).is_none());
}

/// A kind's numbers are its fields, and a scenario entry with a key it does not have is
/// refused (each kind's struct denies unknown fields).
#[test]
fn every_kind_round_trips_its_numbers_and_refuses_foreign_keys() {
    for def in REGISTRY {
        let d = sample(def);
        assert_eq!(Disturbance::from_numbers(def, &d.numbers()), Some(d));
        let mut json = serde_json::to_value(d).unwrap();
        assert_eq!(
            serde_json::from_value::<Disturbance>(json.clone()).unwrap(),
            d
        );
        json["bogus"] = 1.into();
        let e = serde_json::from_value::<Disturbance>(json)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `bogus`"), "{}: {e}", def.name);
    }
}

/// What each kind asks of the body.
#[derive(Debug, Default, PartialEq)]
struct Calls(Vec<String>);

impl Target for Calls {
    fn set_friction(&mut self, mu: f64) {
        self.0.push(format!("friction {mu}"));
    }
    fn add_friction_patch(&mut self, rect_m: [f64; 4], mu: f64) {
        self.0.push(format!("patch {rect_m:?} {mu}"));
    }
    fn set_payload_kg(&mut self, kg: f64) {
        self.0.push(format!("payload {kg}"));
    }
    fn apply_push(&mut self, impulse_n_s: [f64; 3]) {
        self.0.push(format!("push {impulse_n_s:?}"));
    }
    fn set_joint_scales(&mut self, leg: usize, joint: usize, stiffness: f64, gain: f64) {
        self.0
            .push(format!("joint {leg} {joint} {stiffness} {gain}"));
    }
}

fn calls(d: Disturbance) -> Vec<String> {
    let mut c = Calls::default();
    d.apply(&mut c);
    c.0
}

#[test]
fn each_kind_makes_its_change_on_the_body() {
    let d = |name: &str| sample(by_name(name).unwrap());
    assert_eq!(calls(d("friction")), ["friction 0.25"]);
    assert_eq!(calls(d("payload")), ["payload 0.25"]);
    assert_eq!(calls(d("push")), ["push [0.25, 0.375, 0.5]"]);
    assert_eq!(calls(d("joint")), ["joint 0 1 0.5 0.625"]);
    assert_eq!(
        calls(d("terrain-patch")),
        ["patch [0.375, 0.5, 0.625, 0.75] 0.25"]
    );
}

/// The throw-away kind of [`ageing`] (registered in test builds only) is read from a
/// scenario, checked, sent, logged, replayed, hashed and applied by its description alone.
#[test]
fn a_throw_away_kind_works_end_to_end() {
    use super::ageing::Ageing;
    let s: crate::disturbance::ScheduledDisturbance = serde_json::from_value(serde_json::json!(
        {"t_s": 1.0, "kind": "ageing", "leg": 3, "factor": 0.9}
    ))
    .unwrap();
    let d = Disturbance::from(Ageing {
        leg: 3,
        factor: 0.9,
    });
    assert_eq!(s.what, d);
    s.validate(0, 6).unwrap();
    let e = s.what.validate("", 3).unwrap_err().to_string();
    assert_eq!(e, "leg: is 3; allowed: integers 0..=2 (plant.legs − 1)");
    let too_much = Disturbance::from(Ageing {
        leg: 0,
        factor: 1.5,
    });
    assert_eq!(too_much.validate("", 6).unwrap_err().field, "factor");

    let mut m = d.to_inject(7);
    assert_eq!(
        (m.kind, m.leg, m.value, m.stiffness, m.gain),
        (99, 3, 0.9, 1.0, 1.0)
    );
    m.header.protocol = ipc_types::PROTOCOL_VERSION;
    assert_eq!(Disturbance::from_inject(&m), Ok(d));

    let mut row = Vec::new();
    csv::write_row(&mut row, 1_000_000_000, &d).unwrap();
    let row = String::from_utf8(row).unwrap();
    assert_eq!(
        row,
        "1.000000000,1000000000,ageing,0,0,0,0,0,3,0,0.9,1,0,0,0,0\n"
    );
    assert_eq!(csv::parse_row(row.trim_end()), Ok((1_000_000_000, d)));

    assert_eq!(d.hash_words(), [103.0, 0.9, 0.0, 0.0, 0.0, 48.0, 1.0, 1.0]);
    assert_eq!(calls(d), ["joint 3 0 0.9 0.9", "joint 3 1 0.9 0.9"]);
    assert!(
        DISTURBANCE_KINDS
            .iter()
            .any(|(k, rows, _)| *k == "ageing" && rows.len() == 2)
    );
}
