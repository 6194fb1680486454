//! The binary's log: tracing-subscriber's text or JSON lines on stderr, with the request log's
//! lines (target `swivel::api::access`, one a request) written by hand, byte for byte what
//! tracing-subscriber's own formatters write for them (the tests below hold the two equal).
//!
//! The default formatters visit each field through `fmt::Debug` and paint each name with an
//! empty style; for a request line that was most of what logging it cost. Every other event,
//! and a request line that is not plain (a span around it, colour on a terminal, a message
//! with a control character, a field of a kind not written here), goes to the default
//! formatter.

use std::cell::RefCell;
use std::fmt::{self, Write as _};
use std::io::IsTerminal;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde_json::ser::{CompactFormatter, Formatter as _};
use tracing::field::{Field, Visit};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::EnvFilter;
use tracing_subscriber::fmt::FmtContext;
use tracing_subscriber::fmt::format::{self, FormatEvent, FormatFields, JsonFields, Writer};
use tracing_subscriber::registry::LookupSpan;

use crate::config::LogFormat;

/// The target whose events are written by hand: the request log's.
const REQUEST_LOG: &str = "swivel::api::access";

/// Install the process's subscriber: `RUST_LOG`'s filter (default `info`), lines in `format`
/// on stderr, in colour only on a terminal. Each line carries its own fields (the request line
/// has its request id), so no span is repeated on the JSON lines.
pub fn init(log_format: LogFormat) {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr);
    match log_format {
        LogFormat::Text => builder
            .event_format(RequestLines::text(text_format()))
            .init(),
        LogFormat::Json => builder
            .fmt_fields(JsonFields::new())
            .event_format(RequestLines::json(json_format()))
            .init(),
    }
}

/// The text format: tracing-subscriber's default.
pub fn text_format() -> format::Format {
    format::format()
}

/// The JSON format: the fields flat on the line, no span.
pub fn json_format() -> format::Format<format::Json> {
    format::format()
        .json()
        .flatten_event(true)
        .with_current_span(false)
        .with_span_list(false)
}

/// An event format that writes the request log's lines itself and hands every other event to
/// `inner`, which must be [`text_format`] (text) or [`json_format`] (JSON): the lines written here are
/// theirs.
#[derive(Debug)]
pub struct RequestLines<F> {
    inner: F,
    json: bool,
}

impl<F> RequestLines<F> {
    /// Request lines as [`text_format`] writes them; `inner` formats the rest.
    pub fn text(inner: F) -> Self {
        RequestLines { inner, json: false }
    }

    /// Request lines as [`json_format`] writes them; `inner` formats the rest.
    pub fn json(inner: F) -> Self {
        RequestLines { inner, json: true }
    }

    /// Write `event` at `now` (since the epoch) into `line`: false, with `line` in any state,
    /// if it is not plain enough to be written here.
    fn write_line(&self, event: &Event<'_>, now: Duration, line: &mut Vec<u8>) -> bool {
        let meta = event.metadata();
        let Some(time) = timestamp(now) else {
            return false;
        };
        let level = *meta.level();
        if self.json {
            line.extend_from_slice(b"{\"timestamp\":\"");
            line.extend_from_slice(&time);
            line.extend_from_slice(b"\",\"level\":\"");
            line.extend_from_slice(level.as_str().as_bytes());
            line.push(b'"');
        } else {
            line.extend_from_slice(&time);
            line.push(b' ');
            line.extend_from_slice(padded(level).as_bytes());
            line.push(b' ');
            line.extend_from_slice(meta.target().as_bytes());
            line.extend_from_slice(b": ");
        }
        let mut fields = Fields {
            out: line,
            json: self.json,
            first: true,
            plain: true,
        };
        event.record(&mut fields);
        if !fields.plain {
            return false;
        }
        if self.json {
            // The target is a module path: nothing in it to escape.
            line.extend_from_slice(b",\"target\":\"");
            line.extend_from_slice(meta.target().as_bytes());
            line.extend_from_slice(b"\"}");
        }
        line.push(b'\n');
        true
    }
}

thread_local! {
    /// The line being written, kept per thread so that it is allocated once.
    static LINE: RefCell<Vec<u8>> = RefCell::new(Vec::with_capacity(256));
}

