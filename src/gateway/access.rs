//! Who may do what, checked once for the pages and the API: the role a route needs, the CSRF
//! comparison for a signed-in browser, and why a request was refused.

use crate::auth::token_hash;
use crate::failure::{Failure, FailureKind};
use crate::kinds::Role;
use crate::store::StoreError;

/// Why a caller was turned away. Pages send [`AccessError::SignInNeeded`] to the login page;
/// the API answers every variant as a problem.
#[derive(Debug, thiserror::Error)]
pub enum AccessError {
    #[error(
        "send an API token as `Authorization: Bearer <token>` (an admin creates one), or sign in"
    )]
    SignInNeeded,
    /// A route for machines, reached with a browser's login.
    #[error("this route is for machines: send an API token as `Authorization: Bearer <token>`")]
    TokenNeeded,
    #[error("a signed-in browser must send its CSRF token in X-CSRF-Token")]
    CsrfMissing,
    #[error(
        "this form has expired (its security token does not match your session): reload the \
         page and try again"
    )]
    CsrfMismatch,
    #[error("this needs the {needed} role; {name} is signed in as {role}")]
    RoleTooLow {
        needed: Role,
        name: String,
        role: Role,
    },
    #[error("this token has the read scope; this route needs a write token")]
    ReadScope,
    /// The credential could not be looked up.
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl Failure for AccessError {
    fn failure(&self) -> (FailureKind, &'static str) {
        match self {
            AccessError::SignInNeeded | AccessError::TokenNeeded => {
                (FailureKind::Unauthorized, "unauthorized")
            }
            AccessError::CsrfMissing
            | AccessError::CsrfMismatch
            | AccessError::RoleTooLow { .. }
            | AccessError::ReadScope => (FailureKind::Forbidden, "forbidden"),
            AccessError::Store(store) => store.failure(),
        }
    }
}

/// Refuses `name`, who has `role`, unless that is at least `needed`.
pub fn require_role(name: &str, role: Role, needed: Role) -> Result<(), AccessError> {
    if role >= needed {
        Ok(())
    } else {
        Err(AccessError::RoleTooLow {
            needed,
            name: name.to_owned(),
            role,
        })
    }
}

/// Refuses a state-changing request whose CSRF token (`given`, empty when none was sent) is not
/// the login's `expected` one.
pub fn check_csrf(given: &str, expected: &str) -> Result<(), AccessError> {
    if given.is_empty() {
        return Err(AccessError::CsrfMissing);
    }
    // Comparing digests keeps the comparison time independent of the secret.
    if token_hash(given) != token_hash(expected) {
        return Err(AccessError::CsrfMismatch);
    }
    Ok(())
}

/// The least role a route needs, as a type: handlers take `SignedIn<Supervisor>` or
/// `CsrfForm<Form, Admin>`, so the check is in the signature and cannot be forgotten.
pub trait NeedsRole: Send + Sync + 'static {
    const ROLE: Role;
}

/// Any signed-in user (operators are the least role).
pub struct Operator;
/// Supervisors and admins.
pub struct Supervisor;
/// Admins only.
pub struct Admin;

impl NeedsRole for Operator {
    const ROLE: Role = Role::Operator;
}
impl NeedsRole for Supervisor {
    const ROLE: Role = Role::Supervisor;
}
impl NeedsRole for Admin {
    const ROLE: Role = Role::Admin;
}
