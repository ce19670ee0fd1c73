//! A disk that is full or fails under the database. SQLite answers SQLITE_FULL or an
//! SQLITE_IOERR code and may roll the whole transaction back on its own; sqlx then fails its
//! own ROLLBACK and still counts the transaction as open, so the connection's next `begin()`
//! becomes a SAVEPOINT that never commits. Such a connection is closed when it is released
//! (see [`clean_after_release`]), so the pool recovers by itself once space is freed.

use std::io::{ErrorKind, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use sqlx::Connection;
use sqlx::sqlite::SqliteConnection;

/// SQLite's primary result codes for a failed read or write of the disk and a full disk.
const SQLITE_IOERR: i64 = 10;
const SQLITE_FULL: i64 = 13;

/// How much the health probe writes beside the database: a few of SQLite's pages.
const PROBE_BYTES: usize = 64 * 1024;

/// How long a good probe of the disk is answered again before the next is written.
const PROBE_EVERY: Duration = Duration::from_secs(5);

/// Storage faults met by this process's writes, so a good probe remembered from before one
/// is not answered again. Counted where the fault is converted, with no store at hand, so
/// process-wide: at worst another store of the process probes once more.
static FAULTS_SEEN: AtomicU64 = AtomicU64::new(0);

/// Counts a write that met a full or failing disk (see [`RoomProbe`]).
pub(super) fn note_fault() {
    FAULTS_SEEN.fetch_add(1, Ordering::Relaxed);
}

/// The last good probe of the disk beside the database, answered again for [`PROBE_EVERY`]
/// so a `/healthz` polled every second does not write 64 kB each time. A failed probe is not
/// remembered (the next call probes again, so freed space shows at once), nor is a good one
/// after a write has met a full disk since.
#[derive(Debug, Default)]
pub(super) struct RoomProbe {
    good: Mutex<Option<(Instant, u64)>>,
}

impl RoomProbe {
    pub(super) fn room_beside(&self, database: &Path) -> Result<(), String> {
        let faults = FAULTS_SEEN.load(Ordering::Relaxed);
        // Held while probing: calls at the same moment share one probe.
        let mut good = self.good.lock().unwrap_or_else(PoisonError::into_inner);
        if good.is_some_and(|(at, seen)| seen == faults && at.elapsed() < PROBE_EVERY) {
            return Ok(());
        }
        let probed = probe_room_beside(database);
        *good = probed.is_ok().then(|| (Instant::now(), faults));
        probed
    }
}

/// Whether SQLite could not write because the disk is full or failing.
pub(super) fn is_storage_fault(error: &sqlx::Error) -> bool {
    error
        .as_database_error()
        .and_then(|e| e.code())
        .and_then(|code| code.parse::<i64>().ok())
        // An extended code (e.g. SQLITE_IOERR_WRITE, 778) carries its primary one in the
        // low byte.
        .is_some_and(|code| matches!(code & 0xff, SQLITE_IOERR | SQLITE_FULL))
}

/// Keeps a connection for the pool only if sqlx counts no transaction open on it. SQLite and
/// sqlx disagree only after a failed COMMIT or ROLLBACK, which leaves the count above zero, so
/// the one connection that could hold a dead transaction is closed (SQLite rolls back
/// whatever it still holds) and never reused. A count of zero is final, and costs nothing to
/// read; above zero it may be a dropped transaction's ROLLBACK still queued, so it is read
/// again after a ping, which runs after that ROLLBACK.
pub(super) async fn clean_after_release(
    connection: &mut SqliteConnection,
) -> Result<bool, sqlx::Error> {
    if !connection.is_in_transaction() {
        return Ok(true);
    }
    connection.ping().await?;
    let clean = !connection.is_in_transaction();
    if !clean {
        tracing::warn!("a database connection left inside a transaction is closed");
    }
    Ok(clean)
}

/// Writes and removes a small file beside the database: fails when the disk holding it has
/// no room (or refuses writes), which SQLite would meet at its next write.
fn probe_room_beside(database: &Path) -> Result<(), String> {
    let probe = super::open::directory_of(database)
        .join(format!(".uframe-room-probe-{}", std::process::id()));
    let written = std::fs::File::create(&probe).and_then(|mut file| {
        file.write_all(&[0u8; PROBE_BYTES])?;
        file.flush()
    });
    // Absent when it could not even be created.
    let _ = std::fs::remove_file(&probe);
    match written {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == ErrorKind::StorageFull => Err(format!(
            "the disk holding {} is full: nothing can be stored until space is freed on it",
            database.display()
        )),
        Err(e) => Err(format!(
            "the disk holding {} cannot be written ({e}): nothing can be stored",
            database.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A good probe is answered again until a write meets a full disk; a failed one is not,
    /// so the disk's return shows at once.
    #[test]
    fn a_good_probe_is_reused_until_a_fault_and_a_failed_one_never() {
        let dir = tempfile::tempdir().unwrap();
        let beside = dir.path().join("gone");
        std::fs::create_dir(&beside).unwrap();
        let database = beside.join("uframe.db");
        let room = RoomProbe::default();
        assert_eq!(room.room_beside(&database), Ok(()));
        std::fs::remove_dir(&beside).unwrap();
        assert_eq!(
            room.room_beside(&database),
            Ok(()),
            "answered from the last probe"
        );
        note_fault();
        let failed = room.room_beside(&database).unwrap_err();
        assert!(failed.contains("cannot be written"), "{failed}");
        std::fs::create_dir(&beside).unwrap();
        assert_eq!(room.room_beside(&database), Ok(()), "probed again at once");
    }
}