impl<S, N, F> FormatEvent<S, N> for RequestLines<F>
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
    F: FormatEvent<S, N>,
{
    fn format_event(
        &self,
        ctx: &FmtContext<'_, S, N>,
        mut writer: Writer<'_>,
        event: &Event<'_>,
    ) -> fmt::Result {
        let plain = event.metadata().target() == REQUEST_LOG
            && !writer.has_ansi_escapes()
            && ctx.event_scope().is_none();
        if plain {
            let now = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .unwrap_or(Duration::MAX);
            // Busy only if formatting a field logged an event itself: the default takes it.
            let written = LINE.with(|line| {
                let mut line = line.try_borrow_mut().ok()?;
                line.clear();
                if !self.write_line(event, now, &mut line) {
                    return None;
                }
                // Only whole `str`s went into the line.
                Some(writer.write_str(std::str::from_utf8(&line).ok()?))
            });
            if let Some(result) = written {
                return result;
            }
        }
        self.inner.format_event(ctx, writer, event)
    }
}

/// A level as the text format writes it: right-aligned in five columns.
fn padded(level: Level) -> &'static str {
    match level.as_str() {
        "INFO" => " INFO",
        "WARN" => " WARN",
        other => other,
    }
}

/// The time `since_epoch` as tracing-subscriber's `SystemTime` writes it,
/// `2026-12-18T16:27:56.976875Z` (UTC, microseconds); None outside the years 1970-9999, which
/// it writes otherwise.
fn timestamp(since_epoch: Duration) -> Option<[u8; 27]> {
    let secs = since_epoch.as_secs();
    // 10000-01-01T00:00:00Z.
    if secs >= 253_402_300_800 {
        return None;
    }
    let (year, month, day) = civil(secs / 86_400);
    let of_day = secs % 86_400;
    let mut out = *b"0000-00-00T00:00:00.000000Z";
    let mut digits = |at: usize, width: usize, mut v: u64| {
        for i in (at..at + width).rev() {
            out[i] = b'0' + (v % 10) as u8;
            v /= 10;
        }
    };
    digits(0, 4, year);
    digits(5, 2, month);
    digits(8, 2, day);
    digits(11, 2, of_day / 3600);
    digits(14, 2, of_day / 60 % 60);
    digits(17, 2, of_day % 60);
    digits(20, 6, u64::from(since_epoch.subsec_micros()));
    Some(out)
}

/// Year, month and day of a day counted from 1970-01-01 in the proleptic Gregorian calendar
/// (H. Hinnant's `civil_from_days`, for days on or after the epoch).
fn civil(days: u64) -> (u64, u64, u64) {
    let z = days + 719_468;
    let era = z / 146_097;
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + u64::from(month <= 2);
    (year, month, day)
}

/// The fields of a request line, written as tracing-subscriber's text visitor
/// (`name=value`, space-separated, the message bare) or its flat JSON visitor (`,"name":value`)
/// writes them. `plain` is cleared by anything written otherwise there.
struct Fields<'a> {
    out: &'a mut Vec<u8>,
    json: bool,
    first: bool,
    plain: bool,
}

/// `fmt::Write` into a byte buffer.
struct Bytes<'a>(&'a mut Vec<u8>);

impl fmt::Write for Bytes<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.0.extend_from_slice(s.as_bytes());
        Ok(())
    }
}

/// Whether a string goes into a JSON string as it is (serde_json escapes `"`, `\` and the
/// control characters below 0x20, nothing else).
fn json_verbatim(s: &[u8]) -> bool {
    s.iter().all(|&b| b >= 0x20 && b != b'"' && b != b'\\')
}

/// Whether `str`'s `Debug` writes a string as it is between its quotes: printable ASCII but
/// `"` and `\`.
fn debug_verbatim(s: &[u8]) -> bool {
    s.iter()
        .all(|&b| (0x20..0x7f).contains(&b) && b != b'"' && b != b'\\')
}

