//! `/api/docs`: an interactive page for the REST API, served from the binary (the line has no
//! internet, so no CDN): it reads `/api/v1/openapi.json`, lists every operation and sends a
//! request with the signed-in session (and its CSRF token) or a pasted Bearer token.

use askama::Template;
use axum::response::Html;

use super::pages::Chrome;
use crate::gateway::CurrentUser;
use crate::gateway::WebResult;

#[derive(Template)]
#[template(path = "api_docs.html")]
struct DocsPage {
    chrome: Chrome,
}

pub async fn page(user: CurrentUser) -> WebResult<Html<String>> {
    Ok(Html(
        DocsPage {
            chrome: Chrome::from(&user),
        }
        .render()?,
    ))
}
