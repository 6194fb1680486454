//! Command-line and environment settings of the `swivel` binary.

use std::net::SocketAddr;
use std::time::Duration;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::api::Settings;

/// swivel: arm-angle kinematics for 7-axis SRS arms, over HTTP.
#[derive(Debug, Parser)]
#[command(version, about)]
pub struct Cli {
    /// What to do (default: serve).
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the HTTP API (the default).
    Serve(Box<ServeArgs>),
    /// Print the OpenAPI document.
    Openapi,
}

/// Settings of `swivel serve`. Each flag can also be set by the environment variable named
/// after it (`--request-timeout` is `SWIVEL_REQUEST_TIMEOUT`); a flag wins over its variable.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Address to listen on; a port of 0 picks a free one.
    #[arg(long, env = "SWIVEL_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Seconds a request may take; later it gets 503 and its CPU work is stopped.
    #[arg(long, env = "SWIVEL_REQUEST_TIMEOUT", default_value = "30", value_parser = seconds)]
    pub request_timeout: Duration,
    /// Seconds a connection gets to send a whole request head before it is closed.
    #[arg(long, env = "SWIVEL_HEADER_TIMEOUT", default_value = "10", value_parser = seconds)]
    pub header_timeout: Duration,
    /// Address of a second listener for /metrics, /healthz and /readyz (outside the concurrency
    /// limit); when set, /metrics is not served on --addr.
    #[arg(long, env = "SWIVEL_METRICS_ADDR")]
    pub metrics_addr: Option<SocketAddr>,
    /// Requests in flight at once; more get 503 with Retry-After.
    #[arg(long, env = "SWIVEL_CONCURRENCY_LIMIT", default_value_t = 256,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub concurrency_limit: u32,
    /// CPU-heavy jobs (workspace sampling, trajectory planning) at once [default: the number
    /// of cores].
    #[arg(long, env = "SWIVEL_BLOCKING_LIMIT", value_parser = clap::value_parser!(u32).range(1..))]
    pub blocking_limit: Option<u32>,
    /// CPU-heavy jobs that may wait for a slot; more get 503 [default: 32 x the blocking limit].
    #[arg(long, env = "SWIVEL_BLOCKING_QUEUE")]
    pub blocking_queue: Option<u32>,
    /// Seconds after SIGTERM or Ctrl+C during which /readyz answers 503 and everything is still
    /// served, so that load balancers stop sending work before the server stops accepting (0:
    /// stop at once).
    #[arg(long, env = "SWIVEL_DRAIN", default_value = "5", value_parser = seconds_or_zero)]
    pub drain: Duration,
    /// Seconds that requests in flight and WebSocket plans already started get to finish once
    /// the server stops accepting (after the drain); a plan still streaming then gets an error
    /// before its WebSocket closes with 1001.
    #[arg(long, env = "SWIVEL_SHUTDOWN_GRACE", default_value = "30", value_parser = seconds)]
    pub shutdown_grace: Duration,
    /// Seconds a client may take no byte of a REST answer before the answer is aborted and what
    /// it holds of the memory budget given back.
    #[arg(long, env = "SWIVEL_WRITE_TIMEOUT", default_value = "10", value_parser = seconds)]
    pub write_timeout: Duration,
    /// WebSocket sessions open at once; more get 503 before the upgrade.
    #[arg(long, env = "SWIVEL_MAX_SESSIONS", default_value_t = 1024,
          value_parser = clap::value_parser!(u32).range(1..))]
    pub max_sessions: u32,
    /// Bytes that plans being built and answers not yet delivered may hold at once, across all
    /// requests and WebSocket sessions (a number of bytes, or with KiB, MiB, GiB); a plan that
    /// would not fit waits within the blocking queue or gets 503; one that could never fit gets
    /// 422 too_large.
    #[arg(long, env = "SWIVEL_MEMORY_BUDGET", default_value = "512MiB", value_parser = bytes)]
    pub memory_budget: usize,
    /// Log lines as human-readable text or as one JSON object each (filter with RUST_LOG).
    #[arg(long, env = "SWIVEL_LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// Comma-separated origins (scheme://host[:port]) allowed to open the WebSocket besides the
    /// server's own, or * for any. Clients that send no Origin (curl, services) are allowed.
    #[arg(long, env = "SWIVEL_ALLOWED_ORIGINS", value_delimiter = ',')]
    pub allowed_origins: Vec<String>,
}

/// How log lines are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Human-readable text.
    Text,
    /// One JSON object per line.
    Json,
}

/// A positive, finite number of seconds.
fn seconds(raw: &str) -> Result<Duration, String> {
    let s: f64 = raw
        .trim()
        .parse()
        .map_err(|e| format!("not a number of seconds: {e}"))?;
    if s.is_finite() && s > 0.0 && s <= 86_400.0 {
        Ok(Duration::from_secs_f64(s))
    } else {
        Err(format!("must be within (0, 86400] seconds, got {raw}"))
    }
}

/// A finite number of seconds, 0 allowed.
fn seconds_or_zero(raw: &str) -> Result<Duration, String> {
    match raw.trim().parse::<f64>() {
        Ok(0.0) => Ok(Duration::ZERO),
        _ => seconds(raw),
    }
}

