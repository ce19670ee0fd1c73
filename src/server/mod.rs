//! Starting and stopping the server: the database, the first admin, the listeners (the main
//! one, plain or TLS, and the optional metrics one), the background tasks (webhook
//! dispatcher, integrity checks of the database) and graceful shutdown. `make_app` is the one
//! place where the pages and the API are put together.

mod app;
mod integrity;
mod span;
mod timeout;
mod tls;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::connect_info::Connected;
use axum::serve::IncomingStream;
use tokio::net::TcpListener;
use tokio::task::JoinHandle;

pub use app::make_app;
use app::make_metrics_app;

use crate::auth::{LoginLimiter, TokenCache, ensure_admin};
use crate::config::{Secret, Settings};
use crate::fleet::Fleet;
use crate::gateway::{AppState, Peer, ShutdownTrigger, shutdown_signal};
use crate::metrics::Metrics;
use crate::store::{Store, StoreError};
use crate::verifier::Verifier;
use crate::webhooks;

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("cannot open the database {path}: {source}")]
    Database {
        path: std::path::PathBuf,
        source: StoreError,
    },
    #[error("{0}")]
    Tls(#[from] tls::TlsError),
    #[error("metrics: {0}")]
    Metrics(#[from] prometheus::Error),
    #[error("server: {0}")]
    Io(#[from] std::io::Error),
}

/// A running server: where it listens, and how to stop it.
pub struct RunningServer {
    pub addr: SocketAddr,
    /// Ends the listener and every live stream.
    shutdown: ShutdownTrigger,
    task: JoinHandle<std::io::Result<()>>,
    store: Store,
    /// The webhook dispatcher, the integrity checks and the metrics listener: their state is
    /// in the database (or nowhere), so stopping them at any point loses nothing.
    background: Vec<JoinHandle<()>>,
    /// Where `/metrics` listens without credentials, when `metrics_bind` is set.
    pub metrics_addr: Option<SocketAddr>,
}

impl RunningServer {
    /// Stops accepting, ends the live streams, lets requests in flight finish, then closes
    /// the database.
    pub async fn stop(self) -> Result<(), ServeError> {
        self.shutdown.trigger();
        for task in &self.background {
            task.abort();
        }
        let served = self.task.await.map_err(std::io::Error::other)?;
        self.store.close().await;
        Ok(served?)
    }
}

/// Opens the database (migrating it), creates the first admin if there is no user, binds
/// `settings.bind` (port 0 picks a free one, for tests) and serves in the background.
pub async fn start(settings: Settings, fleet: Fleet) -> Result<RunningServer, ServeError> {
    let store = Store::open(&settings.database)
        .await
        .map_err(|source| ServeError::Database {
            path: settings.database.clone(),
            source,
        })?;
    ensure_admin(&store, settings.admin_password.as_ref().map(Secret::expose))
        .await
        .map_err(|source| ServeError::Database {
            path: settings.database.clone(),
            source,
        })?;
    let tls = match settings.server.tls_files() {
        Some((cert, key)) => Some(tls::acceptor(cert, key)?),
        None => None,
    };
    let listener = TcpListener::bind(settings.bind)
        .await
        .map_err(|source| ServeError::Bind {
            addr: settings.bind,
            source,
        })?;
    let addr = listener.local_addr()?;
    let fleet = Arc::new(fleet);
    let verifier = Verifier::new(store.clone(), fleet.clone());
    // No run's task outlives its process: mark those left running as interrupted.
    verifier
        .mark_interrupted()
        .await
        .map_err(|source| ServeError::Database {
            path: settings.database.clone(),
            source,
        })?;
    let (shutdown, stopping) = shutdown_signal();
    let state = AppState {
        store: store.clone(),
        settings: Arc::new(settings),
        fleet,
        verifier,
        login_limiter: Arc::new(LoginLimiter::default()),
        tokens: Arc::new(TokenCache::default()),
        metrics: Arc::new(Metrics::new()?),
        shutdown: stopping.clone(),
    };
    // The simulated tables live in memory: put them back where their stored bumps left them.
    state
        .sessions()
        .restore_sim_bumps()
        .await
        .map_err(|source| ServeError::Database {
            path: state.settings.database.clone(),
            source,
        })?;
    let mut background: Vec<JoinHandle<()>> = webhooks::spawn(state.outbox()).into_iter().collect();
    background.push(integrity::spawn_checks(
        store.clone(),
        Duration::from_secs(state.settings.integrity_check_interval_s),
    ));
    let metrics_addr = match state.settings.metrics_bind {
        Some(bind) => {
            let (addr, task) = serve_metrics(bind, state.clone()).await?;
            background.push(task);
            Some(addr)
        }
        None => None,
    };
    let app = make_app(state).into_make_service_with_connect_info::<Peer>();
    let scheme = if tls.is_some() { "https" } else { "http" };
    let task = match tls {
        None => tokio::spawn(async move {
            axum::serve(listener, app)
                .with_graceful_shutdown(stopping.signalled())
                .await
        }),
        Some(acceptor) => {
            let listener = tls::TlsListener::new(listener, acceptor)?;
            tokio::spawn(async move {
                axum::serve(listener, app)
                    .with_graceful_shutdown(stopping.signalled())
                    .await
            })
        }
    };
    tracing::info!(%addr, scheme, "uframe listening");
    Ok(RunningServer {
        addr,
        shutdown,
        task,
        store,
        background,
        metrics_addr,
    })
}

/// The separate metrics listener: `/metrics` alone, without credentials.
async fn serve_metrics(
    bind: SocketAddr,
    state: AppState,
) -> Result<(SocketAddr, JoinHandle<()>), ServeError> {
    let listener = TcpListener::bind(bind)
        .await
        .map_err(|source| ServeError::Bind { addr: bind, source })?;
    let addr = listener.local_addr()?;
    let app = make_metrics_app(state);
    let task = tokio::spawn(async move {
        if let Err(e) = axum::serve(listener, app).await {
            tracing::error!(error = %e, "metrics listener stopped");
        }
    });
    tracing::info!(%addr, "metrics listening");
    Ok((addr, task))
}

/// A plain connection, as the TCP listener accepted it.
impl Connected<IncomingStream<'_, TcpListener>> for Peer {
    fn connect_info(stream: IncomingStream<'_, TcpListener>) -> Self {
        Peer {
            addr: *stream.remote_addr(),
            tls: false,
        }
    }
}
