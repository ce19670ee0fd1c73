//! The operator's and the supervisor's pages: the wizard, verification runs, supervisor
//! reviews, layouts, tokens, live updates (server-sent events) and the embedded static files.
//! Handlers stay thin: they parse the request, call the domain, and render.

mod admin_tokens;
mod api_docs;
mod check;
mod drawing;
mod health;
mod home;
mod layouts;
mod live;
mod login;
mod pages;
mod robots;
pub(crate) mod static_files;
mod supervisor;
mod verification;
mod wizard;

use axum::Router;
use axum::http::{HeaderValue, header};
use axum::routing::{get, post};
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::set_header::SetResponseHeaderLayer;

use crate::gateway::{AppState, WebError};

/// Forms are small; anything bigger is refused before it is read.
const BODY_LIMIT_BYTES: usize = 64 * 1024;

/// Every page route; unknown paths get the "no such page" page. The request timeout and the
/// security headers come from the server's middleware stack.
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/", get(home::page))
        .route("/login", get(login::page).post(login::submit))
        .route("/logout", post(login::logout))
        .merge(wizard_routes())
        .merge(verification::pages())
        .merge(check::pages())
        .route("/layouts", get(layouts::page).post(layouts::create))
        .route(
            "/admin/tokens",
            get(admin_tokens::page).post(admin_tokens::create),
        )
        .route("/admin/tokens/{id}/revoke", post(admin_tokens::revoke))
        .route("/api/docs", get(api_docs::page))
        .route("/livez", get(health::livez))
        .route("/healthz", get(health::healthz))
        .route("/static/{*file}", get(static_files::serve))
        .route("/robots/{name}/live", get(live::tcp_events))
        .merge(verification::live())
        .merge(supervisor::routes())
        .layer(RequestBodyLimitLayer::new(BODY_LIMIT_BYTES))
        .fallback(|| async { WebError::not_found("there is no such page") })
}

/// The wizard's screens are never kept by the browser: Back or a second visit always fetches
/// the session as it is now, not a copy that would let an old screen post again.
fn wizard_routes() -> Router<AppState> {
    Router::new()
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
        .route(
            "/wizard/{id}/landmarks",
            get(wizard::landmarks::page).post(wizard::landmarks::capture),
        )
        .route(
            "/wizard/{id}/camera-approach",
            post(wizard::landmarks::approach),
        )
        .route("/wizard/{id}/camera-guide", post(wizard::landmarks::guide))
        .route("/wizard/{id}/markers", post(wizard::add_marker::add))
        .route("/wizard/{id}/guide", post(wizard::capture::guide))
        .route("/wizard/{id}/move", post(wizard::capture::move_near))
        .route("/wizard/{id}/finish", post(wizard::capture::finish))
        .route("/wizard/{id}/result", get(wizard::result::page))
        .route("/wizard/{id}/recapture", post(wizard::result::recapture))
        .route("/wizard/{id}/accept", post(wizard::result::accept))
        .route(
            "/wizard/{id}/discard",
            get(wizard::result::confirm_discard).post(wizard::result::discard),
        )
        .route("/wizard/{id}/done", get(wizard::result::done))
        .layer(SetResponseHeaderLayer::overriding(
            header::CACHE_CONTROL,
            HeaderValue::from_static("no-store"),
        ))
}
