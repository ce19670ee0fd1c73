//! The state every handler of the pages and the API shares.

use std::sync::Arc;

use super::Shutdown;
use crate::auth::{LoginLimiter, TokenCache};
use crate::config::Settings;
use crate::fleet::Fleet;
use crate::metrics::Metrics;
use crate::session;
use crate::store::Store;
use crate::verifier::Verifier;
use crate::webhooks::Outbox;

/// What every handler shares; cheap to clone.
#[derive(Clone)]
pub struct AppState {
    pub store: Store,
    pub settings: Arc<Settings>,
    pub fleet: Arc<Fleet>,
    pub login_limiter: Arc<LoginLimiter>,
    /// API tokens verified recently; revoking one forgets it here.
    pub tokens: Arc<TokenCache>,
    pub metrics: Arc<Metrics>,
    pub verifier: Verifier,
    /// Ends the live streams when the server stops.
    pub shutdown: Shutdown,
}

impl AppState {
    /// The calibration session domain on this state.
    pub fn sessions(&self) -> session::Context<'_> {
        session::Context {
            store: &self.store,
            settings: &self.settings,
            fleet: &self.fleet,
        }
    }

    /// What the webhook dispatcher works on.
    pub fn outbox(&self) -> Outbox {
        Outbox {
            store: self.store.clone(),
            settings: self.settings.clone(),
            metrics: self.metrics.clone(),
        }
    }
}