impl Fields<'_> {
    /// The separator and the name before a value.
    fn name(&mut self, field: &Field) {
        let name = field.name();
        // Raw identifiers (`r#type`) and `log.` fields are written differently by each format.
        if !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') {
            self.plain = false;
        }
        if self.json {
            self.out.extend_from_slice(b",\"");
            self.out.extend_from_slice(name.as_bytes());
            self.out.extend_from_slice(b"\":");
        } else {
            if !self.first {
                self.out.push(b' ');
            }
            if name != "message" {
                self.out.extend_from_slice(name.as_bytes());
                self.out.push(b'=');
            }
        }
        self.first = false;
    }

    /// A string value in JSON.
    fn json_str(&mut self, s: &str) {
        if json_verbatim(s.as_bytes()) {
            self.out.push(b'"');
            self.out.extend_from_slice(s.as_bytes());
            self.out.push(b'"');
        } else if serde_json::to_writer(&mut *self.out, s).is_err() {
            self.plain = false;
        }
    }

    /// `value`'s Debug as a JSON string, as tracing-serde writes it.
    fn json_debug(&mut self, value: &dyn fmt::Debug) {
        let start = self.out.len();
        self.out.push(b'"');
        if write!(Bytes(self.out), "{value:?}").is_err() {
            self.plain = false;
            return;
        }
        if json_verbatim(&self.out[start + 1..]) {
            self.out.push(b'"');
        } else {
            let raw = String::from_utf8_lossy(&self.out[start + 1..]).into_owned();
            self.out.truncate(start);
            self.json_str(&raw);
        }
    }

    /// The message of a text line, bare: as the text visitor writes it if it has no control
    /// character or non-ASCII (the visitor escapes some of those).
    fn text_message(&mut self, value: &dyn fmt::Debug) {
        let start = self.out.len();
        if write!(Bytes(self.out), "{value:?}").is_err()
            || !self.out[start..].iter().all(|b| (0x20..0x7f).contains(b))
        {
            self.plain = false;
        }
    }
}

