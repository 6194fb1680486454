//! A connection's socket with a write timeout: once the client has taken no byte for the
//! timeout while the server has bytes for it, writing fails, so the connection closes and what
//! its response held (a plan's share of the memory budget) is given back. A client that reads,
//! however slowly, is never cut: every byte it takes starts the timeout again.

use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::time::{Instant, Sleep};

/// Flags shared between a [`WriteTimeout`] and the task that serves its connection.
#[derive(Debug, Clone, Default)]
pub struct Watch {
    /// Cleared once the connection is upgraded: the WebSocket has its own guard, which closes
    /// a slow reader with a close frame.
    pub enabled: Arc<AtomicBool>,
    /// Set when the timeout fired.
    pub fired: Arc<AtomicBool>,
}

/// `io` whose writes fail after `timeout` without progress.
pub struct WriteTimeout<IO> {
    io: IO,
    timeout: Duration,
    /// Armed while a write waits; None until the first one does.
    sleep: Option<Pin<Box<Sleep>>>,
    waiting: bool,
    watch: Watch,
}

impl<IO> WriteTimeout<IO> {
    /// `io` with writes bounded by `timeout`, and the flags to watch it by.
    pub fn new(io: IO, timeout: Duration) -> (Self, Watch) {
        let watch = Watch {
            enabled: Arc::new(AtomicBool::new(true)),
            fired: Arc::default(),
        };
        let this = WriteTimeout {
            io,
            timeout,
            sleep: None,
            waiting: false,
            watch: watch.clone(),
        };
        (this, watch)
    }

    /// What a write that `polled` the socket answers: its progress (which starts the timeout
    /// again), or, while it waits, Pending until the timeout fires.
    fn bound<T>(
        &mut self,
        cx: &mut Context<'_>,
        polled: Poll<io::Result<T>>,
    ) -> Poll<io::Result<T>> {
        if polled.is_ready() || !self.watch.enabled.load(Ordering::Relaxed) {
            self.waiting = false;
            return polled;
        }
        let deadline = Instant::now() + self.timeout;
        let sleep = self
            .sleep
            .get_or_insert_with(|| Box::pin(tokio::time::sleep_until(deadline)));
        if !self.waiting {
            self.waiting = true;
            sleep.as_mut().reset(deadline);
        }
        match sleep.as_mut().poll(cx) {
            Poll::Ready(()) => {
                self.watch.fired.store(true, Ordering::Relaxed);
                Poll::Ready(Err(io::Error::new(
                    io::ErrorKind::TimedOut,
                    format!("the client took no byte for {:?}", self.timeout),
                )))
            }
            Poll::Pending => Poll::Pending,
        }
    }
}

impl<IO: AsyncRead + Unpin> AsyncRead for WriteTimeout<IO> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.io).poll_read(cx, buf)
    }
}

impl<IO: AsyncWrite + Unpin> AsyncWrite for WriteTimeout<IO> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.io).poll_write(cx, buf);
        self.bound(cx, polled)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let polled = Pin::new(&mut self.io).poll_write_vectored(cx, bufs);
        self.bound(cx, polled)
    }

    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let polled = Pin::new(&mut self.io).poll_flush(cx);
        self.bound(cx, polled)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.io).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::AsyncWriteExt;

    #[tokio::test]
    async fn a_stalled_write_fails_after_the_timeout_and_progress_restarts_it() {
        // A pipe of 16 bytes whose far end reads only when told.
        let (near, mut far) = tokio::io::duplex(16);
        let timeout = Duration::from_secs(2);
        let (mut io, watch) = WriteTimeout::new(near, timeout);
        io.write_all(&[0; 16]).await.unwrap();
        let writer = tokio::spawn(async move {
            let r = io.write_all(&[1; 64]).await;
            (r, io)
        });
        // Taking 8 bytes every 0.2 s keeps it going for 1.2 s: never 2 s without progress,
        // by a wide margin.
        let mut buf = [0; 8];
        for _ in 0..6 {
            tokio::time::sleep(Duration::from_millis(200)).await;
            tokio::io::AsyncReadExt::read_exact(&mut far, &mut buf)
                .await
                .unwrap();
        }
        assert!(!watch.fired.load(Ordering::Relaxed));
        assert!(!writer.is_finished());
        // Then the reader stops: the write fails, no sooner than the timeout after the last
        // progress.
        let stopped = Instant::now();
        let (r, _io) = writer.await.unwrap();
        assert_eq!(r.unwrap_err().kind(), io::ErrorKind::TimedOut);
        assert!(watch.fired.load(Ordering::Relaxed));
        assert!(stopped.elapsed() >= timeout - Duration::from_millis(250));
    }
}
