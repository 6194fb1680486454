//! The `swivel` binary: parse the settings, then serve the API or print its OpenAPI document.

use std::future::IntoFuture;
use std::io::Write;

use clap::Parser;
use swivel::api::{self, AppState};
use swivel::config::{Cli, Command, ServeArgs};
use tokio::net::TcpListener;

/// mimalloc returns freed memory to the system after a short delay (see Cargo.toml).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[tokio::main]
async fn main() -> std::io::Result<()> {
    let cli = Cli::parse();
    let args = match cli.command {
        Some(Command::Openapi) => {
            print!("{}", api::openapi::document());
            return Ok(());
        }
        Some(Command::Serve(args)) => *args,
        None => ServeArgs::from_env(),
    };
    swivel::logging::init(args.log_format);
    let listener = TcpListener::bind(args.addr).await?;
    let mut out = std::io::stdout();
    writeln!(out, "listening on http://{}", listener.local_addr()?)?;
    out.flush()?;
    let state = AppState::new(args.settings());
    if let Some(addr) = args.metrics_addr {
        let admin = TcpListener::bind(addr).await?;
        writeln!(out, "metrics on http://{}", admin.local_addr()?)?;
        out.flush()?;
        // Served until the process exits, so that /readyz answers 503 through the drain.
        tokio::spawn(axum::serve(admin, api::admin(state.clone())).into_future());
    }
    api::serve(listener, state, shutdown_signal()).await
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! { _ = ctrl_c => {}, _ = term => {} }
}
