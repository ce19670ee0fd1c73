//! `uframe admin create-user NAME --role R`: creates a user from the shell (the password from
//! `--password`, or the first line of standard input, so it stays out of the shell history).
//! `uframe admin create-token --name N --scope read|write`: an API token (`admin_token.rs`).
//! `uframe admin backup FILE`: a consistent copy of the running database (`admin_backup.rs`).

use std::io::BufRead;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};

use crate::auth::{HashError, hash_secret_async, is_valid_pin};
use crate::config::{ConfigError, Overrides, Settings};
use crate::kinds::Role;
use crate::store::{Store, StoreError};

#[derive(Args, Debug)]
pub struct AdminArgs {
    /// Settings file (TOML), for the database location.
    #[arg(long, env = "UFRAME_CONFIG", global = true)]
    pub config: Option<PathBuf>,
    /// SQLite database file [default: uframe.db].
    #[arg(long, env = "UFRAME_DATABASE", global = true)]
    pub database: Option<PathBuf>,
    #[command(subcommand)]
    pub command: AdminCommand,
}

#[derive(Subcommand, Debug)]
pub enum AdminCommand {
    /// Creates a user.
    CreateUser {
        name: String,
        #[arg(long, value_enum)]
        role: Role,
        /// The password; read from standard input when absent.
        #[arg(long)]
        password: Option<String>,
        /// A 4–8 digit PIN for quick sign-in on the tablet (operators).
        #[arg(long)]
        pin: Option<String>,
    },
    /// Creates an API token for machines (printed once; only its hash is stored).
    CreateToken(super::admin_token::CreateTokenArgs),
    /// Writes a consistent copy of the database while the server runs, then checks it.
    Backup(super::admin_backup::BackupArgs),
}

pub fn run(args: AdminArgs) -> ExitCode {
    match run_inner(args) {
        Ok(message) => {
            println!("{message}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("uframe admin: {message}");
            ExitCode::from(2)
        }
    }
}

/// Why an admin command did nothing.
#[derive(Debug, thiserror::Error)]
pub enum AdminError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{}: {source}", path.display())]
    Open { path: PathBuf, source: StoreError },
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(transparent)]
    Hash(#[from] HashError),
    #[error(transparent)]
    Token(#[from] crate::auth::TokenError),
    #[error(
        "user name {0:?} is not valid: use {rule}",
        rule = crate::text::name_rule(USER_NAME_MAX)
    )]
    BadUserName(String),
    #[error("the password needs at least 8 characters")]
    ShortPassword,
    #[error("a PIN is 4 to 8 digits")]
    BadPin,
    #[error("there is no admin named {0}")]
    NoAdmin(String),
    #[error(
        "the backup {} fails SQLite's quick check ({problems}): the database itself may be \
         damaged; keep the last good backup", path.display()
    )]
    DamagedBackup { path: PathBuf, problems: String },
}

/// User names show in every history row and export: plain names, e.g. anna.meier.
const USER_NAME_MAX: usize = 40;

/// Opens the database the settings name, saying which file could not be opened.
pub(super) async fn open_store(settings: &Settings) -> Result<Store, AdminError> {
    Store::open(&settings.database)
        .await
        .map_err(|source| AdminError::Open {
            path: settings.database.clone(),
            source,
        })
}

fn run_inner(args: AdminArgs) -> Result<String, AdminError> {
    let settings = Settings::load(args.config.as_deref())?.with_overrides(Overrides {
        database: args.database,
        ..Overrides::default()
    });
    let (name, role, password, pin) = match args.command {
        AdminCommand::CreateUser {
            name,
            role,
            password,
            pin,
        } => (name, role, password, pin),
        AdminCommand::CreateToken(token) => return super::admin_token::run(&settings, token),
        AdminCommand::Backup(backup) => return super::admin_backup::run(&settings, backup),
    };
    let password = match password {
        Some(p) => p,
        None => read_password()?,
    };
    let name = name.trim().to_owned();
    if !crate::text::is_name(&name, USER_NAME_MAX) {
        return Err(AdminError::BadUserName(name));
    }
    if password.chars().count() < 8 {
        return Err(AdminError::ShortPassword);
    }
    if let Some(pin) = &pin
        && !is_valid_pin(pin)
    {
        return Err(AdminError::BadPin);
    }
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async {
        let store = open_store(&settings).await?;
        let hash = hash_secret_async(password).await?;
        let pin_hash = match pin {
            Some(pin) => Some(hash_secret_async(pin).await?),
            None => None,
        };
        let id = store
            .create_user(&name, role, &hash, pin_hash.as_deref(), None)
            .await?;
        store.close().await;
        Ok(format!("created user {name} ({role}), id {id}"))
    })
}

fn read_password() -> Result<String, std::io::Error> {
    eprintln!("password (one line on standard input):");
    let mut line = String::new();
    std::io::stdin().lock().read_line(&mut line)?;
    Ok(line.trim_end_matches(['\r', '\n']).to_owned())
}
