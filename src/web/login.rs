//! Sign in with a password, or (for users who have one) a 4–8 digit PIN; sign out.
//! The login form is protected by a double-submit token: a random cookie that the form must
//! repeat, since there is no session yet to hold a CSRF token.

use askama::Template;
use axum::Form;
use axum::extract::State;
use axum::http::{HeaderValue, header};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum_extra::extract::cookie::{Cookie, CookieJar, SameSite};
use serde::Deserialize;

use crate::auth::{check_sign_in, random_token, token_hash};
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{CsrfForm, HasCsrf, LOGIN_COOKIE, Transport};

/// The cookie that holds the login form's token before anybody is signed in.
const LOGIN_FORM_COOKIE: &str = "uframe_login";
/// A shift and a bit: operators sign in once per shift.
const SESSION_HOURS: i64 = 12;

#[derive(Template)]
#[template(path = "login.html")]
struct LoginPage {
    login_token: String,
    name: String,
    error: Option<String>,
}

/// `Secure` whenever the browser came over TLS, so it never sends the cookie in clear; on
/// plain HTTP it cannot be (the browser would drop it), which the README names as the risk.
fn cookie(name: &'static str, value: String, transport: Transport) -> Cookie<'static> {
    Cookie::build((name, value))
        .http_only(true)
        .same_site(SameSite::Strict)
        .secure(transport.secure)
        .path("/")
        .build()
}

fn render(
    transport: Transport,
    jar: CookieJar,
    name: String,
    error: Option<String>,
    status: axum::http::StatusCode,
) -> WebResult<Response> {
    let login_token = random_token();
    let page = LoginPage {
        login_token: login_token.clone(),
        name,
        error,
    };
    let html = page.render()?;
    Ok((
        status,
        jar.add(cookie(LOGIN_FORM_COOKIE, login_token, transport)),
        Html(html),
    )
        .into_response())
}

pub async fn page(transport: Transport, jar: CookieJar) -> WebResult<Response> {
    render(
        transport,
        jar,
        String::new(),
        None,
        axum::http::StatusCode::OK,
    )
}

#[derive(Deserialize)]
pub struct LoginForm {
    login_token: String,
    name: String,
    /// The password, or the PIN.
    secret: String,
}

pub async fn submit(
    State(state): State<AppState>,
    transport: Transport,
    jar: CookieJar,
    Form(form): Form<LoginForm>,
) -> WebResult<Response> {
    let expected = jar.get(LOGIN_FORM_COOKIE).map(|c| token_hash(c.value()));
    if expected != Some(token_hash(&form.login_token)) {
        return render(
            transport,
            jar,
            form.name,
            Some("The sign-in form expired; please try again.".into()),
            axum::http::StatusCode::FORBIDDEN,
        );
    }
    let name = form.name.trim().to_owned();
    if let Err(refused) = state.login_limiter.allow(&name, transport.client) {
        // Whole seconds, rounded up: never "try again" before the attempt would count.
        let seconds =
            refused.retry_after.as_secs() + u64::from(refused.retry_after.subsec_nanos() > 0);
        let mut page = render(
            transport,
            jar,
            name,
            Some(format!(
                "{}: wait {seconds} s, then try again.",
                refused.reason
            )),
            axum::http::StatusCode::TOO_MANY_REQUESTS,
        )?;
        page.headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from(seconds));
        return Ok(page);
    }
    let user = state.store.user_by_name(&name).await?;
    let verified = check_sign_in(user.as_ref(), form.secret).await;
    let Some(user) = user.filter(|_| verified) else {
        return render(
            transport,
            jar,
            name,
            Some("Name or password is wrong.".into()),
            axum::http::StatusCode::UNAUTHORIZED,
        );
    };
    let token = random_token();
    state
        .store
        .create_login(
            &token_hash(&token),
            user.id,
            &random_token(),
            chrono::Duration::hours(SESSION_HOURS),
        )
        .await?;
    tracing::info!(user = %user.name, "signed in");
    let jar = jar
        .remove(Cookie::build(LOGIN_FORM_COOKIE).path("/"))
        .add(cookie(LOGIN_COOKIE, token, transport));
    Ok((jar, Redirect::to("/")).into_response())
}

#[derive(Deserialize)]
pub struct PlainForm {
    pub csrf: String,
}

impl HasCsrf for PlainForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn logout(
    State(state): State<AppState>,
    jar: CookieJar,
    CsrfForm { user, .. }: CsrfForm<PlainForm>,
) -> Result<impl IntoResponse, WebError> {
    if let Some(token) = jar.get(LOGIN_COOKIE) {
        state.store.delete_login(&token_hash(token.value())).await?;
    }
    tracing::info!(user = %user.name, "signed out");
    Ok((
        jar.remove(Cookie::build(LOGIN_COOKIE).path("/")),
        Redirect::to("/login"),
    ))
}
