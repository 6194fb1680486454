//! Command-line and environment settings of the `swivel` binary.

use std::net::SocketAddr;

use clap::{Args, Parser, Subcommand};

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
    Serve(ServeArgs),
    /// Print the OpenAPI document.
    Openapi,
}

/// Settings of `swivel serve`.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Address to listen on; a port of 0 picks a free one.
    #[arg(long, env = "SWIVEL_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// CPU-heavy jobs (workspace sampling) at once; default: the number of cores.
    #[arg(long, env = "SWIVEL_BLOCKING_LIMIT")]
    pub blocking_limit: Option<usize>,
}

impl Default for ServeArgs {
    fn default() -> Self {
        ServeArgs::parse_from_env()
    }
}

impl ServeArgs {
    /// The settings from the environment alone (for `swivel` without a subcommand).
    fn parse_from_env() -> Self {
        #[derive(Parser)]
        struct Only {
            #[command(flatten)]
            args: ServeArgs,
        }
        Only::parse_from(["swivel"]).args
    }
}
