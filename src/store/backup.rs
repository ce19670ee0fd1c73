//! A consistent copy of the database while the server goes on: SQLite's `VACUUM INTO` copies
//! one snapshot (a read transaction: captures and accepts keep being written meanwhile) into a
//! new, compact file, which is then quick-checked on its own.

use std::path::Path;

use sqlx::sqlite::SqliteConnectOptions;

use super::open::{self, Integrity};
use super::{Store, StoreError, StoreResult};

impl Store {
    /// Writes the copy to `target`, which must not exist yet; what the check of the copy found.
    pub async fn backup_into(&self, target: &Path) -> StoreResult<Integrity> {
        let name = target.to_str().ok_or_else(|| {
            StoreError::Unopenable(format!(
                "{}: SQLite needs the backup's path in UTF-8",
                target.display()
            ))
        })?;
        if target.exists() {
            return Err(StoreError::Conflict(format!(
                "{} exists already; a backup never overwrites a file: name a new one",
                target.display()
            )));
        }
        open::check_directory(target)?;
        sqlx::query("VACUUM INTO ?")
            .bind(name)
            .execute(&self.pool)
            .await
            .map_err(|e| open::explain_open_failure(target, e))?;
        let copy = SqliteConnectOptions::new().filename(target).read_only(true);
        open::quick_check_file(&copy).await
    }
}
