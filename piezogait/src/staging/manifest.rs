//! The manifest a command leaves in every output directory it commits into: which files in
//! it piezogait wrote, and which command wrote each (`run` for a co-simulation, the analysis's
//! name otherwise). A later commit deletes or replaces only files listed here, so a directory
//! given by the user never loses a file piezogait did not write.
//!
//! Format: one `owner<TAB>file name` per line, the file names single path components.

use std::path::Path;

use anyhow::{Context, Result, bail};

/// The manifest's file name in an output directory (hidden: it is bookkeeping, not a result).
pub const NAME: &str = ".piezogait-manifest";

/// Larger than any manifest piezogait writes (a run has a few dozen files).
const MAX_BYTES: u64 = 1 << 20;

/// What piezogait wrote into one directory.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Manifest {
    /// `(owner, file name)` in the order written.
    pub entries: Vec<(String, String)>,
}

/// Whether `name` is one plain path component (so a manifest can never point elsewhere).
pub fn is_plain_name(name: &str) -> bool {
    !name.is_empty() && name != "." && name != ".." && !name.contains(['/', '\0', '\t', '\n'])
}

impl Manifest {
    /// The manifest of `dir` (empty if it has none).
    pub fn read(dir: &Path) -> Result<Manifest> {
        let p = dir.join(NAME);
        let meta = match std::fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Manifest::default()),
            Err(e) => return Err(e).with_context(|| format!("reading {}", p.display())),
        };
        if !meta.is_file() || meta.len() > MAX_BYTES {
            bail!(
                "{}: not a piezogait manifest (allowed: a regular file of at most {MAX_BYTES} bytes)",
                p.display()
            );
        }
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let mut entries = Vec::new();
        for (i, line) in text.lines().enumerate() {
            match line.split_once('\t') {
                Some((owner, name)) if is_plain_name(name) && !owner.is_empty() => {
                    entries.push((owner.to_owned(), name.to_owned()));
                }
                _ => bail!(
                    "{} line {}: not a piezogait manifest line (owner<TAB>file name)",
                    p.display(),
                    i + 1
                ),
            }
        }
        Ok(Manifest { entries })
    }

    /// Whether piezogait wrote `name` here.
    pub fn lists(&self, name: &str) -> bool {
        self.entries.iter().any(|(_, n)| n == name)
    }

    /// The files `owner` wrote here.
    pub fn owned_by<'a>(&'a self, owner: &'a str) -> impl Iterator<Item = &'a str> + 'a {
        self.entries
            .iter()
            .filter(move |(o, _)| o == owner)
            .map(|(_, n)| n.as_str())
    }

    /// This manifest with every file in `gone` dropped and `owner`'s `names` added.
    pub fn replaced(&self, gone: &[String], owner: &str, names: &[String]) -> Manifest {
        let mut entries: Vec<(String, String)> = self
            .entries
            .iter()
            .filter(|(_, n)| !gone.contains(n) && !names.contains(n))
            .cloned()
            .collect();
        entries.extend(names.iter().map(|n| (owner.to_owned(), n.clone())));
        Manifest { entries }
    }

    /// The manifest's text.
    pub fn text(&self) -> String {
        self.entries
            .iter()
            .map(|(o, n)| format!("{o}\t{n}\n"))
            .collect()
    }

    /// Writes the manifest into `dir` through a temporary file renamed over the old one, so a
    /// failed write leaves the old manifest whole.
    pub fn write(&self, dir: &Path, tag: &str) -> Result<()> {
        let tmp = dir.join(format!("{NAME}.{tag}"));
        let p = dir.join(NAME);
        let written = std::fs::write(&tmp, self.text())
            .with_context(|| format!("writing {}", tmp.display()))
            .and_then(|()| {
                std::fs::rename(&tmp, &p).with_context(|| format!("writing {}", p.display()))
            });
        if written.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        written
    }
}
