//! Printing that never panics: `println!` and `eprintln!` panic when stdout or stderr cannot
//! be written (a closed pipe, `> /dev/full`, a full disk), which would lose results already
//! computed or being written. Everything the launcher prints goes through here and ignores
//! such failures: the results on disk and the exit status are what count.

use std::io::Write as _;

/// Prints to stdout, ignoring write errors.
pub fn say(text: &str) {
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

/// Prints to stderr, ignoring write errors.
pub fn tell(text: &str) {
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// A line through [`say`].
macro_rules! sayln {
    ($($t:tt)*) => {
        $crate::say::say(&format!("{}\n", format_args!($($t)*)))
    };
}

/// A line through [`tell`].
macro_rules! tellln {
    ($($t:tt)*) => {
        $crate::say::tell(&format!("{}\n", format_args!($($t)*)))
    };
}

pub(crate) use {sayln, tellln};
