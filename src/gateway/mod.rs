//! What every request passes through before a page or an API handler, shared by `web` and
//! `api` (which never import each other): the state, who is calling, and the map from domain
//! errors to HTTP.

mod current_user;
mod page_error;
mod state;

pub use current_user::{CsrfForm, CurrentUser, HasCsrf, LOGIN_COOKIE};
pub use page_error::{WebError, WebResult};
pub use state::AppState;
