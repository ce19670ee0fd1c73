//! Frame versions this process has read, kept in memory: a version never changes, and whether
//! it is active changes only when this store accepts a newer one (only the server writes
//! frame versions), which clears the memo. So the API's frame read waits on SQLite once per
//! version, not once per request.

use std::collections::HashMap;
use std::sync::{Mutex, MutexGuard, PoisonError};

use super::FrameVersion;

/// Most versions kept; a full memo starts again rather than grow.
const CAPACITY: usize = 4096;

#[derive(Debug, Default)]
pub(super) struct FrameMemo {
    inner: Mutex<Entries>,
}

#[derive(Debug, Default)]
struct Entries {
    by_id: HashMap<i64, (FrameVersion, bool)>,
    /// Raised by every accept: a read that began before one does not store what it read.
    generation: u64,
}

impl FrameMemo {
    /// The version and whether it is active, if known; else the generation to pass to
    /// [`FrameMemo::remember`] after reading it.
    pub(super) fn get(&self, id: i64) -> Result<(FrameVersion, bool), u64> {
        let entries = self.lock();
        entries.by_id.get(&id).cloned().ok_or(entries.generation)
    }

    pub(super) fn remember(&self, generation: u64, id: i64, frame: &(FrameVersion, bool)) {
        let mut entries = self.lock();
        if entries.generation != generation {
            return;
        }
        if entries.by_id.len() >= CAPACITY {
            entries.by_id.clear();
        }
        entries.by_id.insert(id, frame.clone());
    }

    /// A version was accepted: some version is no longer active.
    pub(super) fn forget_all(&self) {
        let mut entries = self.lock();
        entries.generation += 1;
        entries.by_id.clear();
    }

    fn lock(&self) -> MutexGuard<'_, Entries> {
        // A panic while holding the lock cannot leave the map half-changed: recover it.
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}
