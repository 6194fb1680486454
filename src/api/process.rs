//! The process's own metrics, read at each scrape under the names every Prometheus client
//! library uses (`process_cpu_seconds_total`, `process_resident_memory_bytes`, ...), so that
//! dashboards made for them work unchanged.

use prometheus_client::collector::Collector;
use prometheus_client::encoding::{DescriptorEncoder, EncodeMetric};
use prometheus_client::metrics::counter::ConstCounter;
use prometheus_client::metrics::gauge::ConstGauge;

/// What the process uses now, as far as this platform tells.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ProcessStats {
    /// User and system CPU time (s).
    pub cpu_seconds: f64,
    /// Resident memory (bytes).
    pub resident_bytes: u64,
    /// Virtual memory (bytes).
    pub virtual_bytes: u64,
    /// Open file descriptors.
    pub open_fds: u64,
    /// The soft limit on open file descriptors.
    pub max_fds: u64,
    /// When the process started (s since the Unix epoch).
    pub start_time_seconds: f64,
}

impl ProcessStats {
    /// The stats now, from the kernel (Linux: `getrusage`, `/proc/self`); None elsewhere or if
    /// they cannot be read.
    #[cfg(target_os = "linux")]
    pub fn now() -> Option<Self> {
        // SAFETY: getrusage and sysconf only write into the struct we own, or return a value.
        let (usage, page, ticks) = unsafe {
            let mut usage: libc::rusage = std::mem::zeroed();
            if libc::getrusage(libc::RUSAGE_SELF, &mut usage) != 0 {
                return None;
            }
            (
                usage,
                libc::sysconf(libc::_SC_PAGESIZE),
                libc::sysconf(libc::_SC_CLK_TCK),
            )
        };
        let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
        let mut pages = statm.split_whitespace().map(|n| n.parse::<u64>().ok());
        let (size, resident) = (pages.next()??, pages.next()??);
        let page = u64::try_from(page).ok()?;
        // The start, in clock ticks after boot: field 22 of /proc/self/stat, counted after the
        // command's closing parenthesis (the command may hold spaces).
        let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
        let after_command = &stat[stat.rfind(')')? + 2..];
        let start_ticks: f64 = after_command.split_whitespace().nth(19)?.parse().ok()?;
        let boot: f64 = std::fs::read_to_string("/proc/stat")
            .ok()?
            .lines()
            .find_map(|l| l.strip_prefix("btime ")?.trim().parse().ok())?;
        let max_fds = std::fs::read_to_string("/proc/self/limits")
            .ok()?
            .lines()
            .find_map(|l| {
                l.strip_prefix("Max open files")?
                    .split_whitespace()
                    .next()?
                    .parse()
                    .ok()
            })
            .unwrap_or(0);
        Some(ProcessStats {
            cpu_seconds: seconds(usage.ru_utime) + seconds(usage.ru_stime),
            resident_bytes: resident * page,
            virtual_bytes: size * page,
            open_fds: std::fs::read_dir("/proc/self/fd").ok()?.count() as u64,
            max_fds,
            start_time_seconds: boot + start_ticks / ticks as f64,
        })
    }

    /// The stats now: not known on this platform.
    #[cfg(not(target_os = "linux"))]
    pub fn now() -> Option<Self> {
        None
    }
}

/// Encodes [`ProcessStats::now`] at each scrape.
#[derive(Debug, Default)]
pub struct ProcessCollector;

impl ProcessCollector {
    /// The collector.
    pub fn new() -> Self {
        ProcessCollector
    }
}

fn gauge<N: prometheus_client::encoding::EncodeGaugeValue>(
    encoder: &mut DescriptorEncoder,
    name: &str,
    help: &str,
    value: N,
) -> Result<(), std::fmt::Error> {
    let g = ConstGauge::new(value);
    g.encode(encoder.encode_descriptor(name, help, None, g.metric_type())?)
}

impl Collector for ProcessCollector {
    fn encode(&self, mut encoder: DescriptorEncoder) -> Result<(), std::fmt::Error> {
        let Some(p) = ProcessStats::now() else {
            return Ok(());
        };
        let cpu = ConstCounter::new(p.cpu_seconds);
        cpu.encode(encoder.encode_descriptor(
            "process_cpu_seconds",
            "Total user and system CPU time spent in seconds",
            None,
            cpu.metric_type(),
        )?)?;
        gauge(
            &mut encoder,
            "process_resident_memory_bytes",
            "Resident memory size in bytes",
            p.resident_bytes as f64,
        )?;
        gauge(
            &mut encoder,
            "process_virtual_memory_bytes",
            "Virtual memory size in bytes",
            p.virtual_bytes as f64,
        )?;
        gauge(
            &mut encoder,
            "process_open_fds",
            "Number of open file descriptors",
            p.open_fds as f64,
        )?;
        gauge(
            &mut encoder,
            "process_max_fds",
            "Maximum number of open file descriptors",
            p.max_fds as f64,
        )?;
        gauge(
            &mut encoder,
            "process_start_time_seconds",
            "Start time of the process since unix epoch in seconds",
            p.start_time_seconds,
        )
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn the_stats_are_this_process_s() {
        let p = ProcessStats::now().expect("readable on Linux");
        // Independent truth: the kernel's VmRSS of the same process, a moment apart.
        let status = std::fs::read_to_string("/proc/self/status").unwrap();
        let vm_rss: u64 = status
            .lines()
            .find_map(|l| {
                l.strip_prefix("VmRSS:")?
                    .trim()
                    .strip_suffix("kB")?
                    .trim()
                    .parse()
                    .ok()
            })
            .unwrap();
        let rss = vm_rss * 1024;
        assert!(
            p.resident_bytes.abs_diff(rss) < rss / 2,
            "{} against {rss}",
            p.resident_bytes
        );
        assert!(p.open_fds >= 3 && p.open_fds <= p.max_fds, "{p:?}");
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
        assert!(
            p.start_time_seconds <= now + 1.0 && p.start_time_seconds > now - 86_400.0,
            "{p:?}"
        );
        assert!(p.cpu_seconds > 0.0 && p.virtual_bytes >= p.resident_bytes);
    }
}
