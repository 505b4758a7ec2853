//! Issue 17, point 3: every shipped scenario's `summary.json` (run briefly) validates against
//! the shipped JSON Schema (`schemas/summary.schema.json`, draft 2020-12), which allows no
//! field it does not describe: a field added without its description (and unit) fails here.

use piezogait_tests::{piezogait_cmd, root, run_ok, scratch};

fn schema() -> serde_json::Value {
    let path = root().join("schemas/summary.schema.json");
    let text = std::fs::read_to_string(&path).expect("the shipped schema");
    serde_json::from_str(&text).expect("the schema is JSON")
}

/// The shipped scenarios, as `piezogait scenarios` lists them.
fn shipped() -> Vec<String> {
    let o = piezogait_cmd(&["scenarios"]);
    assert!(o.status.success());
    let names: Vec<String> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .collect();
    assert!(names.len() >= 10, "{names:?}");
    names
}

/// Every description is a non-empty text: the schema documents every field it allows.
fn every_property_is_described(v: &serde_json::Value, at: &str) {
    if let Some(props) = v.get("properties").and_then(|p| p.as_object()) {
        for (k, p) in props {
            let d = p.get("description").and_then(|d| d.as_str()).unwrap_or("");
            assert!(!d.trim().is_empty(), "{at}.{k} has no description");
            every_property_is_described(p, &format!("{at}.{k}"));
        }
    }
    if let Some(items) = v.get("items") {
        every_property_is_described(items, &format!("{at}[]"));
    }
}

#[test]
fn every_shipped_scenarios_summary_matches_the_schema() {
    let schema = schema();
    every_property_is_described(&schema, "summary");
    let validator = jsonschema::draft202012::new(&schema).expect("a valid draft 2020-12 schema");
    for name in shipped() {
        // Brief: two iterations (robot runs: 0.1 s of 50 steps/s), one truth probe so the
        // optional leg fields appear too.
        let mut sets = vec!["--set", "plant.iterations=2"];
        if !name.starts_with("hexapod") {
            sets.extend(["--set", "plant.truth_probe_s=0.001"]);
        }
        let d = scratch(&format!("schema-{name}"));
        let s = run_ok(&name, &d, &sets);
        assert_eq!(s["schema_version"], 3);
        let errors: Vec<String> = validator
            .iter_errors(&s)
            .map(|e| format!("{} at {}", e, e.instance_path()))
            .collect();
        assert!(errors.is_empty(), "{name}: {errors:#?}");
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// The schema is strict: a v1 field (a duplicate spelling) or a field of the wrong type fails.
#[test]
fn the_schema_refuses_undescribed_and_mistyped_fields() {
    let schema = schema();
    let validator = jsonschema::draft202012::new(&schema).unwrap();
    let d = scratch("schema-strict");
    let good = run_ok("saa-mems", &d, &["--set", "plant.iterations=2"]);
    assert!(validator.is_valid(&good));
    let mut v1 = good.clone();
    v1["power"]["energy_uj"] = serde_json::json!({"total": 1.0});
    assert!(
        !validator.is_valid(&v1),
        "power.energy_uj (v1) is not in v2"
    );
    let mut wrong = good.clone();
    wrong["power"]["total_uW"] = serde_json::json!({"total": 1.0});
    assert!(!validator.is_valid(&wrong), "power.total_uW is a number");
    let _ = std::fs::remove_dir_all(&d);
}
