//! REST API v1 (issue 5) under `/api/v1`: JSON in and out, on the same `session` domain and
//! `contract` documents as the wizard and the CLI. Every route is registered through
//! utoipa-axum's `routes!`, which takes the path and method from the handler's
//! `#[utoipa::path]`, so a route cannot exist without its OpenAPI description; the document
//! is served at `/api/v1/openapi.json`.
//!
//! Errors are RFC 9457 problem documents (`error.rs`); credentials are API tokens or the
//! browser's session (`auth.rs`); POSTs honour `Idempotency-Key` (`idempotency.rs`); frame
//! reads carry ETags (`etag.rs`).

mod auth;
mod catalog;
mod checks;
mod compute;
mod deliveries;
mod error;
mod etag;
mod frames;
mod idempotency;
mod json;
mod landmark_captures;
mod metrics;
mod path;
mod query;
mod session_markers;
mod session_view;
mod sessions;
mod shared_contract;
mod sim_bumps;
mod station_targets;
mod stats;
mod verifications;

use std::sync::Arc;

use axum::extract::DefaultBodyLimit;
use axum::http::{StatusCode, header};
use axum::response::IntoResponse;
use axum::{Extension, Router};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{OpenApi as OpenApiDoc, ServerBuilder};
use utoipa::{Modify, OpenApi};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

pub use error::{ApiError, ApiResult, PROBLEM_BASE, Problem};

use crate::gateway::AppState;

pub const PREFIX: &str = "/api/v1";
/// API bodies are JSON documents of at most a few thousand points.
pub const BODY_LIMIT_BYTES: usize = 256 * 1024;

#[derive(OpenApi)]
#[openapi(
    info(
        title = "uframe REST API",
        version = "1",
        description = "User-frame calibration for cobots. Frames follow P_robot = M · P_user, \
            lengths in mm. Errors are RFC 9457 problem documents whose `type` is \
            https://uframe.dev/problems/<code>. Send `Authorization: Bearer <token>`; \
            POSTs accept `Idempotency-Key`; frame reads answer 304 to a matching \
            `If-None-Match`. Outside this API and open: `/livez` (liveness, 200 `ok`, no \
            database) and `/healthz` (readiness: the database and each robot's connection)."
    ),
    modifiers(&Security),
    tags(
        (name = "compute", description = "The CLI's solve, convert and repeatability documents"),
        (name = "catalog", description = "Robots, stations and layouts"),
        (name = "sessions", description = "Calibration sessions: the headless wizard"),
        (name = "frames", description = "Accepted frame versions"),
        (name = "verification", description = "ISO 9283 verification and reference runs"),
        (name = "stats", description = "The supervisor's figures: calibration times, drift"),
        (name = "webhooks", description = "The webhook outbox"),
        (name = "meta", description = "This document"),
    )
)]
struct ApiDoc;

struct Security;

impl Modify for Security {
    fn modify(&self, doc: &mut OpenApiDoc) {
        let components = doc.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
        doc.servers = Some(vec![ServerBuilder::new().url("/").build()]);
    }
}

/// The API's routes with their OpenAPI description, paths relative to [`PREFIX`].
fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(compute::solve))
        .routes(routes!(compute::solve_landmarks))
        .routes(routes!(compute::convert))
        .routes(routes!(compute::repeatability))
        .routes(routes!(catalog::robots))
        .routes(routes!(catalog::stations))
        .routes(routes!(station_targets::get, station_targets::set))
        .routes(routes!(catalog::layouts))
        .routes(routes!(catalog::forecast))
        .routes(routes!(sessions::create, sessions::list))
        .routes(routes!(sessions::get))
        .routes(routes!(sessions::capture))
        .routes(routes!(sessions::sim_guide))
        .routes(routes!(session_markers::add))
        .routes(routes!(landmark_captures::capture))
        .routes(routes!(landmark_captures::sim_camera_guide))
        .routes(routes!(sessions::solve))
        .routes(routes!(sessions::accept))
        .routes(routes!(sessions::discard))
        .routes(routes!(frames::list))
        .routes(routes!(frames::get))
        .routes(routes!(frames::versions))
        .routes(routes!(frames::transform))
        .routes(routes!(frames::surface))
        .routes(routes!(checks::create, checks::list))
        .routes(routes!(checks::sim_guide))
        .routes(routes!(sim_bumps::create, sim_bumps::list))
        .routes(routes!(verifications::start_frame))
        .routes(routes!(verifications::start_reference))
        .routes(routes!(verifications::get))
        .routes(routes!(stats::times))
        .routes(routes!(stats::methods))
        .routes(routes!(stats::drift))
        .routes(routes!(deliveries::list))
        .routes(routes!(openapi_json))
}

/// The OpenAPI 3.1 document of every route, with full paths.
pub fn openapi() -> OpenApiDoc {
    let (_, doc) = routes_and_document();
    doc
}

/// The routes and their document, completed with what every operation can answer.
fn routes_and_document() -> (Router<AppState>, OpenApiDoc) {
    let (api, doc) = routes().split_for_parts();
    let mut doc = ApiDoc::openapi().nest(PREFIX, doc);
    shared_contract::complete(&mut doc);
    (api, doc)
}

/// The API router, nested under [`PREFIX`]; unknown paths and methods answer problem+json.
pub fn router(state: &AppState) -> Router<AppState> {
    let (api, doc) = routes_and_document();
    let json = doc.to_pretty_json().unwrap_or_default();
    let api = api
        .fallback(|| async { ApiError::not_found("there is no such API route") })
        .method_not_allowed_fallback(|| async {
            ApiError::new(
                StatusCode::METHOD_NOT_ALLOWED,
                "method_not_allowed",
                "this route does not take that method",
            )
        })
        .route_layer(axum::middleware::from_fn_with_state(
            state.clone(),
            idempotency::layer,
        ))
        .layer(Extension(Arc::new(json)))
        .layer(DefaultBodyLimit::max(BODY_LIMIT_BYTES));
    Router::new()
        .nest(PREFIX, api)
        .route("/metrics", axum::routing::get(metrics::guarded))
}

/// `/metrics` alone and without credentials, for the separate `metrics_bind` listener.
pub fn open_metrics_router() -> Router<AppState> {
    Router::new().route("/metrics", axum::routing::get(metrics::open))
}

/// This document (open: no credentials needed).
#[utoipa::path(get, path = "/openapi.json", tag = "meta",
    responses((status = 200, description = "The OpenAPI 3.1 document", content_type = "application/json")))]
async fn openapi_json(Extension(json): Extension<Arc<String>>) -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "application/json")],
        (*json).clone(),
    )
}
