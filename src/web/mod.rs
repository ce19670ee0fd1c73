//! HTTP: the axum router, the server's shared state, and starting and stopping the server.
//! Handlers stay thin: they parse the request, call `session` (the domain), and render.

mod admin_tokens;
mod api_docs;
mod drawing;
mod error;
mod health;
mod home;
mod layouts;
mod live;
mod login;
mod pages;
mod review;
mod robots;
mod static_files;
mod verification;
mod wizard;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::routing::{get, post};
use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::TraceLayer;

use crate::api;
use crate::auth::{LoginLimiter, ensure_admin};
use crate::config::Settings;
use crate::fleet::Fleet;
use crate::session;
use crate::store::{Store, StoreError};

pub use error::{WebError, WebResult};

/// Forms are small; anything bigger is refused before it is read.
const BODY_LIMIT_BYTES: usize = 64 * 1024;
/// Long enough for "Move near marker" to finish its motion.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(60);

/// What every handler shares; cheap to clone.
#[derive(Clone)]
pub struct AppState {
    pub store: Store,
    pub settings: Arc<Settings>,
    pub fleet: Arc<Fleet>,
    pub login_limiter: Arc<LoginLimiter>,
    pub metrics: Arc<api::Metrics>,
    pub verifier: crate::verification::Verifier,
}

impl AppState {
    pub fn sessions(&self) -> session::Context<'_> {
        session::Context {
            store: &self.store,
            settings: &self.settings,
            fleet: &self.fleet,
        }
    }
}

pub fn router(state: AppState) -> Router {
    // Server-sent events stay open for as long as the page does: no request timeout there.
    let live = Router::new()
        .route("/robots/{name}/live", get(live::tcp_events))
        .merge(verification::live());
    let pages = Router::new()
        .route("/", get(home::page))
        .route("/login", get(login::page).post(login::submit))
        .route("/logout", post(login::logout))
        .route("/wizard/new", get(wizard::start::page))
        .route("/wizard", post(wizard::start::submit))
        .route("/wizard/{id}", get(wizard::resume))
        .route(
            "/wizard/{id}/placement",
            get(wizard::placement::page).post(wizard::placement::confirm),
        )
        .route(
            "/wizard/{id}/capture",
            get(wizard::capture::page).post(wizard::capture::capture),
        )
        .route("/wizard/{id}/guide", post(wizard::capture::guide))
        .route("/wizard/{id}/move", post(wizard::capture::move_near))
        .route("/wizard/{id}/finish", post(wizard::capture::finish))
        .route("/wizard/{id}/result", get(wizard::result::page))
        .route("/wizard/{id}/recapture", post(wizard::result::recapture))
        .route("/wizard/{id}/accept", post(wizard::result::accept))
        .route("/wizard/{id}/discard", post(wizard::result::discard))
        .route("/wizard/{id}/done", get(wizard::result::done))
        .merge(verification::pages())
        .route("/layouts", get(layouts::page).post(layouts::create))
        .route(
            "/admin/tokens",
            get(admin_tokens::page).post(admin_tokens::create),
        )
        .route("/admin/tokens/{id}/revoke", post(admin_tokens::revoke))
        .route("/api/docs", get(api_docs::page))
        .route("/healthz", get(health::healthz))
        .route("/metrics", get(api::metrics::guarded))
        .route("/static/{*file}", get(static_files::serve))
        .layer(TimeoutLayer::with_status_code(
            axum::http::StatusCode::REQUEST_TIMEOUT,
            REQUEST_TIMEOUT,
        ));
    // The API has its own body limit, whose refusal is a problem+json 413.
    let web = pages
        .merge(review::routes())
        .merge(live)
        .layer(RequestBodyLimitLayer::new(BODY_LIMIT_BYTES));
    web.merge(api::router(&state))
        .fallback(|| async { WebError::NotFound("there is no such page".into()) })
        .route_layer(axum::middleware::from_fn_with_state(
            state.clone(),
            api::metrics::track,
        ))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}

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
    #[error("metrics: {0}")]
    Metrics(#[from] prometheus::Error),
    #[error("server: {0}")]
    Io(#[from] std::io::Error),
}

/// A running server: where it listens, and how to stop it.
pub struct RunningServer {
    pub addr: SocketAddr,
    shutdown: oneshot::Sender<()>,
    task: JoinHandle<std::io::Result<()>>,
    store: Store,
    /// The webhook dispatcher and the metrics listener: their state is in the database, so
    /// stopping them at any point loses nothing.
    background: Vec<JoinHandle<()>>,
    /// Where `/metrics` listens without credentials, when `metrics_bind` is set.
    pub metrics_addr: Option<SocketAddr>,
}

impl RunningServer {
    /// Stops accepting, lets requests in flight finish, then closes the database.
    pub async fn stop(self) -> Result<(), ServeError> {
        let _ = self.shutdown.send(());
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
    ensure_admin(&store, settings.admin_password.as_deref())
        .await
        .map_err(|source| ServeError::Database {
            path: settings.database.clone(),
            source,
        })?;
    let listener = TcpListener::bind(settings.bind)
        .await
        .map_err(|source| ServeError::Bind {
            addr: settings.bind,
            source,
        })?;
    let addr = listener.local_addr()?;
    let fleet = Arc::new(fleet);
    let verifier = crate::verification::Verifier::new(store.clone(), fleet.clone());
    // No run's task outlives its process: mark those left running as interrupted.
    verifier
        .mark_interrupted()
        .await
        .map_err(|source| ServeError::Database {
            path: settings.database.clone(),
            source,
        })?;
    let state = AppState {
        store: store.clone(),
        settings: Arc::new(settings),
        fleet,
        verifier,
        login_limiter: Arc::new(LoginLimiter::default()),
        metrics: Arc::new(api::Metrics::new()?),
    };
    let mut background: Vec<JoinHandle<()>> =
        api::webhooks::spawn(state.clone()).into_iter().collect();
    let metrics_addr = match state.settings.metrics_bind {
        Some(bind) => {
            let (addr, task) = serve_metrics(bind, state.clone()).await?;
            background.push(task);
            Some(addr)
        }
        None => None,
    };
    let app = router(state).into_make_service_with_connect_info::<SocketAddr>();
    let (shutdown, stopped) = oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = stopped.await;
            })
            .await
    });
    tracing::info!(%addr, "uframe listening");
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
    let app = Router::new()
        .route("/metrics", get(api::metrics::open))
        .with_state(state);
    let task = tokio::spawn(async move {
        if let Err(e) = axum::serve(listener, app).await {
            tracing::error!(error = %e, "metrics listener stopped");
        }
    });
    tracing::info!(%addr, "metrics listening");
    Ok((addr, task))
}
