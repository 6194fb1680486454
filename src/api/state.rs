//! What the handlers share: the operator's settings and the bounds on work (the blocking pool,
//! its queue, the WebSocket sessions), built once from [`Settings`].

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use tokio::sync::{Semaphore, watch};

use super::budget::{self, MemoryBudget, Reservation, TooLarge};
use super::error::ApiError;
use super::metrics::{self, ShedReason};

/// Where the server is in its life: each phase follows the one before, never the other way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Phase {
    /// Taking work: `/readyz` answers 200.
    Serving,
    /// Shutdown has begun: `/readyz` answers 503 so that load balancers stop sending work, and
    /// everything is still served (for `--drain`).
    Draining,
    /// No longer accepting: requests in flight and WebSocket plans already started finish
    /// (within `--shutdown-grace`); WebSockets close with 1001 once their plan is done.
    Closing,
    /// The grace is over: what is still running is cut, a WebSocket plan with an `error`.
    Cut,
}

/// Bytes of the memory budget an open WebSocket session holds while it is open (its socket's
/// buffers, the reader's channel and the session's state; see the README's WebSocket section).
pub const SESSION_BYTES: usize = 64 << 10;

/// How the server bounds its work: the operator's settings (see `swivel serve --help`).
#[derive(Debug, Clone)]
pub struct Settings {
    /// A request not answered within this long gets 503; its CPU work is cancelled.
    pub request_timeout: Duration,
    /// A connection that has not sent a whole request head within this long is closed.
    pub header_timeout: Duration,
    /// Requests in flight at once; more are refused with 503 and `Retry-After`.
    pub concurrency_limit: usize,
    /// CPU-heavy jobs (workspace sampling, trajectory planning) at once.
    pub blocking_limit: usize,
    /// Jobs that may wait for a blocking slot; more are refused with 503.
    pub blocking_queue: usize,
    /// After shutdown begins, how long `/readyz` answers 503 while everything is still served,
    /// so that load balancers see the server leave before it stops accepting.
    pub drain: Duration,
    /// Once the server stops accepting, how long requests in flight and WebSocket plans get to
    /// finish.
    pub shutdown_grace: Duration,
    /// A response whose client takes no byte for this long is aborted, and what it held given
    /// back.
    pub write_timeout: Duration,
    /// WebSocket sessions open at once; more are refused with 503 before the upgrade.
    pub max_sessions: usize,
    /// Origins (`scheme://host[:port]`) allowed to open the WebSocket besides the server's own;
    /// `*` allows any.
    pub allowed_origins: Vec<String>,
    /// WebSocket keep-alive and flow control.
    pub stream: StreamSettings,
    /// Whether `/metrics` is served apart, on the [`super::admin`] listener, instead of on the
    /// public one.
    pub metrics_apart: bool,
    /// Bytes that plans being built and answers not yet delivered may hold at once, across
    /// every request and session; a plan that would not fit waits (within `blocking_queue`) or
    /// is refused with 503, and one larger than the whole budget with 422 `too_large`.
    pub memory_budget: usize,
}

impl Settings {
    /// The default `blocking_queue` for a blocking limit: 32 waiting per slot. Waiting is
    /// preferred to refusing while the wait is short: a 100-waypoint line is a few
    /// milliseconds of work, so a full queue is tens of milliseconds behind, and a refused
    /// request that is retried at once costs more than it saves (BENCHMARKS.md, load).
    pub fn queue_for(blocking_limit: usize) -> usize {
        32 * blocking_limit.max(1)
    }

