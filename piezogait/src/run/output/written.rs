//! The files a run wrote, as `run` lists them.

/// The files the run wrote, sorted: its manifest's (a user's own files in an `--out`
/// directory are not the run's), else what the directory holds (hidden files left out).
pub fn listing(dir: &std::path::Path) -> Vec<String> {
    let manifest = crate::staging::manifest::Manifest::read(dir).unwrap_or_default();
    let mut names: Vec<String> = if manifest.entries.is_empty() {
        std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| !n.starts_with('.'))
            .collect()
    } else {
        manifest.entries.into_iter().map(|(_, n)| n).collect()
    };
    names.sort();
    // A file written twice (a replaced plot) is listed once.
    names.dedup();
    numbered_runs(names)
}

/// Files numbered by process (`controller-0.json` … `controller-47.json`) as one entry in
/// shell brace form, `controller-{0..47}.json`, when there are three or more of them and the
/// numbers run without a gap; everything else as it is, in order.
fn numbered_runs(names: Vec<String>) -> Vec<String> {
    let split = |n: &str| {
        let (stem, ext) = n.rsplit_once('.')?;
        let (prefix, k) = stem.rsplit_once('-')?;
        let k: u32 = k.parse().ok()?;
        Some((format!("{prefix}-"), k, format!(".{ext}")))
    };
    let mut out: Vec<String> = Vec::with_capacity(names.len());
    let mut groups: Vec<(String, String, Vec<u32>, usize)> = Vec::new();
    for n in &names {
        match split(n) {
            Some((prefix, k, ext)) => {
                if let Some(g) = groups.iter_mut().find(|g| g.0 == prefix && g.1 == ext) {
                    g.2.push(k);
                } else {
                    groups.push((prefix, ext, vec![k], out.len()));
                    out.push(n.clone());
                }
            }
            None => out.push(n.clone()),
        }
    }
    for (prefix, ext, mut ks, at) in groups.into_iter().rev() {
        ks.sort_unstable();
        let gapless = ks.windows(2).all(|w| w[1] == w[0] + 1);
        if ks.len() >= 3 && gapless {
            out[at] = format!("{prefix}{{{}..{}}}{ext}", ks[0], ks[ks.len() - 1]);
        } else {
            let rest = ks.iter().map(|k| format!("{prefix}{k}{ext}"));
            out.splice(at..=at, rest);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::numbered_runs;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_gapless_run_of_numbered_files_reads_as_one_brace_entry() {
        let mut v: Vec<String> = (0..48).map(|k| format!("controller-{k}.json")).collect();
        v.extend(names(&["body.csv", "summary.json"]));
        v.sort();
        assert_eq!(
            numbered_runs(v),
            names(&["body.csv", "controller-{0..47}.json", "summary.json"])
        );
    }

    #[test]
    fn short_or_gapped_runs_stay_file_by_file_in_numeric_order() {
        let one = names(&["controller-0.json", "edges.csv"]);
        assert_eq!(numbered_runs(one.clone()), one);
        let gapped = names(&[
            "a.csv",
            "controller-0.json",
            "controller-10.json",
            "controller-2.json",
        ]);
        assert_eq!(
            numbered_runs(gapped),
            names(&[
                "a.csv",
                "controller-0.json",
                "controller-2.json",
                "controller-10.json"
            ])
        );
        let plain = names(&["frames.csv", "joint-errors.png", "power-per-leg.svg"]);
        assert_eq!(numbered_runs(plain.clone()), plain);
    }
}
