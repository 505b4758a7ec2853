//! A child's stderr: a thread copies the pipe into `<role>.stderr` while keeping the last
//! lines in memory (so the cause of a failure reaches the launcher even when the output
//! directory's disk is full). The copy ends at the end of the pipe, or, once the child has
//! been reaped and its process group stopped, when the pipe stays idle: a process that left
//! the group may hold the pipe's write end for ever (issue 25, defect 8).

use std::collections::VecDeque;
use std::io::{Read, Write};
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
    pub(super) fn start(pipe: std::process::ChildStderr, path: PathBuf) -> Self {
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
        let write_error = Arc::new(Mutex::new(None));
        let stop = Arc::new(AtomicBool::new(false));
        let (t, w, s, p) = (
            tail.clone(),
            write_error.clone(),
            stop.clone(),
            path.clone(),
        );
        let thread = std::thread::spawn(move || copy(pipe, &p, &t, &w, &s));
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

    pub(super) fn tail(&self) -> String {
        let lines = self.tail.lock().map(|t| t.clone()).unwrap_or_default();
        let mut text = Vec::from(lines).join("\n");
        if let Some(e) = self.write_error.lock().ok().and_then(|e| e.clone()) {
            text.push_str(&format!(
                "\n(writing {}: {e}; the lines above came through the pipe)",
                self.path.display()
            ));
        }
        text
    }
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

/// Copies `pipe` into the file at `path` (best effort: the first failure is remembered) and
/// its last [`TAIL_LINES`] lines into `tail`, until the pipe ends or, once `stop` is set, is
/// idle.
fn copy(
    mut pipe: std::process::ChildStderr,
    path: &Path,
    tail: &Mutex<VecDeque<String>>,
    write_error: &Mutex<Option<String>>,
    stop: &AtomicBool,
) {
    let mut file = std::fs::File::create(path).map_err(|e| e.to_string());
    let fd = pipe.as_raw_fd();
    let mut buf = vec![0u8; 64 * 1024];
    let mut line = Vec::new();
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
        if let Ok(f) = file.as_mut()
            && let Err(e) = f.write_all(chunk)
        {
            file = Err(e.to_string());
        }
        if let Err(e) = &file
            && let Ok(mut w) = write_error.lock()
        {
            w.get_or_insert_with(|| e.clone());
        }
        for piece in chunk.split_inclusive(|b| *b == b'\n') {
            line.extend_from_slice(piece);
            if line.ends_with(b"\n") {
                push_line(tail, &line);
                line.clear();
            }
        }
    }
    if !line.is_empty() {
        push_line(tail, &line);
    }
}

fn push_line(tail: &Mutex<VecDeque<String>>, line: &[u8]) {
    let text = String::from_utf8_lossy(&line[..line.len().min(LINE_BYTES)]);
    if let Ok(mut t) = tail.lock() {
        if t.len() == TAIL_LINES {
            t.pop_front();
        }
        t.push_back(text.trim_end_matches('\n').to_owned());
    }
}
