//! Verified API tokens kept in memory, keyed by the token's hash, so the API's hot path does
//! not wait on SQLite for a credential it checked a moment ago. The code that revokes a token
//! forgets it here in the same call, so a revoked token is refused on the very next request;
//! entries also expire, so a change made by another process (the `uframe admin` command line)
//! is seen within [`TokenCache::TTL`].

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::store::{Store, StoreResult, TokenOwner};

/// The live tokens recently verified, bounded in number and in age.
#[derive(Default)]
pub struct TokenCache {
    inner: Mutex<Entries>,
}

#[derive(Default)]
struct Entries {
    by_hash: HashMap<String, (TokenOwner, Instant)>,
    /// Raised by every invalidation: a lookup that read the database before one does not
    /// store what it read, which may be stale.
    generation: u64,
}

impl TokenCache {
    /// How long an entry is trusted without asking the database again.
    pub const TTL: Duration = Duration::from_secs(60);
    /// Most tokens kept: far more than a line's machines, few enough to bound memory.
    pub const CAPACITY: usize = 1024;

    /// The live token with this hash and its owner: from memory, or from the store (and then
    /// remembered). A token unknown or revoked is `None` and is not remembered.
    pub async fn owner(&self, store: &Store, hash: &str) -> StoreResult<Option<TokenOwner>> {
        let generation = {
            let entries = self.lock();
            match entries.by_hash.get(hash) {
                Some((owner, at)) if at.elapsed() < Self::TTL => return Ok(Some(owner.clone())),
                _ => entries.generation,
            }
        };
        let owner = store.api_token_owner(hash).await?;
        if let Some(owner) = &owner {
            let mut entries = self.lock();
            if entries.generation == generation {
                entries.insert(hash, owner.clone());
            }
        }
        Ok(owner)
    }

    /// Forgets the token with this id (it was revoked).
    pub fn forget_token(&self, token_id: i64) {
        let mut entries = self.lock();
        entries.generation += 1;
        entries
            .by_hash
            .retain(|_, (owner, _)| owner.token_id != token_id);
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Entries> {
        // A panic while holding the lock cannot leave the map half-changed: recover it.
        self.inner
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Entries {
    fn insert(&mut self, hash: &str, owner: TokenOwner) {
        if self.by_hash.len() >= TokenCache::CAPACITY {
            self.by_hash
                .retain(|_, (_, at)| at.elapsed() < TokenCache::TTL);
        }
        if self.by_hash.len() >= TokenCache::CAPACITY {
            // Still full of fresh entries: start again rather than grow.
            self.by_hash.clear();
        }
        self.by_hash
            .insert(hash.to_owned(), (owner, Instant::now()));
    }
}