impl Visit for Fields<'_> {
    fn record_str(&mut self, field: &Field, value: &str) {
        self.name(field);
        if self.json {
            self.json_str(value);
        } else if field.name() == "message" {
            self.text_message(&format_args!("{value}"));
        } else if debug_verbatim(value.as_bytes()) {
            self.out.push(b'"');
            self.out.extend_from_slice(value.as_bytes());
            self.out.push(b'"');
        } else if write!(Bytes(self.out), "{value:?}").is_err() {
            self.plain = false;
        }
    }

    fn record_debug(&mut self, field: &Field, value: &dyn fmt::Debug) {
        self.name(field);
        if self.json {
            self.json_debug(value);
        } else if field.name() == "message" {
            self.text_message(value);
        } else if write!(Bytes(self.out), "{value:?}").is_err() {
            self.plain = false;
        }
    }

    fn record_u64(&mut self, field: &Field, value: u64) {
        self.name(field);
        let _ = write!(Bytes(self.out), "{value}");
    }

    fn record_i64(&mut self, field: &Field, value: i64) {
        self.name(field);
        let _ = write!(Bytes(self.out), "{value}");
    }

    fn record_bool(&mut self, field: &Field, value: bool) {
        self.name(field);
        self.out
            .extend_from_slice(if value { b"true" } else { b"false" });
    }

    fn record_f64(&mut self, field: &Field, value: f64) {
        self.name(field);
        if !self.json {
            let _ = write!(Bytes(self.out), "{value:?}");
        } else if value.is_finite() {
            let _ = CompactFormatter.write_f64(&mut *self.out, value);
        } else {
            // serde_json writes a float that is not finite as null.
            self.out.extend_from_slice(b"null");
        }
    }

    fn record_error(&mut self, _field: &Field, _value: &(dyn std::error::Error + 'static)) {
        self.plain = false;
    }

    fn record_i128(&mut self, _field: &Field, _value: i128) {
        self.plain = false;
    }

    fn record_u128(&mut self, _field: &Field, _value: u128) {
        self.plain = false;
    }

    fn record_bytes(&mut self, _field: &Field, _value: &[u8]) {
        self.plain = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io;
    use std::sync::{Arc, Mutex};
    use tracing_subscriber::fmt::time::FormatTime;

    #[test]
    fn timestamps_are_the_calendars() {
        // Python's datetime.fromtimestamp(s, timezone.utc).
        for (secs, micros, want) in [
            (0, 0, "1970-01-01T00:00:00.000000Z"),
            (951_782_400, 7, "2000-02-29T00:00:00.000007Z"),
            (951_868_799, 999_999, "2000-02-29T23:59:59.999999Z"),
            (1_709_251_199, 120_000, "2024-02-29T23:59:59.120000Z"),
            (1_735_689_599, 1, "2024-12-31T23:59:59.000001Z"),
            (4_107_542_399, 0, "2100-02-28T23:59:59.000000Z"),
            (4_107_542_400, 0, "2100-03-01T00:00:00.000000Z"),
            (253_402_300_799, 5, "9999-12-31T23:59:59.000005Z"),
        ] {
            let t = timestamp(Duration::new(secs, micros * 1000 + 999)).unwrap();
            assert_eq!(std::str::from_utf8(&t).unwrap(), want, "{secs}");
        }
        assert_eq!(timestamp(Duration::from_secs(253_402_300_800)), None);
    }

    #[test]
    fn a_timestamp_lies_between_tracing_subscribers_own_before_and_after() {
        let theirs = || {
            let mut s = String::new();
            tracing_subscriber::fmt::time::SystemTime
                .format_time(&mut Writer::new(&mut s))
                .unwrap();
            s
        };
        for _ in 0..100 {
            let before = theirs();
            let now = SystemTime::now().duration_since(UNIX_EPOCH).unwrap();
            let ours = String::from_utf8(timestamp(now).unwrap().to_vec()).unwrap();
            let after = theirs();
            // Same width and layout, so the order of the strings is the order of the times.
            assert_eq!(ours.len(), before.len());
            assert!(before <= ours && ours <= after, "{before} {ours} {after}");
        }
    }

    /// What a subscriber wrote, shared with its writer.
    #[derive(Clone, Default)]
    struct Capture(Arc<Mutex<Vec<u8>>>);

    impl io::Write for Capture {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl Capture {
        fn text(&self) -> String {
            String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
        }
    }

    /// The inner format of the side under test: marks every event handed to it, so that a
    /// line equal to the default's was written by hand.
    struct Handed;

    impl<S, N> FormatEvent<S, N> for Handed
    where
        S: Subscriber + for<'a> LookupSpan<'a>,
        N: for<'a> FormatFields<'a> + 'static,
    {
        fn format_event(
            &self,
            _: &FmtContext<'_, S, N>,
            mut writer: Writer<'_>,
            event: &Event<'_>,
        ) -> fmt::Result {
            writeln!(writer, "handed on: {}", event.metadata().target())
        }
    }

    /// Every shape of line `api::access` logs, with awkward values.
    fn request_lines() {
        let uris = [
            "/v1/ik".parse::<axum::http::Uri>().unwrap(),
            "/v1/ik?x=1&y=%22%5C".parse().unwrap(),
            "http://example.com:8080/a/b?c".parse().unwrap(),
        ];
        let ids = [
            "5cad3655-917b-4f6b-9003-e849370cc31a",
            "a\"b\\c",
            "tab\there\nnewline",
            "\u{1b}[31mred",
            "é ü ∆ \u{7f} \u{85}",
            "",
        ];
        let latencies = [
            0.0,
            0.067,
            0.12,
            12.5,
            1234.567,
            1e-7,
            3e17,
            f64::NAN,
            f64::INFINITY,
        ];
        for (i, id) in ids.iter().enumerate() {
            for (j, latency_ms) in latencies.iter().copied().enumerate() {
                let uri = &uris[(i + j) % uris.len()];
                let method = ["GET", "POST", "other"][j % 3];
                let status: u16 = [200, 404, 422][i % 3];
                tracing::info!(target: "swivel::api::access", method, %uri, status, latency_ms,
                    request_id = *id, "request");
                tracing::debug!(target: "swivel::api::access", method, %uri, status, latency_ms,
                    request_id = *id, "request");
                tracing::info!(target: "swivel::api::access", method, %uri, status, latency_ms,
                    request_id = *id, aborted = true,
                    "response aborted before its last byte: the client left or stopped reading");
                let problem = ["urn:swivel:problem:overloaded", "", "q\"uote"][i % 3];
                tracing::warn!(target: "swivel::api::access", method, %uri, status = 503_u16,
                    latency_ms, request_id = *id, problem, "request");
                // Display, so written raw in text: no line break, which would split the line.
                let detail = format!("panic: index {i} out of range: \"q\" \\ é \t");
                tracing::error!(target: "swivel::api::access", method, %uri, status = 500_u16,
                    latency_ms, request_id = *id, problem, %detail, "internal error");
            }
        }
    }

    /// The lines `emit` logs through the default format and through `RequestLines` around
    /// [`Handed`], each without its timestamp (the times differ), and how many there are.
    fn both(json: bool, emit: fn()) -> (String, String, usize) {
        let (theirs, ours) = (Capture::default(), Capture::default());
        let builder = |c: &Capture| {
            let c = c.clone();
            tracing_subscriber::fmt()
                .with_max_level(Level::TRACE)
                .with_ansi(false)
                .with_writer(move || c.clone())
        };
        if json {
            tracing::subscriber::with_default(
                builder(&theirs)
                    .fmt_fields(JsonFields::new())
                    .event_format(json_format())
                    .finish(),
                emit,
            );
            tracing::subscriber::with_default(
                builder(&ours)
                    .fmt_fields(JsonFields::new())
                    .event_format(RequestLines::json(Handed))
                    .finish(),
                emit,
            );
        } else {
            tracing::subscriber::with_default(
                builder(&theirs).event_format(text_format()).finish(),
                emit,
            );
            tracing::subscriber::with_default(
                builder(&ours)
                    .event_format(RequestLines::text(Handed))
                    .finish(),
                emit,
            );
        }
        // The timestamp: the first 27 bytes of a text line, the 27 after `{"timestamp":"` of
        // a JSON one.
        let at = if json { 14 } else { 0 };
        let untimed = |all: String| {
            all.lines()
                .map(|l| {
                    if l.starts_with("handed on") {
                        return format!("{l}\n");
                    }
                    let time = &l[at..at + 27];
                    assert!(
                        time.starts_with("20")
                            && time.ends_with('Z')
                            && time.as_bytes()[10] == b'T',
                        "{l}"
                    );
                    format!("{}{}\n", &l[..at], &l[at + 27..])
                })
                .collect::<String>()
        };
        let n = theirs.text().lines().count();
        (untimed(theirs.text()), untimed(ours.text()), n)
    }

    #[test]
    fn request_lines_are_the_default_formats_own_byte_for_byte() {
        for json in [false, true] {
            let (theirs, ours, n) = both(json, request_lines);
            // 6 ids x 9 latencies x 5 lines each.
            assert_eq!(n, 270, "{theirs}");
            for (t, o) in theirs.lines().zip(ours.lines()) {
                assert_eq!(o, t, "json: {json}");
            }
            assert_eq!(ours, theirs, "json: {json}");
        }
    }

    #[test]
    fn other_events_and_unusual_request_lines_go_to_the_default_format() {
        fn others() {
            tracing::info!(target: "swivel::api::server", grace_s = 30.0, "stopped accepting");
            tracing::info!(target: "swivel::api::access", "a bell \u{7} in the message");
            tracing::info!(target: "swivel::api::access", big = 1u128 << 100, "request");
            let span = tracing::info_span!("outer", id = 3);
            let _in = span.enter();
            tracing::info!(target: "swivel::api::access", status = 200, "request");
        }
        // Which lines are handed on: another target, a u128, a span; and the bell only in
        // text (JSON escapes it as serde_json does, and is written here).
        for (json, handed) in [
            (false, [true, true, true, true]),
            (true, [true, false, true, true]),
        ] {
            let (theirs, ours, n) = both(json, others);
            assert_eq!(n, 4);
            for ((t, o), handed) in theirs.lines().zip(ours.lines()).zip(handed) {
                if handed {
                    assert!(o.starts_with("handed on: swivel::api::"), "{o}");
                } else {
                    assert_eq!(o, t);
                }
            }
        }
    }
}
