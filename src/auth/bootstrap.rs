use crate::store::{Store, StoreError};

use super::{Role, hash_secret_async, random_token};

/// On first start (no user at all) creates `admin` with the configured password, or with a
/// generated one that is logged once: the only time it can be read.
pub async fn ensure_admin(store: &Store, password: Option<&str>) -> Result<(), StoreError> {
    if store.user_count().await? > 0 {
        return Ok(());
    }
    let (password, generated) = match password {
        Some(p) => (p.to_owned(), false),
        None => (random_token()[..16].to_owned(), true),
    };
    let hash = hash_secret_async(password.clone())
        .await
        .map_err(|e| StoreError::Corrupt(e.to_string()))?;
    store
        .create_user("admin", Role::Admin, &hash, None, None)
        .await?;
    if generated {
        tracing::warn!(
            "created user `admin` with the generated password {password} \
             (shown only now; set UFRAME_ADMIN_PASSWORD to choose one)"
        );
    } else {
        tracing::info!("created user `admin` with the configured password");
    }
    Ok(())
}
