//! The external evaluator (`evaluator command "CMD"`, docs/evaluator-protocol.md): one child
//! process per study, repeat and batch position (`optimizer { batch = q }` runs q), spoken to
//! in JSON lines.
//!
//! flik writes `{"trial": 7, "params": {...}, "context": {...}}` to the child's stdin and reads
//! exactly one line back: `{"metrics": {...}}` or `{"error": "..."}`. The child runs through
//! `sh -c CMD` in the spec file's folder, in its own process group so a timeout kills the
//! whole pipeline. A crash, a timeout or a malformed reply fails that trial and drops the
//! process; the next trial starts a fresh one (a malformed reply would otherwise leave the
//! two sides out of step). stderr is kept (last lines) and quoted in crash reports.
//!
//! A reply line may be at most [`MAX_REPLY_BYTES`] (1 MiB) long. A longer one fails that
//! trial ("reply too long") without being held in memory: the reader keeps at most the limit
//! and stops reading as soon as the limit is passed (it does not wait for the line's end),
//! the process is dropped, and the next trial starts a fresh one.

use super::{Evaluator, TrialFailure, TrialInput, TrialOutput, Values};
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The longest reply line accepted, in bytes (without the newline).
pub const MAX_REPLY_BYTES: usize = 1 << 20;
/// Bytes of one stderr line kept (the rest of the line is dropped).
const MAX_STDERR_LINE: usize = 4096;

/// Events queued from the child's stdout reader and stdin writer: a small bound, so output
/// nobody asked for blocks the child instead of filling flik's memory.
const QUEUED_EVENTS: usize = 8;

/// Lines of stderr kept for error messages.
const STDERR_KEPT: usize = 20;
/// Lines of stderr quoted in one failure.
const STDERR_QUOTED: usize = 5;

/// Drives an external command through the JSON-lines protocol.
pub struct CommandEvaluator {
    command: String,
    dir: PathBuf,
    timeout: Duration,
    running: Option<Running>,
}

struct Running {
    child: Child,
    /// Requests for the writer thread, which owns the child's stdin (so a child that stops
    /// reading blocks that thread, never the trial's timeout). `None` once closed: the
    /// writer then drops stdin, which asks a well-behaved evaluator to finish.
    requests: Option<Sender<Vec<u8>>>,
    events: Receiver<Event>,
    stderr_tail: Arc<Mutex<VecDeque<String>>>,
    stderr_reader: JoinHandle<()>,
}

impl CommandEvaluator {
    /// Nothing is started until the first trial.
    pub fn new(command: &str, dir: &Path, timeout_seconds: f64) -> Self {
        let seconds = if timeout_seconds.is_finite() && timeout_seconds > 0.0 {
            timeout_seconds
        } else {
            30.0
        };
        Self {
            command: command.to_string(),
            dir: dir.to_path_buf(),
            timeout: Duration::from_secs_f64(seconds),
            running: None,
        }
    }

