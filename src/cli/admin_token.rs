//! `uframe admin create-token --name N --scope read|write [--created-by admin]`: prints a new
//! API token once; the database keeps only its hash.

use clap::Args;

use crate::auth::issue_api_token;
use crate::config::Settings;
use crate::kinds::{Role, TokenScope};
use crate::store::Store;

#[derive(Args, Debug)]
pub struct CreateTokenArgs {
    /// What the token is for, e.g. mes-line-3.
    #[arg(long)]
    pub name: String,
    /// `read` reads frames and sessions; `write` also runs calibrations.
    #[arg(long, value_enum)]
    pub scope: TokenScope,
    /// The admin the token acts for (captures and accepts are recorded under this user).
    #[arg(long, default_value = "admin")]
    pub created_by: String,
}

/// Prints only the token on standard output, so `TOKEN=$(uframe admin create-token ...)` works.
pub fn run(settings: &Settings, args: CreateTokenArgs) -> Result<String, String> {
    let runtime = tokio::runtime::Runtime::new().map_err(|e| e.to_string())?;
    runtime.block_on(async {
        let store = Store::open(&settings.database)
            .await
            .map_err(|e| format!("{}: {e}", settings.database.display()))?;
        let admin = store
            .user_by_name(&args.created_by)
            .await
            .map_err(|e| e.to_string())?
            .filter(|u| u.role == Role::Admin)
            .ok_or_else(|| format!("there is no admin named {}", args.created_by))?;
        let issued = issue_api_token(&store, &args.name, args.scope, admin.id)
            .await
            .map_err(|e| e.to_string())?;
        store.close().await;
        eprintln!(
            "created API token {} ({}, id {}); it is shown only now:",
            args.name.trim(),
            args.scope,
            issued.id
        );
        Ok(issued.token)
    })
}
