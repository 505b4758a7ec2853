//! The scenarios shipped in `scenarios/`, compiled in so `piezogait run NAME` works from any
//! directory.

macro_rules! shipped {
    ($($name:literal),* $(,)?) => {
        &[$(($name, include_str!(concat!("../../../../scenarios/", $name, ".toml")))),*]
    };
}

/// (name, TOML text) of every shipped scenario.
pub const ALL: &[(&str, &str)] = shipped![
    "saa-mems",
    "ha-macro",
    "lqg-macro",
    "pwm-macro",
    "lqg-mems",
    "pwm-mems",
    "lqg-macro-paper",
    "lqg-mems-paper",
    "open-loop-mems",
    "hexapod-tripod-flat",
    "hexapod-tripod-open-loop",
    "hexapod-ha",
    "hexapod-disturbances",
    "hexapod-rough",
    "external-rust-mems",
    "external-rust-hexapod",
];

#[cfg(test)]
mod tests {
    /// `ALL` names every `scenarios/*.toml` once: a scenario added to the folder but not
    /// here (or left here after its file went) fails this.
    #[test]
    fn every_scenario_file_is_shipped_once() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios");
        let mut files: Vec<String> = (std::fs::read_dir(dir).expect("scenarios/"))
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        files.sort();
        let mut names: Vec<String> = super::ALL.iter().map(|(n, _)| (*n).to_owned()).collect();
        names.sort();
        assert_eq!(names, files);
    }
}
