//! CSS, JavaScript and icons, compiled into the binary: the line has no internet, and the
//! database stays the only file uframe needs. Each file has a strong ETag, its content hash
//! computed once, and pages link it as `/static/<file>?v=<hash>` ([`asset_url`]): that URL
//! never names other content, so a tablet keeps it for a year and asks again only after an
//! upgrade; without the version a browser revalidates and gets 304.

use std::sync::LazyLock;

use axum::extract::{Path, Query};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::gateway::WebError;

const FILES: &[(&str, &str, &str)] = &[
    (
        "app.css",
        "text/css; charset=utf-8",
        include_str!("../../static/app.css"),
    ),
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../../static/app.js"),
    ),
    (
        "api-docs.js",
        "text/javascript; charset=utf-8",
        include_str!("../../static/api-docs.js"),
    ),
    (
        "icon.svg",
        "image/svg+xml",
        include_str!("../../static/icon.svg"),
    ),
];

/// A versioned URL names one content for good.
const IMMUTABLE: &str = "public, max-age=31536000, immutable";
/// An unversioned URL may change with an upgrade: keep it, but ask (cheaply) every time.
const REVALIDATE: &str = "no-cache";

struct Asset {
    name: &'static str,
    mime: &'static str,
    body: &'static str,
    /// The first 16 bytes of the SHA-256 of the body, hex.
    hash: String,
    /// `"<hash>"`: a strong validator.
    etag: HeaderValue,
    /// `/static/<name>?v=<hash>`.
    url: String,
}

static ASSETS: LazyLock<Vec<Asset>> = LazyLock::new(|| {
    FILES
        .iter()
        .filter_map(|&(name, mime, body)| {
            let hash = hex::encode(&Sha256::digest(body.as_bytes())[..16]);
            let etag = HeaderValue::from_str(&format!("\"{hash}\"")).ok()?;
            let url = format!("/static/{name}?v={hash}");
            Some(Asset {
                name,
                mime,
                body,
                hash,
                etag,
                url,
            })
        })
        .collect()
});

/// The versioned URL of a static file, for templates:
/// `{{ crate::web::static_files::asset_url("app.css") }}`.
pub fn asset_url(name: &str) -> &'static str {
    ASSETS
        .iter()
        .find(|asset| asset.name == name)
        .map_or("/static/unknown-file", |asset| asset.url.as_str())
}

#[derive(Deserialize)]
pub struct Version {
    v: Option<String>,
}

pub async fn serve(
    Path(file): Path<String>,
    Query(version): Query<Version>,
    request: HeaderMap,
) -> Result<Response, WebError> {
    let asset = ASSETS
        .iter()
        .find(|asset| asset.name == file)
        .ok_or_else(|| WebError::not_found(format!("no static file {file}")))?;
    let cache = if version.v.as_deref() == Some(asset.hash.as_str()) {
        IMMUTABLE
    } else {
        REVALIDATE
    };
    let headers = [
        (header::ETAG, asset.etag.clone()),
        (header::CACHE_CONTROL, HeaderValue::from_static(cache)),
    ];
    if names_etag(&request, &asset.etag) {
        return Ok((StatusCode::NOT_MODIFIED, headers).into_response());
    }
    Ok((headers, [(header::CONTENT_TYPE, asset.mime)], asset.body).into_response())
}

/// Whether `If-None-Match` lists this ETag (or `*`).
fn names_etag(request: &HeaderMap, etag: &HeaderValue) -> bool {
    let Ok(etag) = etag.to_str() else {
        return false;
    };
    request
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(|t| t.trim().trim_start_matches("W/"))
        .any(|t| t == etag || t == "*")
}
