//! What every request passes through before a page or an API handler, shared by `web` and
//! `api` (which never import each other): the state, who is calling and what they may do, how
//! the request came (TLS, the client's address), and the map from domain errors to HTTP.

mod access;
mod current_user;
mod error;
mod page_error;
mod shutdown;
mod state;
mod transport;

pub use access::{AccessError, Admin, NeedsRole, Operator, Supervisor, check_csrf, require_role};
pub use current_user::{CSRF_HEADER, CsrfForm, CurrentUser, HasCsrf, LOGIN_COOKIE, SignedIn};
pub use error::{log_refusal, status_of};
pub use page_error::{WebError, WebResult};
pub use shutdown::{Shutdown, ShutdownTrigger, shutdown_signal};
pub use state::AppState;
pub use transport::{Peer, Transport};

/// The one request timeout of pages and API (`server` applies it): long enough for "Move
/// near marker" (pages) and `sim/guide` (API) to finish their motion. No handler runs longer.
pub const REQUEST_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(60);
