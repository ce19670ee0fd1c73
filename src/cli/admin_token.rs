//! `uframe admin create-token --name N --scope read|write [--created-by admin]`: prints a new
//! API token once; the database keeps only its hash.

use clap::Args;

use super::admin::{AdminError, open_store};
use crate::auth::issue_api_token;
use crate::config::Settings;
use crate::kinds::{Role, TokenScope};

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
pub fn run(settings: &Settings, args: CreateTokenArgs) -> Result<String, AdminError> {
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async {
        let store = open_store(settings).await?;
        let admin = store
            .user_by_name(&args.created_by)
            .await?
            .filter(|u| u.role == Role::Admin)
            .ok_or_else(|| AdminError::NoAdmin(args.created_by.clone()))?;
        let issued = issue_api_token(&store, &args.name, args.scope, admin.id).await?;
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
