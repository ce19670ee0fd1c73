//! `uframe admin backup FILE`: a consistent copy of the database, taken while the server runs
//! (the line does not stop), then checked. To restore: stop the server, put the copy where
//! `database` points (removing that file's `-wal` and `-shm`), start it again.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::admin::{AdminError, open_store};
use crate::config::Settings;
use crate::store::Integrity;

#[derive(Args, Debug)]
pub struct BackupArgs {
    /// The copy to write; it must not exist yet.
    pub file: PathBuf,
}

pub fn run(settings: &Settings, args: BackupArgs) -> Result<String, AdminError> {
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async {
        let store = open_store(settings).await?;
        let started = Instant::now();
        let found = store.backup_into(&args.file).await;
        store.close().await;
        let took = started.elapsed().as_secs_f64();
        match found? {
            Integrity::Ok => {
                let bytes = std::fs::metadata(&args.file)?.len();
                Ok(format!(
                    "backed up {} to {} ({:.1} MB in {took:.3} s); the copy passes SQLite's \
                     quick check",
                    settings.database.display(),
                    args.file.display(),
                    bytes as f64 / 1e6
                ))
            }
            Integrity::Damaged(problems) => Err(AdminError::DamagedBackup {
                path: args.file,
                problems,
            }),
        }
    })
}
