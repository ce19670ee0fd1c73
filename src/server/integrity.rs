//! SQLite's quick check of the whole database, re-run in the background (it reads every page,
//! too slow for each `/healthz`, which reports the last result instead). The check at start is
//! `Store::open`'s.

use std::time::Duration;

use tokio::task::JoinHandle;

use crate::store::{Integrity, Store};

/// Checks the database every `every` (the first one `every` after start).
pub fn spawn_checks(store: Store, every: Duration) -> JoinHandle<()> {
    tokio::spawn(async move {
        let mut ticks = tokio::time::interval_at(tokio::time::Instant::now() + every, every);
        ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            ticks.tick().await;
            match store.check_integrity().await {
                Ok(Integrity::Ok) => {}
                Ok(Integrity::Damaged(problems)) => {
                    tracing::error!(%problems, "the database is damaged: restore the last backup");
                }
                Err(e) => tracing::warn!(error = %e, "the database could not be checked"),
            }
        }
    })
}
