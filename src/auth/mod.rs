//! Who may do what: roles, argon2 hashing of passwords and PINs, session tokens, the login
//! rate limit and the `CurrentUser` extractor that every page and action goes through.

mod api_token;
mod argon2_threads;
mod bootstrap;

mod rate_limit;

mod secrets;
mod sign_in;
mod token_cache;

pub use api_token::{IssuedToken, TokenError, issue_api_token, revoke_api_token};
pub use bootstrap::ensure_admin;

pub use crate::kinds::{Role, TokenScope};
pub use rate_limit::{LoginLimiter, LoginRefusal};
pub use secrets::{
    HashError, hash_secret, hash_secret_async, is_valid_pin, random_token, token_hash,
    verify_secret,
};
pub use sign_in::check_sign_in;
pub use token_cache::TokenCache;
