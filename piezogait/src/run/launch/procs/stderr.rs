//! A child's stderr: a thread copies the pipe into `<role>.stderr` while keeping the last
//! lines in memory (so the cause of a failure reaches the launcher even when the output
//! directory's disk is full). Both are bounded whatever the child writes (issue 25, defect
//! 9): the file keeps the first and the last half of `run.stderr_limit_bytes` with a line
//! saying how many bytes between them were dropped, and each kept line at most
//! [`LINE_BYTES`]. The copy ends at the end of the pipe, or, once the child has
//! been reaped and its process group stopped, when the pipe stays idle: a process that left
//! the group may hold the pipe's write end for ever (issue 25, defect 8).

use std::collections::VecDeque;
use std::io::{Read, Seek, SeekFrom, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Lines of a child's stderr kept for the error message, and the longest line kept whole.
const TAIL_LINES: usize = 20;
const LINE_BYTES: usize = 4096;

/// After the child is gone: how long the pipe may stay idle, and how long it may keep
/// delivering, before the copy stops.
const IDLE: Duration = Duration::from_millis(50);
const DRAIN: Duration = Duration::from_millis(500);

/// The copy of a child's stderr: the thread writing `<role>.stderr` and the last lines.
pub(super) struct StderrTee {
    path: PathBuf,
    tail: Arc<Mutex<VecDeque<String>>>,
    /// The first write to the file that failed (e.g. ENOSPC), as text.
    write_error: Arc<Mutex<Option<String>>>,
    /// Set once the child is gone: the copy ends when the pipe is idle.
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl StderrTee {
    /// Starts copying `pipe` into `path`, keeping at most `limit` bytes of it there.
    pub(super) fn start(pipe: std::process::ChildStderr, path: PathBuf, limit: u64) -> Self {
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
        let write_error = Arc::new(Mutex::new(None));
        let stop = Arc::new(AtomicBool::new(false));
        let (t, w, s, p) = (
            tail.clone(),
            write_error.clone(),
            stop.clone(),
            path.clone(),
        );
        let thread = std::thread::spawn(move || copy(pipe, &p, limit, &t, &w, &s));
        StderrTee {
            path,
            tail,
            write_error,
            stop,
            thread: Some(thread),
        }
    }

    /// Ends the copy (the child has been reaped and its group stopped): what is still in the
    /// pipe is read unless the pipe stays idle for [`IDLE`] or keeps delivering past [`DRAIN`].
    pub(super) fn finish(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    /// The last lines, control characters escaped (they go to a terminal).
    pub(super) fn tail(&self) -> String {
        let lines = self.tail.lock().map(|t| t.clone()).unwrap_or_default();
        let mut text = escape_controls(&Vec::from(lines).join("\n"));
        if let Some(e) = self.write_error.lock().ok().and_then(|e| e.clone()) {
            text.push_str(&format!(
                "\n(writing {}: {e}; the lines above came through the pipe)",
                self.path.display()
            ));
        }
        text
    }
}

/// `text` with every control character but newline and tab escaped (ESC as `\x1b`): a
/// child's output echoed to the terminal must not drive it (issue 25, defect 15).
fn escape_controls(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\n' | '\t' => out.push(c),
            // C0, DEL and C1: all below U+0100.
            c if c.is_control() => out.push_str(&format!("\\x{:02x}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

/// Whether the pipe has something to read (or has ended) within `wait`; None: a signal
/// interrupted the wait.
fn readable(fd: i32, wait: Duration) -> Option<bool> {
    let mut p = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: poll reads and writes only the one pollfd we pass.
    let r = unsafe { libc::poll(&mut p, 1, wait.as_millis() as libc::c_int) };
    match r {
        0 => Some(false),
        r if r > 0 => Some(true),
        _ if std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted => None,
        // A pipe poll cannot fail otherwise; reading then reports the end.
        _ => Some(true),
    }
}

/// Copies `pipe` into the file at `path` (best effort: the first failure is remembered; at
/// most `limit` bytes, see [`Bounded`]) and its last [`TAIL_LINES`] lines into `tail`, until
/// the pipe ends or, once `stop` is set, is idle.
fn copy(
    mut pipe: std::process::ChildStderr,
    path: &Path,
    limit: u64,
    tail: &Mutex<VecDeque<String>>,
    write_error: &Mutex<Option<String>>,
    stop: &AtomicBool,
) {
    let mut file = std::fs::File::create(path).map_err(|e| e.to_string());
    let fd = pipe.as_raw_fd();
    let mut buf = vec![0u8; 64 * 1024];
    let mut bounded = Bounded::new(limit);
    let mut lines = Lines::default();
    let mut stopped_at: Option<Instant> = None;
    loop {
        let stopping = stop.load(Ordering::SeqCst);
        if stopping && stopped_at.get_or_insert_with(Instant::now).elapsed() > DRAIN {
            break;
        }
        match readable(
            fd,
            if stopping {
                IDLE
            } else {
                Duration::from_millis(100)
            },
        ) {
            Some(true) => {}
            Some(false) if stopping => break,
            Some(false) | None => continue,
        }
        let n = match pipe.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(_) => break,
        };
        let chunk = &buf[..n];
        let now = bounded.take(chunk);
        write_best_effort(&mut file, write_error, |f| f.write_all(now));
        lines.push(chunk, tail);
    }
    lines.end(tail);
    if let Some((cut, trailer)) = bounded.ending() {
        write_best_effort(&mut file, write_error, |f| {
            f.set_len(cut)?;
            f.seek(SeekFrom::Start(cut))?;
            f.write_all(&trailer)
        });
    }
}

/// Runs `write` on the file unless an earlier write failed; remembers the first failure.
fn write_best_effort(
    file: &mut Result<std::fs::File, String>,
    write_error: &Mutex<Option<String>>,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) {
    if let Ok(f) = file.as_mut()
        && let Err(e) = write(f)
    {
        *file = Err(e.to_string());
    }
    if let Err(e) = file
        && let Ok(mut w) = write_error.lock()
    {
        w.get_or_insert_with(|| e.clone());
    }
}

/// What `<role>.stderr` keeps of a stream: its first `limit` bytes as they come; if more
/// come, at the end the file is cut to the first half of `limit` and followed by a line
/// counting the dropped bytes and the stream's last half of `limit` (kept in memory).
struct Bounded {
    limit: u64,
    total: u64,
    last: VecDeque<u8>,
}

impl Bounded {
    fn new(limit: u64) -> Self {
        Bounded {
            limit,
            total: 0,
            last: VecDeque::new(),
        }
    }

    fn head(&self) -> u64 {
        self.limit / 2
    }

    fn last_cap(&self) -> usize {
        (self.limit - self.head()) as usize
    }

    /// Takes `chunk`, the stream's next bytes; returns the part to write to the file now.
    fn take<'a>(&mut self, chunk: &'a [u8]) -> &'a [u8] {
        let room = self.limit.saturating_sub(self.total);
        let now = &chunk[..chunk.len().min(room as usize)];
        self.total += chunk.len() as u64;
        let cap = self.last_cap();
        self.last.extend(&chunk[chunk.len().saturating_sub(cap)..]);
        let excess = self.last.len().saturating_sub(cap);
        self.last.drain(..excess);
        now
    }

    /// If more than `limit` bytes came: where to cut the file, and what follows the cut.
    fn ending(&self) -> Option<(u64, Vec<u8>)> {
        if self.total <= self.limit {
            return None;
        }
        let dropped = self.total - self.head() - self.last.len() as u64;
        let mut trailer = format!("\n[piezogait: {dropped} bytes dropped]\n").into_bytes();
        trailer.extend(&self.last);
        Some((self.head(), trailer))
    }
}

/// The line being read: its first [`LINE_BYTES`] bytes, and how many more it had.
#[derive(Default)]
struct Lines {
    line: Vec<u8>,
    more: u64,
}

impl Lines {
    /// Takes the stream's next bytes; each completed line goes to `tail`.
    fn push(&mut self, chunk: &[u8], tail: &Mutex<VecDeque<String>>) {
        for piece in chunk.split_inclusive(|b| *b == b'\n') {
            let (body, ended) = match piece.strip_suffix(b"\n") {
                Some(body) => (body, true),
                None => (piece, false),
            };
            let room = LINE_BYTES - self.line.len();
            self.line.extend_from_slice(&body[..body.len().min(room)]);
            self.more += body.len().saturating_sub(room) as u64;
            if ended {
                self.end(tail);
            }
        }
    }

    /// Ends the line (a newline, or the end of the stream) unless nothing is in it.
    fn end(&mut self, tail: &Mutex<VecDeque<String>>) {
        if self.line.is_empty() && self.more == 0 {
            return;
        }
        let mut text = String::from_utf8_lossy(&self.line)
            .trim_end_matches('\r')
            .to_owned();
        if self.more > 0 {
            text.push_str(&format!(" [... {} more bytes on this line]", self.more));
        }
        if let Ok(mut t) = tail.lock() {
            if t.len() == TAIL_LINES {
                t.pop_front();
            }
            t.push_back(text);
        }
        self.line.clear();
        self.more = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `chunks` through a [`Bounded`] of `limit` into a vector standing for the file.
    fn file_of(limit: u64, chunks: &[&[u8]]) -> Vec<u8> {
        let mut b = Bounded::new(limit);
        let mut file = Vec::new();
        for c in chunks {
            file.extend_from_slice(b.take(c));
        }
        if let Some((cut, trailer)) = b.ending() {
            file.truncate(cut as usize);
            file.extend(trailer);
        }
        file
    }

    #[test]
    fn the_file_keeps_all_of_a_short_stream_and_both_ends_of_a_long_one() {
        assert_eq!(file_of(10, &[&b"abc"[..], &b"defghij"[..]]), b"abcdefghij");
        let long: Vec<u8> = (0..100u8).collect();
        let f = file_of(10, &[&long[..7], &long[7..]]);
        let mut want = vec![0, 1, 2, 3, 4];
        want.extend(b"\n[piezogait: 90 bytes dropped]\n");
        want.extend([95, 96, 97, 98, 99]);
        assert_eq!(f, want);
        // A stream of one byte more than the limit drops exactly one.
        let f = file_of(4, &[&b"abcde"[..]]);
        assert_eq!(f, b"ab\n[piezogait: 1 bytes dropped]\nde".to_vec());
    }

    #[test]
    fn control_characters_are_escaped_but_newlines_and_tabs_kept() {
        assert_eq!(
            escape_controls("\x1b[2Jboom\r\n\tok \u{9b}1m\u{7f}é"),
            "\\x1b[2Jboom\\x0d\n\tok \\x9b1m\\x7fé"
        );
    }

    #[test]
    fn lines_are_kept_short_and_last() {
        let tail = Mutex::new(VecDeque::new());
        let mut l = Lines::default();
        let long = vec![b'x'; LINE_BYTES + 10];
        l.push(b"first\r\nsec", &tail);
        l.push(b"ond\n", &tail);
        l.push(&long, &tail);
        l.push(b"\n", &tail);
        for i in 0..TAIL_LINES {
            l.push(format!("n{i}\n").as_bytes(), &tail);
        }
        l.push(b"no newline", &tail);
        l.end(&tail);
        let t: Vec<String> = tail.lock().unwrap().iter().cloned().collect();
        assert_eq!(t.len(), TAIL_LINES);
        assert_eq!(t[0], "n1");
        assert_eq!(t[TAIL_LINES - 1], "no newline");
        let tail = Mutex::new(VecDeque::new());
        let mut l = Lines::default();
        l.push(b"first\r\nsec", &tail);
        l.push(b"ond\n", &tail);
        l.push(&long, &tail);
        l.end(&tail);
        let t: Vec<String> = tail.lock().unwrap().iter().cloned().collect();
        assert_eq!(t[..2], ["first", "second"]);
        assert!(
            t[2].ends_with("x [... 10 more bytes on this line]"),
            "{}",
            t[2]
        );
        assert_eq!(
            t[2].len(),
            LINE_BYTES + " [... 10 more bytes on this line]".len()
        );
    }
}
