//! The vocabulary that is stored: roles, token scopes, the steps and statuses of a calibration
//! session, where a capture came from, and the one time type. A leaf module: the store and the domain both use it, and
//! it uses neither.

mod role;
mod session;
mod timestamp;
mod token_scope;

pub use role::Role;
pub use session::{CaptureSource, ChangeKind, SessionStatus, Step};
pub use timestamp::{Timestamp, TimestampError};
pub use token_scope::TokenScope;
