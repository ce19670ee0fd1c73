//! Opening the database file so that a fault says what it is: a missing or read-only
//! directory in those words, and a damaged file (SQLite's `PRAGMA quick_check`, its first
//! three findings) with what the check found, before the server takes any request.

use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use sqlx::Connection;
use sqlx::sqlite::{SqliteConnectOptions, SqliteConnection, SqlitePool};

use super::StoreError;

/// SQLite's primary result codes for a damaged file and for a file that is not a database.
const SQLITE_CORRUPT: i64 = 11;
const SQLITE_NOTADB: i64 = 26;

/// What the check of the file found: nothing, or the problems SQLite names.
#[derive(Clone, Debug, PartialEq)]
pub enum Integrity {
    Ok,
    Damaged(String),
}

/// The directory the file is in, as the operator wrote it ("." for a bare file name).
pub(super) fn directory_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.to_owned(),
        _ => PathBuf::from("."),
    }
}

/// Refuses a directory that does not exist or is not one, before SQLite says only "unable
/// to open database file".
pub(super) fn check_directory(path: &Path) -> Result<(), StoreError> {
    let dir = directory_of(path);
    match std::fs::metadata(&dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(_) => Err(StoreError::Unopenable(format!(
            "{} is not a directory, so the database cannot be created in it",
            dir.display()
        ))),
        Err(e) if e.kind() == ErrorKind::NotFound => Err(StoreError::Unopenable(format!(
            "the directory {} does not exist; create it, or set `database` to a file in an \
             existing directory",
            dir.display()
        ))),
        Err(e) => Err(StoreError::Unopenable(format!(
            "the directory {} cannot be read: {e}",
            dir.display()
        ))),
    }
}

/// Why SQLite could not open the file, in words: a read-only directory (SQLite needs to
/// create the file and its `-wal` and `-shm` files there), else SQLite's own error.
pub(super) fn explain_open_failure(path: &Path, error: sqlx::Error) -> StoreError {
    if is_damage(&error) {
        return StoreError::Damaged(error.to_string());
    }
    let dir = directory_of(path);
    let probe = dir.join(format!(".uframe-write-test-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            StoreError::Sql(error)
        }
        Err(e)
            if matches!(
                e.kind(),
                ErrorKind::PermissionDenied | ErrorKind::ReadOnlyFilesystem
            ) =>
        {
            StoreError::Unopenable(format!(
                "the directory {} is read-only ({e}); uframe needs to write the database and its \
                 -wal and -shm files there",
                dir.display()
            ))
        }
        Err(_) => StoreError::Sql(error),
    }
}

/// Whether SQLite found the file damaged or not a database at all.
pub(super) fn is_damage(error: &sqlx::Error) -> bool {
    error
        .as_database_error()
        .and_then(|e| e.code())
        .and_then(|code| code.parse::<i64>().ok())
        // An extended code (e.g. SQLITE_CORRUPT_INDEX, 779) carries its primary one in the
        // low byte.
        .is_some_and(|code| matches!(code & 0xff, SQLITE_CORRUPT | SQLITE_NOTADB))
}

/// `PRAGMA quick_check` (the b-tree structure of every page, not the indexes' content): a
/// full pass over the file, so it runs at start and now and then, never per request.
const QUICK_CHECK: &str = "PRAGMA quick_check(3)";

/// The check on the pool that is about to serve.
pub(super) async fn quick_check(pool: &SqlitePool) -> Result<Integrity, StoreError> {
    integrity_of(sqlx::query_as(QUICK_CHECK).fetch_all(pool).await)
}

/// The check on a connection of its own, so that no page the pool has cached hides damage
/// done to the file since.
pub(super) async fn quick_check_file(
    options: &SqliteConnectOptions,
) -> Result<Integrity, StoreError> {
    let mut connection = match SqliteConnection::connect_with(options).await {
        Ok(connection) => connection,
        Err(e) if is_damage(&e) => return Ok(Integrity::Damaged(e.to_string())),
        Err(e) => return Err(e.into()),
    };
    let found = sqlx::query_as(QUICK_CHECK).fetch_all(&mut connection).await;
    let _ = connection.close().await;
    integrity_of(found)
}

/// "ok" alone, or the problems found; a read that fails on a damaged page is damage too.
fn integrity_of(found: Result<Vec<(String,)>, sqlx::Error>) -> Result<Integrity, StoreError> {
    match found {
        Ok(rows) if rows.len() == 1 && rows[0].0 == "ok" => Ok(Integrity::Ok),
        Ok(rows) => {
            // One finding a line, under a heading that names the schema ("main").
            let problems: Vec<&str> = rows
                .iter()
                .flat_map(|(found,)| found.lines())
                .filter(|line| !line.starts_with("***"))
                .collect();
            Ok(Integrity::Damaged(problems.join("; ")))
        }
        Err(e) if is_damage(&e) => Ok(Integrity::Damaged(e.to_string())),
        Err(e) => Err(e.into()),
    }
}
