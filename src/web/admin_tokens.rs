//! The admin's API token page: every token (revoked ones stay listed), a form to create one
//! (its value is shown once, on the page that answers the form) and revoke buttons.

use askama::Template;
use axum::extract::{Path, State};
use axum::response::{Html, Redirect};
use serde::Deserialize;

use super::pages::Chrome;
use super::wizard::ActionForm;
use crate::auth::{issue_api_token, revoke_api_token};
use crate::gateway::{Admin, CsrfForm, CurrentUser, HasCsrf, SignedIn};
use crate::gateway::{AppState, WebResult};
use crate::kinds::TokenScope;
use crate::store::ApiToken;

#[derive(Template)]
#[template(path = "admin_tokens.html")]
struct TokensPage {
    chrome: Chrome,
    tokens: Vec<ApiToken>,
    /// The token just created: (name, value), shown this once.
    created: Option<(String, String)>,
}

#[derive(Deserialize)]
pub struct CreateForm {
    csrf: String,
    name: String,
    scope: TokenScope,
}

impl HasCsrf for CreateForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

async fn render(
    state: &AppState,
    user: &CurrentUser,
    created: Option<(String, String)>,
) -> WebResult<Html<String>> {
    let tokens = state.store.api_tokens().await?;
    Ok(Html(
        TokensPage {
            chrome: Chrome::from(user),
            tokens,
            created,
        }
        .render()?,
    ))
}

pub async fn page(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Admin>,
) -> WebResult<Html<String>> {
    render(&state, &user, None).await
}

pub async fn create(
    State(state): State<AppState>,
    CsrfForm { user, form, .. }: CsrfForm<CreateForm, Admin>,
) -> WebResult<Html<String>> {
    let issued = issue_api_token(&state.store, &form.name, form.scope, user.id).await?;
    render(
        &state,
        &user,
        Some((form.name.trim().to_owned(), issued.token)),
    )
    .await
}

pub async fn revoke(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { .. }: CsrfForm<ActionForm, Admin>,
) -> WebResult<Redirect> {
    revoke_api_token(&state.store, &state.tokens, id).await?;
    Ok(Redirect::to("/admin/tokens"))
}
