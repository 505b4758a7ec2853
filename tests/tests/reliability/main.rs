//! Issue 16 (reliability, the launcher's side) and issue 17 point 2 (a directory per run):
//! each test is named after the defect it guards and runs the real binaries.
//!
//! `PIEZOGAIT_UNDER_TEST=/path/to/piezogait` runs these tests against another build (its
//! role binaries beside it), e.g. the one before the fixes, to see each test fail there.
//!
//! * [`runs`]: where runs write (their own directory, never over a file piezogait did not
//!   write), atomic commits, a full disk, replay.
//! * [`inject`]: injection opt-in, and a run of another user.
//! * [`inputs`]: bounded and clearly refused input: `--set`, files, grid flags, seeds,
//!   switching instants, ignored options, unwritable `--out`, error wording.
//! * [`concurrent`]: one writer per output directory, the others told so.
//! * [`outdirs`]: no command replaces a user's own file in its output directory.
//! * [`children`]: external controllers that misbehave as processes (issue 25).

mod children;
mod common;
mod concurrent;
mod inject;
mod inputs;
mod outdirs;
mod runs;