/// A number of bytes: digits, optionally followed by KiB, MiB or GiB (at least 1 MiB).
fn bytes(raw: &str) -> Result<usize, String> {
    let raw = raw.trim();
    let split = raw.find(|c: char| !c.is_ascii_digit()).unwrap_or(raw.len());
    let (digits, unit) = raw.split_at(split);
    let scale: usize = match unit.trim() {
        "" | "B" => 1,
        "KiB" => 1 << 10,
        "MiB" => 1 << 20,
        "GiB" => 1 << 30,
        other => return Err(format!("unknown unit {other:?}: use KiB, MiB or GiB")),
    };
    let n: usize = digits
        .parse()
        .map_err(|e| format!("not a number of bytes: {e}"))?;
    let total = n
        .checked_mul(scale)
        .ok_or_else(|| format!("{raw} is too large"))?;
    if total < 1 << 20 {
        return Err(format!("must be at least 1 MiB, got {raw}"));
    }
    Ok(total)
}

impl ServeArgs {
    /// The server settings these arguments describe.
    pub fn settings(&self) -> Settings {
        let defaults = Settings::default();
        let blocking_limit = self
            .blocking_limit
            .map_or(defaults.blocking_limit, |n| n as usize);
        Settings {
            request_timeout: self.request_timeout,
            header_timeout: self.header_timeout,
            concurrency_limit: self.concurrency_limit as usize,
            blocking_limit,
            blocking_queue: self
                .blocking_queue
                .map_or(Settings::queue_for(blocking_limit), |n| n as usize),
            drain: self.drain,
            shutdown_grace: self.shutdown_grace,
            write_timeout: self.write_timeout,
            max_sessions: self.max_sessions as usize,
            allowed_origins: self
                .allowed_origins
                .iter()
                .map(|o| o.trim().trim_end_matches('/').to_string())
                .filter(|o| !o.is_empty())
                .collect(),
            stream: defaults.stream,
            memory_budget: self.memory_budget,
            metrics_apart: self.metrics_addr.is_some(),
        }
    }
}

impl ServeArgs {
    /// The arguments from the `SWIVEL_*` environment variables alone, each unset one at its
    /// default (for `swivel` without a subcommand). Not a `Default`: it reads the process's
    /// environment, and exits with clap's message if a variable is invalid.
    pub fn from_env() -> Self {
        #[derive(Parser)]
        struct Only {
            #[command(flatten)]
            args: ServeArgs,
        }
        Only::parse_from(["swivel"]).args
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<ServeArgs, clap::Error> {
        Cli::try_parse_from(args).map(|cli| match cli.command {
            Some(Command::Serve(a)) => *a,
            other => panic!("not serve: {other:?}"),
        })
    }

    #[test]
    fn defaults_are_the_documented_ones() {
        let s = parse(&["swivel", "serve"]).unwrap().settings();
        assert_eq!(s.request_timeout, Duration::from_secs(30));
        assert_eq!(s.header_timeout, Duration::from_secs(10));
        assert_eq!(s.concurrency_limit, 256);
        assert_eq!(s.shutdown_grace, Duration::from_secs(30));
        assert_eq!(s.blocking_queue, 32 * s.blocking_limit);
        assert_eq!(s.drain, Duration::from_secs(5));
        assert_eq!(s.write_timeout, Duration::from_secs(10));
        assert!(s.allowed_origins.is_empty());
        assert_eq!(s.memory_budget, 512 << 20);
    }

    #[test]
    fn flags_set_everything() {
        let a = parse(&[
            "swivel",
            "serve",
            "--request-timeout",
            "2.5",
            "--concurrency-limit",
            "3",
            "--blocking-limit",
            "1",
            "--log-format",
            "json",
            "--allowed-origins",
            "http://a.example, https://b.example:8443/",
            "--memory-budget",
            "256MiB",
            "--drain",
            "0",
            "--write-timeout",
            "2",
        ])
        .unwrap();
        assert_eq!(a.log_format, LogFormat::Json);
        let s = a.settings();
        assert_eq!(s.request_timeout, Duration::from_millis(2500));
        assert_eq!((s.concurrency_limit, s.blocking_limit), (3, 1));
        assert_eq!(s.blocking_queue, 32);
        assert_eq!(
            (s.drain, s.write_timeout),
            (Duration::ZERO, Duration::from_secs(2))
        );
        assert_eq!(s.memory_budget, 256 << 20);
        assert_eq!(bytes("3GiB"), Ok(3 << 30));
        assert_eq!(bytes("2097152"), Ok(2 << 20));
        assert_eq!(
            s.allowed_origins,
            ["http://a.example", "https://b.example:8443"]
        );
    }

    #[test]
    fn nonsense_is_refused_with_the_reason() {
        for bad in [
            &["swivel", "serve", "--request-timeout", "0"][..],
            &["swivel", "serve", "--request-timeout", "nan"],
            &["swivel", "serve", "--header-timeout=-1"],
            &["swivel", "serve", "--concurrency-limit", "0"],
            &["swivel", "serve", "--blocking-limit", "0"],
            &["swivel", "serve", "--log-format", "xml"],
            &["swivel", "serve", "--memory-budget", "512MB"],
            &["swivel", "serve", "--memory-budget", "1000"],
            &["swivel", "serve", "--memory-budget=-1MiB"],
            &["swivel", "serve", "--drain=-1"],
            &["swivel", "serve", "--write-timeout", "0"],
        ] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.contains("invalid value"), "{bad:?}: {e}");
        }
    }
}
