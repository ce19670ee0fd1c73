//! `uframe admin create-user NAME --role R`: creates a user from the shell (the password from
//! `--password`, or the first line of standard input, so it stays out of the shell history).
//! `uframe admin create-token --name N --scope read|write`: an API token (`admin_token.rs`).

use std::io::BufRead;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};

use crate::auth::{hash_secret_async, is_valid_pin};
use crate::config::{Overrides, Settings};
use crate::kinds::Role;
use crate::store::Store;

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

fn run_inner(args: AdminArgs) -> Result<String, String> {
    let settings = Settings::load(args.config.as_deref())
        .map_err(|e| e.to_string())?
        .with_overrides(Overrides {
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
    };
    let password = match password {
        Some(p) => p,
        None => read_password()?,
    };
    if password.chars().count() < 8 {
        return Err("the password needs at least 8 characters".into());
    }
    if let Some(pin) = &pin
        && !is_valid_pin(pin)
    {
        return Err("a PIN is 4 to 8 digits".into());
    }
    let runtime = tokio::runtime::Runtime::new().map_err(|e| e.to_string())?;
    runtime.block_on(async {
        let store = Store::open(&settings.database)
            .await
            .map_err(|e| format!("{}: {e}", settings.database.display()))?;
        let hash = hash_secret_async(password).await?;
        let pin_hash = match pin {
            Some(pin) => Some(hash_secret_async(pin).await?),
            None => None,
        };
        let id = store
            .create_user(name.trim(), role, &hash, pin_hash.as_deref(), None)
            .await
            .map_err(|e| e.to_string())?;
        store.close().await;
        Ok(format!("created user {} ({role}), id {id}", name.trim()))
    })
}

fn read_password() -> Result<String, String> {
    eprintln!("password (one line on standard input):");
    let mut line = String::new();
    std::io::stdin()
        .lock()
        .read_line(&mut line)
        .map_err(|e| e.to_string())?;
    Ok(line.trim_end_matches(['\r', '\n']).to_owned())
}