    fn start(&self) -> Result<Running, TrialFailure> {
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(&self.command)
            .current_dir(&self.dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()
            .map_err(|e| {
                TrialFailure::Crashed(format!(
                    "could not start `{}` in {}: {e}",
                    self.command,
                    self.dir.display()
                ))
            })?;
        register(&child);
        let (Some(stdin), Some(stdout), Some(stderr)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            let _ = child.kill();
            let _ = child.wait();
            unregister(&child);
            return Err(TrialFailure::Io("the child's pipes were not opened".into()));
        };
        let (sender, events) = mpsc::sync_channel(QUEUED_EVENTS);
        let to_reader = sender.clone();
        std::thread::spawn(move || {
            let mut stdout = BufReader::new(stdout);
            loop {
                let line = read_line_bounded(&mut stdout, MAX_REPLY_BYTES, Rest::Leave);
                let stop = !matches!(line, Ok(Some(Line::Complete(_))));
                let Some(line) = line.transpose() else { break };
                if to_reader.send(Event::Line(line)).is_err() || stop {
                    break;
                }
            }
            let _ = to_reader.send(Event::StdoutClosed);
        });
        let (requests, to_write) = mpsc::channel::<Vec<u8>>();
        std::thread::spawn(move || write_requests(stdin, &to_write, &sender));
        let stderr_tail = Arc::new(Mutex::new(VecDeque::new()));
        let tail = Arc::clone(&stderr_tail);
        let stderr_reader = std::thread::spawn(move || {
            let mut stderr = BufReader::new(stderr);
            while let Ok(Some(Line::Complete(line) | Line::TooLong(line))) =
                read_line_bounded(&mut stderr, MAX_STDERR_LINE, Rest::Discard)
            {
                if let Ok(mut tail) = tail.lock() {
                    if tail.len() == STDERR_KEPT {
                        tail.pop_front();
                    }
                    tail.push_back(line);
                }
            }
        });
        Ok(Running {
            child,
            requests: Some(requests),
            events,
            stderr_tail,
            stderr_reader,
        })
    }

    /// Ends the process (if any) and describes how it ended.
    fn stop(&mut self) -> String {
        let Some(mut running) = self.running.take() else {
            return String::new();
        };
        kill_group(&mut running.child);
        let status = running
            .child
            .wait()
            .map(|s| s.to_string())
            .unwrap_or_else(|e| format!("unknown exit status ({e})"));
        unregister(&running.child);
        running.describe(status)
    }

    /// The child exited by itself: wait for it and describe it.
    fn reap(&mut self) -> String {
        let Some(mut running) = self.running.take() else {
            return String::new();
        };
        let deadline = Instant::now() + Duration::from_secs(2);
        let status = loop {
            match running.child.try_wait() {
                Ok(Some(status)) => break status.to_string(),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                Ok(None) => {
                    // stdout closed but the process lives on: it will not answer again.
                    kill_group(&mut running.child);
                    let _ = running.child.wait();
                    break "closed its stdout".to_string();
                }
                Err(e) => break format!("unknown exit status ({e})"),
            }
        };
        unregister(&running.child);
        running.describe(status)
    }
}

impl Running {
    fn describe(self, status: String) -> String {
        // Give the stderr reader a moment to drain what the child wrote last.
        let deadline = Instant::now() + Duration::from_millis(500);
        while !self.stderr_reader.is_finished() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        let tail: Vec<String> = self
            .stderr_tail
            .lock()
            .map(|t| t.iter().cloned().collect())
            .unwrap_or_default();
        let quoted = &tail[tail.len().saturating_sub(STDERR_QUOTED)..];
        if quoted.is_empty() {
            status
        } else {
            format!("{status}; stderr: {}", quoted.join(" | "))
        }
    }
}

/// The process groups of every evaluator running now, so a hard stop (a second Ctrl-C or
/// SIGTERM, which exits without running destructors) can end them rather than leave them
/// running after flik.
static LIVE_GROUPS: Mutex<std::collections::BTreeSet<u32>> =
    Mutex::new(std::collections::BTreeSet::new());

fn register(child: &Child) {
    if let Ok(mut live) = LIVE_GROUPS.lock() {
        live.insert(child.id());
    }
}

fn unregister(child: &Child) {
    if let Ok(mut live) = LIVE_GROUPS.lock() {
        live.remove(&child.id());
    }
}

/// Kills the process group of every evaluator still running (the interrupt handler's hard
/// stop calls this just before exiting).
pub fn kill_live_evaluators() {
    let groups: Vec<u32> = match LIVE_GROUPS.lock() {
        Ok(live) => live.iter().copied().collect(),
        Err(_) => return,
    };
    for group in groups {
        kill_process_group(group);
    }
}

/// `kill -KILL -- -GROUP`: every process of the group.
fn kill_process_group(group: u32) {
    let _ = Command::new("kill")
        .arg("-KILL")
        .arg("--")
        .arg(format!("-{group}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
}

/// Kills the child's whole process group (`sh -c` may have forked the real evaluator).
fn kill_group(child: &mut Child) {
    kill_process_group(child.id());
    let _ = child.kill();
}

impl Drop for CommandEvaluator {
    fn drop(&mut self) {
        if let Some(running) = self.running.as_mut() {
            // Closing stdin asks a well-behaved evaluator to finish; then make sure.
            drop(running.requests.take());
            let deadline = Instant::now() + Duration::from_millis(200);
            while Instant::now() < deadline {
                if let Ok(Some(_)) = running.child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        self.stop();
    }
}

impl Evaluator for CommandEvaluator {
    fn evaluate(&mut self, input: &TrialInput) -> Result<TrialOutput, TrialFailure> {
        // Anything printed since the last reply was not asked for; it must not be taken as
        // this trial's answer. A stream that has ended meanwhile (closed, or a line over the
        // limit) leaves the process unusable: it is replaced before the request.
        let stale_ok = self.running.as_mut().is_none_or(Running::drain_unasked);
        if !stale_ok {
            self.stop();
        }
        if self.running.is_none() {
            self.running = Some(self.start()?);
        }
        let request = serde_json::json!({
            "trial": input.trial,
            "params": input.params,
            "context": input.context,
        });
        let line = format!("{request}\n");
        let sent = self.running.as_ref().is_some_and(|running| {
            running
                .requests
                .as_ref()
                .is_some_and(|requests| requests.send(line.into_bytes()).is_ok())
        });
        if !sent {
            let how = self.reap();
            return Err(TrialFailure::Crashed(how));
        }
        let outcome = match self.running.as_mut() {
            Some(running) => running.await_reply(input.trial as u64, self.timeout),
            None => Awaited::Crashed,
        };
        match outcome {
            Awaited::Answer(reply) => {
                let parsed = parse_reply(&reply);
                if matches!(parsed, Err(TrialFailure::Malformed(_))) {
                    self.stop();
                }
                parsed
            }
            Awaited::Fail(failure) => {
                self.stop();
                Err(failure)
            }
            Awaited::Crashed => {
                let how = self.reap();
                Err(TrialFailure::Crashed(how))
            }
        }
    }
}

/// What the child's stdout reader and stdin writer report, in one queue.
enum Event {
    Line(std::io::Result<Line>),
    StdoutClosed,
    /// A request line was written (and flushed) to the child's stdin, or could not be.
    Written(std::io::Result<()>),
}

/// How waiting for a trial's reply ended.
enum Awaited {
    /// The reply line (to be parsed).
    Answer(String),
    /// The trial fails and the process is dropped.
    Fail(TrialFailure),
    /// The process ended (or will not answer): reap it and report how it ended.
    Crashed,
}

/// Lines held while a request is still being written: lines that come before the request is
/// written cannot be its answer unless the child read it first, which the writer's report
/// settles; a child that floods without reading keeps no more than this.
const HELD_LINES: usize = 8;

impl Running {
    /// Drops the output queued since the last reply; false when the stream has ended.
    fn drain_unasked(&mut self) -> bool {
        while let Ok(event) = self.events.try_recv() {
            match event {
                Event::Line(Ok(Line::Complete(_))) | Event::Written(Ok(())) => {}
                Event::Line(_) | Event::StdoutClosed | Event::Written(Err(_)) => return false,
            }
        }
        true
    }

    /// Waits for the answer to request `trial` until `timeout`: the first complete line
    /// after the request is written that does not echo another trial. Lines that arrive
    /// before the writer reports the request written are held and judged once it does (the
    /// child may read, answer and be heard before the writer's report comes in).
    fn await_reply(&mut self, trial: u64, timeout: Duration) -> Awaited {
        let deadline = Instant::now() + timeout;
        let mut held: VecDeque<String> = VecDeque::new();
        let mut unheld = 0usize;
        let mut written = false;
        let mut closed = false;
        let mut other_trials = 0usize;
        loop {
            if written {
                while let Some(line) = held.pop_front() {
                    // A reply naming another trial is a late or repeated one.
                    if echoed_trial(&line).is_some_and(|t| t != trial) {
                        other_trials += 1;
                        continue;
                    }
                    return Awaited::Answer(line);
                }
                if closed {
                    return Awaited::Crashed;
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            let event = match self.events.recv_timeout(left) {
                Ok(event) => event,
                Err(RecvTimeoutError::Timeout) => {
                    return Awaited::Fail(if !written && (unheld > 0 || !held.is_empty()) {
                        TrialFailure::Malformed(
                            "replies arrived before the evaluator read the request (it must \
                             answer each request line once, after reading it)"
                                .into(),
                        )
                    } else if other_trials > 0 {
                        TrialFailure::Malformed(format!(
                            "no reply named trial {trial}; {other_trials} named another (a \
                             reply's \"trial\" must echo the request's)"
                        ))
                    } else {
                        TrialFailure::Timeout {
                            seconds: timeout.as_secs_f64(),
                        }
                    });
                }
                Err(RecvTimeoutError::Disconnected) => return Awaited::Crashed,
            };
            match event {
                Event::Written(Ok(())) => written = true,
                // The child stopped reading and exited (or closed stdin): what it printed
                // before that answered nothing.
                Event::Written(Err(_)) => return Awaited::Crashed,
                // Keep waiting for the writer's report: the child may have answered, then
                // exited.
                Event::StdoutClosed => closed = true,
                Event::Line(Err(e)) => return Awaited::Fail(TrialFailure::Io(e.to_string())),
                Event::Line(Ok(Line::TooLong(_))) => {
                    return Awaited::Fail(TrialFailure::ReplyTooLong {
                        limit: MAX_REPLY_BYTES,
                    })
                }
                Event::Line(Ok(Line::Complete(line))) => {
                    if held.len() < HELD_LINES {
                        held.push_back(line);
                    } else {
                        unheld += 1;
                    }
                }
            }
        }
    }
}

/// The stdin writer: each request written whole and flushed, then reported. It ends (closing
/// stdin) when the requests' sender is dropped or a write fails.
fn write_requests(mut stdin: ChildStdin, requests: &Receiver<Vec<u8>>, report: &SyncSender<Event>) {
    for request in requests {
        let written = stdin.write_all(&request).and_then(|()| stdin.flush());
        let failed = written.is_err();
        if report.send(Event::Written(written)).is_err() || failed {
            break;
        }
    }
}

/// The `trial` a reply echoes, if it names one (docs/evaluator-protocol.md: optional).
fn echoed_trial(reply: &str) -> Option<u64> {
    #[derive(serde::Deserialize)]
    struct Echo {
        trial: Option<u64>,
    }
    serde_json::from_str::<Echo>(reply).ok()?.trial
}

/// One line read by [`read_line_bounded`].
#[derive(Debug, Clone, PartialEq)]
enum Line {
    Complete(String),
    /// Longer than the limit: its first `limit` bytes (lossy UTF-8); the rest was discarded.
    TooLong(String),
}

/// What [`read_line_bounded`] does with the rest of a line longer than its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rest {
    /// Read it to the newline and drop it, so the next read starts at the next line (stderr).
    Discard,
    /// Stop reading at once: the line is already known to be too long, and the stream is
    /// abandoned (a reply: its process is dropped, so no trial waits for the line's end).
    Leave,
}

/// Reads one line (without its newline) holding at most `limit` bytes of it in memory; the
/// rest of a longer line is read and discarded, or left unread ([`Rest`]). `None` at the end
/// of the stream.
fn read_line_bounded(
    reader: &mut impl BufRead,
    limit: usize,
    rest: Rest,
) -> std::io::Result<Option<Line>> {
    let mut kept = Vec::new();
    let mut too_long = false;
    let mut any = false;
    loop {
        let buffer = match reader.fill_buf() {
            Ok(buffer) => buffer,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buffer.is_empty() {
            break;
        }
        any = true;
        let (chunk, used, done) = match buffer.iter().position(|b| *b == b'\n') {
            Some(i) => (&buffer[..i], i + 1, true),
            None => (buffer, buffer.len(), false),
        };
        let room = limit.saturating_sub(kept.len());
        if chunk.len() > room {
            too_long = true;
        }
        kept.extend_from_slice(&chunk[..chunk.len().min(room)]);
        reader.consume(used);
        if done || (too_long && rest == Rest::Leave) {
            break;
        }
    }
    if !any {
        return Ok(None);
    }
    if kept.last() == Some(&b'\r') && !too_long {
        kept.pop();
    }
    let text = String::from_utf8_lossy(&kept).into_owned();
    Ok(Some(if too_long {
        Line::TooLong(text)
    } else {
        Line::Complete(text)
    }))
}

/// Reads one reply line. Python's `json.dumps` writes `NaN`/`Infinity`, which JSON lacks;
/// they are recognised so the failure names the metric instead of calling the line garbage.
pub fn parse_reply(line: &str) -> Result<TrialOutput, TrialFailure> {
    let value: serde_json::Value = match serde_json::from_str(line) {
        Ok(v) => v,
        Err(first) => serde_json::from_str(&non_finite_to_null(line))
            .map_err(|_| TrialFailure::Malformed(format!("{} ({first})", shorten(line))))?,
    };
    let Some(object) = value.as_object() else {
        return Err(TrialFailure::Malformed(shorten(line)));
    };
    // `"error": null` is no error (a serialiser's empty field).
    if let Some(error) = object.get("error").filter(|e| !e.is_null()) {
        let message = match error {
            serde_json::Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        return Err(TrialFailure::Reported(message));
    }
    let Some(metrics) = object.get("metrics").and_then(|m| m.as_object()) else {
        return Err(TrialFailure::Malformed(format!(
            "{} (expected {{\"metrics\": {{...}}}} or {{\"error\": \"...\"}})",
            shorten(line)
        )));
    };
    let mut values = Values::new();
    for (name, value) in metrics {
        match value {
            serde_json::Value::Number(n) => match n.as_f64() {
                Some(v) if v.is_finite() => {
                    values.insert(name.clone(), v);
                }
                _ => {
                    return Err(TrialFailure::NonFinite {
                        metric: name.clone(),
                    })
                }
            },
            serde_json::Value::Null => {
                return Err(TrialFailure::NonFinite {
                    metric: name.clone(),
                })
            }
            _ => {
                return Err(TrialFailure::Malformed(format!(
                    "metric '{name}' is not a number: {value}"
                )))
            }
        }
    }
    Ok(TrialOutput { metrics: values })
}

fn shorten(line: &str) -> String {
    const MAX: usize = 120;
    if line.chars().count() <= MAX {
        line.to_string()
    } else {
        let cut: String = line.chars().take(MAX).collect();
        format!("{cut}…")
    }
}

/// Replaces the bare tokens NaN, Infinity and -Infinity outside strings by `null`.
fn non_finite_to_null(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = line;
    while let Some(c) = rest.chars().next() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_string = true;
        }
        let token = ["-Infinity", "Infinity", "NaN"]
            .into_iter()
            .find(|t| rest.starts_with(t));
        if let Some(token) = token {
            out.push_str("null");
            rest = &rest[token.len()..];
        } else {
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_cut_at_the_limit_and_the_rest_discarded() {
        let text = format!("{}\nshort\nlast", "x".repeat(100));
        let mut reader = std::io::BufReader::with_capacity(8, text.as_bytes());
        let discard = Rest::Discard;
        let first = read_line_bounded(&mut reader, 10, discard).unwrap();
        assert_eq!(first, Some(Line::TooLong("x".repeat(10))));
        let second = read_line_bounded(&mut reader, 10, discard).unwrap();
        assert_eq!(second, Some(Line::Complete("short".into())));
        let third = read_line_bounded(&mut reader, 10, discard).unwrap();
        assert_eq!(third, Some(Line::Complete("last".into())));
        assert_eq!(read_line_bounded(&mut reader, 10, discard).unwrap(), None);
        let exact = "y".repeat(10);
        let mut reader = std::io::BufReader::new(exact.as_bytes());
        assert_eq!(
            read_line_bounded(&mut reader, 10, Rest::Leave).unwrap(),
            Some(Line::Complete(exact))
        );
    }

    /// Yields its bytes in pieces of `piece`, then fails the test if read again: a reader
    /// that must stop once a line is known to be too long never reaches the end.
    struct Stalling {
        bytes: Vec<u8>,
        at: usize,
        piece: usize,
    }

    impl std::io::Read for Stalling {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            assert!(self.at < self.bytes.len(), "read past the limit");
            let n = self.piece.min(buf.len()).min(self.bytes.len() - self.at);
            buf[..n].copy_from_slice(&self.bytes[self.at..self.at + n]);
            self.at += n;
            Ok(n)
        }
    }

    #[test]
    fn a_reply_is_known_too_long_without_waiting_for_its_end() {
        // 30 bytes without a newline, then (were it read on) a stall; the limit is 10.
        let stalling = Stalling {
            bytes: vec![b'x'; 30],
            at: 0,
            piece: 4,
        };
        let mut reader = std::io::BufReader::with_capacity(4, stalling);
        let line = read_line_bounded(&mut reader, 10, Rest::Leave).unwrap();
        assert_eq!(line, Some(Line::TooLong("x".repeat(10))));
        assert_eq!(
            reader.get_ref().at,
            12,
            "read on past the first piece over the limit"
        );
    }

    #[test]
    fn replies() {
        let ok = parse_reply(r#"{"metrics": {"y": 1.5}}"#).unwrap();
        assert_eq!(ok.metrics["y"], 1.5);
        assert_eq!(
            parse_reply(r#"{"metrics": {"y": NaN}}"#),
            Err(TrialFailure::NonFinite { metric: "y".into() })
        );
        assert_eq!(
            parse_reply(r#"{"error": "motor stalled"}"#),
            Err(TrialFailure::Reported("motor stalled".into()))
        );
        let null_error = parse_reply(r#"{"metrics": {"y": 0.5}, "error": null}"#).unwrap();
        assert_eq!(null_error.metrics["y"], 0.5);
        assert!(matches!(
            parse_reply("hello"),
            Err(TrialFailure::Malformed(_))
        ));
        assert!(matches!(
            parse_reply(r#"{"metrics": {"y": "fast"}}"#),
            Err(TrialFailure::Malformed(_))
        ));
        assert_eq!(
            non_finite_to_null(r#"{"a":"NaN","b":-Infinity}"#),
            r#"{"a":"NaN","b":null}"#
        );
    }
}
