//! `uframe serve` (and `uframe` alone): the server for the operator tablets.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser};

use crate::config::{Overrides, Secret, Settings};
use crate::fleet::Fleet;
use crate::server;

#[derive(Args, Debug)]
pub struct ServeArgs {
    /// Settings file (TOML); `uframe print-config` prints an example.
    #[arg(long, env = "UFRAME_CONFIG")]
    pub config: Option<PathBuf>,
    /// Address to listen on [default: 127.0.0.1:8080; 0.0.0.0:8080 for tablets on the line].
    #[arg(long, env = "UFRAME_BIND")]
    pub bind: Option<SocketAddr>,
    /// SQLite database file, created on first start [default: uframe.db].
    #[arg(long, env = "UFRAME_DATABASE")]
    pub database: Option<PathBuf>,
    /// Password of the first admin, used only when the database has no user yet.
    #[arg(long, env = "UFRAME_ADMIN_PASSWORD", hide_env_values = true)]
    pub admin_password: Option<String>,
}

/// `uframe` with no subcommand: the serve settings from the environment alone.
#[derive(Parser)]
struct EnvOnly {
    #[command(flatten)]
    args: ServeArgs,
}

impl ServeArgs {
    /// What `uframe` alone serves with: defaults, overridden by the `UFRAME_*` environment.
    pub fn from_env() -> Self {
        EnvOnly::parse_from(["uframe"]).args
    }

    /// Defaults, the file, then environment and flags (clap merges those two).
    pub fn settings(&self) -> Result<Settings, crate::config::ConfigError> {
        let settings = Settings::load(self.config.as_deref())?.with_overrides(Overrides {
            bind: self.bind,
            database: self.database.clone(),
            admin_password: self.admin_password.clone().map(Secret::from),
        });
        settings.validate()?;
        Ok(settings)
    }
}

pub fn run(args: ServeArgs) -> ExitCode {
    init_logging();
    let settings = match args.settings() {
        Ok(settings) => settings,
        Err(e) => {
            eprintln!("uframe: {e}");
            return ExitCode::from(2);
        }
    };
    let runtime = match tokio::runtime::Runtime::new() {
        Ok(runtime) => runtime,
        Err(e) => {
            eprintln!("uframe: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match runtime.block_on(serve(settings)) {
        Ok(()) => ExitCode::SUCCESS,
        // Said once, on standard error (the log would say it a second time).
        Err(e) => {
            eprintln!("uframe: {e}");
            ExitCode::FAILURE
        }
    }
}

async fn serve(settings: Settings) -> Result<(), Box<dyn std::error::Error>> {
    let fleet = Fleet::from_settings(&settings)?;
    let server = server::start(settings, fleet).await?;
    shutdown_signal().await;
    tracing::info!("shutting down: finishing requests in flight");
    server.stop().await?;
    Ok(())
}

/// Ctrl-C, or SIGTERM from the service manager.
async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut sigterm) => {
                sigterm.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = terminate => {},
    }
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "uframe=info,tower_http=info".into());
    let _ = tracing_subscriber::fmt().with_env_filter(filter).try_init();
}