    /// The default settings with `blocking_limit` CPU-heavy jobs at once (and its default
    /// queue).
    pub fn with_blocking_limit(blocking_limit: usize) -> Self {
        Settings {
            blocking_limit,
            blocking_queue: Settings::queue_for(blocking_limit),
            ..Settings::default()
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Settings {
            request_timeout: Duration::from_secs(30),
            header_timeout: Duration::from_secs(10),
            concurrency_limit: 256,
            blocking_limit: cores,
            blocking_queue: Settings::queue_for(cores),
            drain: Duration::from_secs(5),
            shutdown_grace: Duration::from_secs(30),
            write_timeout: Duration::from_secs(10),
            max_sessions: 1024,
            allowed_origins: Vec::new(),
            stream: StreamSettings::default(),
            memory_budget: budget::DEFAULT_BUDGET,
            metrics_apart: false,
        }
    }
}

/// What the handlers share: the settings and bounds on work, since the service is stateless.
#[derive(Debug, Clone)]
pub struct AppState {
    settings: Arc<Settings>,
    blocking: Arc<Semaphore>,
    waiting: Arc<AtomicUsize>,
    sessions: Arc<AtomicUsize>,
    phase: Arc<watch::Sender<Phase>>,
    metrics: Arc<metrics::Metrics>,
    memory: MemoryBudget,
    memory_waiting: Arc<AtomicUsize>,
}

impl AppState {
    /// The state of a server with these settings: the one place its bounds on work are made,
    /// so everything built from it shares them.
    pub fn new(settings: Settings) -> Self {
        let settings = Settings {
            blocking_limit: settings.blocking_limit.max(1),
            concurrency_limit: settings.concurrency_limit.max(1),
            ..settings
        };
        let metrics = metrics::Metrics::new(settings.memory_budget);
        AppState {
            blocking: Arc::new(Semaphore::new(settings.blocking_limit)),
            waiting: Arc::new(AtomicUsize::new(0)),
            sessions: Arc::new(AtomicUsize::new(0)),
            memory: MemoryBudget::new(settings.memory_budget, metrics.memory_in_use()),
            memory_waiting: Arc::new(AtomicUsize::new(0)),
            settings: Arc::new(settings),
            phase: Arc::new(watch::channel(Phase::Serving).0),
            metrics: Arc::new(metrics),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The service's metrics.
    pub fn metrics(&self) -> &Arc<metrics::Metrics> {
        &self.metrics
    }

    /// Move on to `phase` (nothing happens if the server is already there or past it).
    pub fn enter(&self, phase: Phase) {
        self.phase.send_if_modified(|now| {
            let later = phase > *now;
            if later {
                *now = phase;
            }
            later
        });
    }

    /// Tell every WebSocket session that the server stops accepting (they finish the plan
    /// they are sending, then close with 1001).
    pub fn begin_shutdown(&self) {
        self.enter(Phase::Closing);
    }

    /// The phase now.
    pub fn phase(&self) -> Phase {
        *self.phase.borrow()
    }

    /// A receiver that changes with the phase.
    pub fn phase_signal(&self) -> watch::Receiver<Phase> {
        self.phase.subscribe()
    }

    /// Count a WebSocket session for as long as the guard lives, with [`SESSION_BYTES`] of the
    /// memory budget, or refuse it (503) when `max_sessions` are open or the budget has no room.
    pub fn session(&self) -> Result<SessionGuard, ApiError> {
        let max = self.settings.max_sessions;
        let Some(slot) = CountGuard::enter(&self.sessions, max) else {
            self.metrics.count_shed(ShedReason::Sessions);
            return Err(ApiError::Overloaded {
                detail: format!("{max} WebSocket sessions are open, the most this server takes"),
            });
        };
        let Ok(Some(memory)) = self.memory.try_reserve(SESSION_BYTES) else {
            self.metrics.count_shed(ShedReason::Memory);
            return Err(ApiError::Overloaded {
                detail: format!(
                    "the memory budget of {:.1} MiB has no room for another WebSocket session",
                    self.memory.total() as f64 / f64::from(1 << 20)
                ),
            });
        };
        Ok(SessionGuard {
            _slot: slot,
            _memory: memory,
            _gauge: self.metrics.session(),
        })
    }

    /// WebSocket sessions open now.
    pub fn open_sessions(&self) -> usize {
        self.sessions.load(Ordering::SeqCst)
    }

    /// The WebSocket timings.
    pub fn stream_settings(&self) -> StreamSettings {
        self.settings.stream
    }

    /// Bytes reserved of the memory budget now.
    pub fn memory_in_use(&self) -> usize {
        self.memory.in_use()
    }

    /// `bytes` of the memory budget, held until the reservation is dropped: at once if they
    /// are free, else after waiting for them with at most `blocking_queue` others (beyond
    /// that: 503); more than the whole budget can never fit: 422 `too_large`, at once.
    pub async fn reserve(&self, bytes: usize) -> Result<Reservation, ApiError> {
        let mib = |b: usize| b as f64 / f64::from(1 << 20);
        let too_large = |e: TooLarge| {
            ApiError::too_large(
                "memory_budget",
                e.bytes as f64,
                e.budget as f64,
                "bytes",
                format!(
                    "this plan needs about {:.1} MiB, more than the server's whole memory budget of {:.1} MiB (--memory-budget), so no retry can succeed: ask for fewer waypoints (or a longer sample_time)",
                    mib(e.bytes),
                    mib(e.budget)
                ),
            )
        };
        if let Some(held) = self.memory.try_reserve(bytes).map_err(too_large)? {
            return Ok(held);
        }
        let Some(_waiting) = CountGuard::enter(&self.memory_waiting, self.settings.blocking_queue)
        else {
            self.metrics.count_shed(ShedReason::Memory);
            return Err(ApiError::Overloaded {
                detail: format!(
                    "the memory budget of {:.1} MiB has {:.1} MiB in use, this plan needs about {:.1} MiB, and {} requests are waiting for room",
                    mib(self.memory.total()),
                    mib(self.memory.in_use()),
                    mib(bytes),
                    self.settings.blocking_queue
                ),
            });
        };
        let _counted = self.metrics.memory_wait();
        self.memory.reserve(bytes).await.map_err(too_large)
    }

    /// Run CPU-heavy `work` on the blocking pool, at most `blocking_limit` at a time, with at
    /// most `blocking_queue` waiting (beyond that: 503). `work` gets a flag that is set when
    /// the caller goes away (client gone, request timed out); it should stop early then.
    pub async fn blocking<T: Send + 'static>(
        &self,
        work: impl FnOnce(&AtomicBool) -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        let permit = match self.blocking.clone().try_acquire_owned() {
            Ok(permit) => permit,
            Err(_) => {
                let Some(_waiting) = CountGuard::enter(&self.waiting, self.settings.blocking_queue)
                else {
                    self.metrics.count_shed(ShedReason::BlockingQueue);
                    return Err(ApiError::Overloaded {
                        detail: format!(
                            "all {} slots for CPU-heavy work are busy and {} requests are waiting",
                            self.settings.blocking_limit, self.settings.blocking_queue
                        ),
                    });
                };
                let _counted = self.metrics.blocking_wait();
                self.blocking
                    .clone()
                    .acquire_owned()
                    .await
                    .map_err(|e| ApiError::Internal(format!("blocking pool closed: {e}")))?
            }
        };
        let cancel = Arc::new(AtomicBool::new(false));
        let _cancel_on_drop = CancelOnDrop(cancel.clone());
        let metrics = self.metrics.clone();
        tokio::task::spawn_blocking(move || {
            // The slot is the job's until it stops, even if its caller has gone.
            let _permit = permit;
            let _running = metrics.blocking_job();
            let out = work(&cancel);
            if cancel.load(Ordering::Relaxed) {
                metrics.count_cancelled();
            }
            out
        })
        .await
        .map_err(|e| ApiError::Internal(format!("blocking task failed: {e}")))
    }
}

impl Default for AppState {
    fn default() -> Self {
        AppState::new(Settings::default())
    }
}

/// Sets its flag when dropped: a handler future dropped by a timeout or a client that left
/// cancels the blocking work it started.
#[derive(Debug)]
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// One open WebSocket session, counted for the limit and in the metrics while it lives.
#[derive(Debug)]
pub struct SessionGuard {
    _slot: CountGuard,
    _memory: Reservation,
    _gauge: metrics::GaugeGuard,
}

/// One of at most `limit` holders of a count (waiters, sessions).
#[derive(Debug)]
struct CountGuard(Arc<AtomicUsize>);

impl CountGuard {
    fn enter(count: &Arc<AtomicUsize>, limit: usize) -> Option<Self> {
        count
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
                (n < limit).then_some(n + 1)
            })
            .ok()
            .map(|_| CountGuard(count.clone()))
    }
}

impl Drop for CountGuard {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Timing of the stream's keep-alive and flow control.
#[derive(Debug, Clone, Copy)]
pub struct StreamSettings {
    /// How often the server pings.
    pub ping_interval: Duration,
    /// A client silent (no message, no pong) for this long is closed.
    pub idle_timeout: Duration,
    /// A message the client does not take within this long closes the socket.
    pub send_timeout: Duration,
}

impl Default for StreamSettings {
    fn default() -> Self {
        StreamSettings {
            ping_interval: Duration::from_secs(15),
            idle_timeout: Duration::from_secs(45),
            send_timeout: Duration::from_secs(10),
        }
    }
}
