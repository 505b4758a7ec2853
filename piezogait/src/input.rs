//! Reading the files a command is given (scenarios, a run's `events.csv`, `summary.json`,
//! `plant.json`): only regular files (a FIFO would block, `/dev/zero` never ends), at most a
//! size fit for the kind of file, as UTF-8 text, every error naming the path.

use std::io::Read as _;
use std::path::Path;

/// The largest scenario file read (shipped ones are about 2 KiB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// The largest run file read back (`events.csv` holds one short row per disturbance,
/// `summary.json` a few hundred kB for a long robot run).
pub const MAX_RUN_FILE_BYTES: u64 = 64 << 20;

/// Why a file was not read. An I/O cause is part of the message, not a `source()` (the
/// launcher prints errors with their chain, which would repeat it).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("{path}: no such file")]
    Missing { path: String },
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{path}: is {kind}; allowed: a regular file")]
    NotRegular { path: String, kind: &'static str },
    #[error("{path}: larger than {max} bytes; allowed: at most {max} bytes")]
    TooLarge { path: String, max: u64 },
    #[error("{path}: not UTF-8 text (invalid byte at offset {offset})")]
    NotText { path: String, offset: usize },
}

fn kind_of(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// The text of the regular file `path` (symlinks followed), at most `max` bytes.
pub fn read_text(path: &Path, max: u64) -> Result<String, InputError> {
    let p = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|cause| match cause.kind() {
        std::io::ErrorKind::NotFound => InputError::Missing { path: p.clone() },
        _ => InputError::Io {
            path: p.clone(),
            cause,
        },
    })?;
    if !meta.is_file() {
        return Err(InputError::NotRegular {
            path: p,
            kind: kind_of(meta.file_type()),
        });
    }
    if meta.len() > max {
        return Err(InputError::TooLarge { path: p, max });
    }
    let io = |cause| InputError::Io {
        path: p.clone(),
        cause,
    };
    let f = std::fs::File::open(path).map_err(io)?;
    // The file may grow between the check and the read: never read more than `max`.
    let mut bytes = Vec::new();
    f.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(InputError::TooLarge { path: p, max });
    }
    String::from_utf8(bytes).map_err(|e| InputError::NotText {
        path: p,
        offset: e.utf8_error().valid_up_to(),
    })
}

/// Whether `path` exists at all (a dangling symlink counts), without following it.
pub fn exists(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_small_regular_text_files_are_read() {
        let d = std::env::temp_dir().join(format!("piezogait-input-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("a.toml");
        std::fs::write(&f, "x = 1\n").unwrap();
        assert_eq!(read_text(&f, 100).unwrap(), "x = 1\n");
        assert!(matches!(read_text(&f, 3), Err(InputError::TooLarge { .. })));
        let e = read_text(&d, 100).unwrap_err().to_string();
        assert!(e.contains("a directory"), "{e}");
        let e = read_text(Path::new("/dev/zero"), 100)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("/dev/zero") && e.contains("character device"),
            "{e}"
        );
        std::fs::write(&f, b"ok\xff").unwrap();
        let e = read_text(&f, 100).unwrap_err().to_string();
        assert!(e.contains("not UTF-8") && e.contains("offset 2"), "{e}");
        assert!(matches!(
            read_text(&d.join("none"), 100),
            Err(InputError::Missing { .. })
        ));
        std::fs::remove_dir_all(d).unwrap();
    }
}
