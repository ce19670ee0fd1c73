//! A disk that is full or fails under the database. SQLite answers SQLITE_FULL or an
//! SQLITE_IOERR code and may roll the whole transaction back on its own; sqlx then fails its
//! own ROLLBACK and still counts the transaction as open, so the connection's next `begin()`
//! becomes a SAVEPOINT that never commits. Such a connection is closed when it is released
//! (see [`clean_after_release`]), so the pool recovers by itself once space is freed.

use std::io::{ErrorKind, Write};
use std::path::Path;

use sqlx::Connection;
use sqlx::sqlite::SqliteConnection;

/// SQLite's primary result codes for a failed read or write of the disk and a full disk.
const SQLITE_IOERR: i64 = 10;
const SQLITE_FULL: i64 = 13;

/// How much the health probe writes beside the database: a few of SQLite's pages.
const PROBE_BYTES: usize = 64 * 1024;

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
pub(super) fn probe_room_beside(database: &Path) -> Result<(), String> {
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
