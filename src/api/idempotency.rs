//! `Idempotency-Key` on POSTs: the first answer to a key is stored with the route, the
//! caller's credential and a hash of the body, and a retry with the same key gets that answer
//! again (marked `Idempotent-Replayed: true`) without running the request twice, so a MES that
//! retries after a timeout never captures twice. A key reused for another body is a 422; a
//! retry while the first request still runs is a 409. Server faults (5xx) are not kept, so
//! they can be retried; nor is a request that ended without an answer (the client went away,
//! the timeout cut it: [`Claim`] frees its key), nor one whose process died (its claim lapses
//! after a lease of twice the request timeout, longer than any handler runs). The credential
//! is checked before anything is claimed or replayed, so a token revoked (or a browser session
//! ended) since the first answer gets a 401, never the stored answer.

use axum::body::{Body, to_bytes};
use axum::extract::{FromRequestParts, Request, State};
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};

use super::BODY_LIMIT_BYTES;
use super::auth::{Caller, credential_hash};
use super::error::ApiError;
use crate::gateway::{AppState, REQUEST_TIMEOUT};
use crate::store::{IdempotencyClaim, Store, StoreResult, StoredResponse};

pub const HEADER: &str = "idempotency-key";
const REPLAYED: &str = "idempotent-replayed";
/// Longer keys are refused; a UUID is 36 characters.
pub const MAX_KEY_LEN: usize = 255;
/// A key is visible ASCII, no spaces: what the OpenAPI document says and [`valid_key`] checks.
pub const KEY_PATTERN: &str = "^[!-~]+$";

/// How long a claim without an answer holds its key: twice the request timeout, so a
/// request still running is never taken over.
fn lease() -> chrono::Duration {
    chrono::Duration::from_std(REQUEST_TIMEOUT * 2).unwrap_or(chrono::Duration::MAX)
}

/// A claimed key until its answer is kept. Dropped before that (the request's task ended
/// without an answer), it frees the key, so a retry runs again instead of getting a 409.
struct Claim {
    store: Store,
    id: i64,
    settled: bool,
}

impl Claim {
    /// Keeps the answer for retries; on failure the key is freed when the claim drops.
    async fn keep(mut self, response: &StoredResponse) -> StoreResult<()> {
        self.store.finish_idempotent(self.id, response).await?;
        self.settled = true;
        Ok(())
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        if self.settled {
            return;
        }
        let (store, id) = (self.store.clone(), self.id);
        if let Ok(runtime) = tokio::runtime::Handle::try_current() {
            runtime.spawn(async move {
                if let Err(e) = store.release_idempotency_key(id).await {
                    tracing::warn!(error = %e, "an idempotency key stays claimed until its lease");
                }
            });
        }
    }
}

pub async fn layer(State(state): State<AppState>, request: Request, next: Next) -> Response {
    match run(&state, request, next).await {
        Ok(response) | Err(response) => response,
    }
}

async fn run(state: &AppState, request: Request, next: Next) -> Result<Response, Response> {
    let key = request
        .headers()
        .get(HEADER)
        .map(|v| v.to_str().map(str::to_owned));
    let principal = credential_hash(request.headers());
    let (Some(key), Some(principal), Method::POST) = (key, principal, request.method().clone())
    else {
        // No key, or no credential (the handler answers 401): nothing to remember.
        return Ok(next.run(request).await);
    };
    let key = key.ok().filter(|k| valid_key(k)).ok_or_else(|| {
        ApiError::bad_request(
            "invalid_idempotency_key",
            format!(
                "Idempotency-Key must be 1 to {MAX_KEY_LEN} visible ASCII characters, \
                 without spaces (a UUID will do)"
            ),
        )
        .into_response()
    })?;
    let route = format!("POST {}", request.uri().path());
    let (mut parts, body) = request.into_parts();
    let caller = Caller::from_request_parts(&mut parts, state)
        .await
        .map_err(IntoResponse::into_response)?;
    // The handler's extractor takes this one instead of looking the credential up again.
    parts.extensions.insert(caller);
    let bytes = to_bytes(body, BODY_LIMIT_BYTES)
        .await
        .map_err(|_| ApiError::too_large(BODY_LIMIT_BYTES).into_response())?;
    let request_hash = hex::encode(Sha256::digest(&bytes));
    let claim = state
        .store
        .claim_idempotency_key(&principal, &key, &route, &request_hash, lease())
        .await
        .map_err(|e| ApiError::from(e).into_response())?;
    let claim = match claim {
        IdempotencyClaim::New(id) => Claim {
            store: state.store.clone(),
            id,
            settled: false,
        },
        IdempotencyClaim::Done(stored) => return Ok(replay(stored)),
        IdempotencyClaim::InFlight => {
            return Err(ApiError::new(
                StatusCode::CONFLICT,
                "idempotency_in_flight",
                "a request with this Idempotency-Key is still running; retry in a moment",
            )
            .into_response());
        }
        IdempotencyClaim::Mismatch => {
            return Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "idempotency_key_reused",
                "this Idempotency-Key was used for a different request body; use a new key",
            )
            .into_response());
        }
    };
    let response = next
        .run(Request::from_parts(parts, Body::from(bytes)))
        .await;
    let (parts, body) = response.into_parts();
    let body = to_bytes(body, usize::MAX)
        .await
        .map_err(|e| ApiError::internal(e).into_response())?;
    let stored = StoredResponse {
        status: parts.status.as_u16(),
        content_type: parts
            .headers
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .map(str::to_owned),
        body: body.to_vec(),
    };
    // A server fault is not kept: dropping the claim frees the key.
    if !parts.status.is_server_error()
        && let Err(e) = claim.keep(&stored).await
    {
        tracing::error!(error = %e, "could not keep the idempotent response");
    }
    Ok(Response::from_parts(parts, Body::from(body)))
}

/// 1 to [`MAX_KEY_LEN`] visible ASCII characters, as [`KEY_PATTERN`] says.
fn valid_key(key: &str) -> bool {
    (1..=MAX_KEY_LEN).contains(&key.len()) && key.bytes().all(|b| b.is_ascii_graphic())
}

fn replay(stored: StoredResponse) -> Response {
    let status = StatusCode::from_u16(stored.status).unwrap_or(StatusCode::OK);
    let mut response = (status, stored.body).into_response();
    let headers = response.headers_mut();
    if let Some(value) = stored
        .content_type
        .and_then(|ct| HeaderValue::from_str(&ct).ok())
    {
        headers.insert(header::CONTENT_TYPE, value);
    }
    headers.insert(REPLAYED, HeaderValue::from_static("true"));
    response
}
