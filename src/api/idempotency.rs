//! `Idempotency-Key` on POSTs: the first answer to a key is stored with the route, the
//! caller's credential and a hash of the body, and a retry with the same key gets that answer
//! again (marked `Idempotent-Replayed: true`) without running the request twice, so a MES that
//! retries after a timeout never captures twice. A key reused for another body is a 422; a
//! retry while the first request still runs is a 409. Server faults (5xx) are not kept, so
//! they can be retried. The credential is checked before anything is claimed or replayed, so
//! a token revoked (or a browser session ended) since the first answer gets a 401, never
//! the stored answer.

use axum::body::{Body, to_bytes};
use axum::extract::{FromRequestParts, Request, State};
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};

use super::BODY_LIMIT_BYTES;
use super::auth::{Caller, credential_hash};
use super::error::ApiError;
use crate::gateway::AppState;
use crate::store::{IdempotencyClaim, StoredResponse};

pub const HEADER: &str = "idempotency-key";
const REPLAYED: &str = "idempotent-replayed";
/// Longer keys are refused; a UUID is 36 characters.
const MAX_KEY_LEN: usize = 255;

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
    let key = key
        .ok()
        .filter(|k| !k.is_empty() && k.len() <= MAX_KEY_LEN)
        .ok_or_else(|| {
            ApiError::bad_request(
                "invalid_idempotency_key",
                format!("Idempotency-Key must be 1 to {MAX_KEY_LEN} visible ASCII characters"),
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
        .claim_idempotency_key(&principal, &key, &route, &request_hash)
        .await
        .map_err(|e| ApiError::from(e).into_response())?;
    let id = match claim {
        IdempotencyClaim::New(id) => id,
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
    let body = match to_bytes(body, usize::MAX).await {
        Ok(body) => body,
        Err(e) => {
            let _ = state.store.release_idempotency_key(id).await;
            return Err(ApiError::internal(e).into_response());
        }
    };
    let stored = StoredResponse {
        status: parts.status.as_u16(),
        content_type: parts
            .headers
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .map(str::to_owned),
        body: body.to_vec(),
    };
    let kept = if parts.status.is_server_error() {
        state.store.release_idempotency_key(id).await
    } else {
        state.store.finish_idempotent(id, &stored).await
    };
    if let Err(e) = kept {
        tracing::error!(error = %e, "could not keep the idempotent response");
    }
    Ok(Response::from_parts(parts, Body::from(body)))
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
