use sqlx::FromRow;

use super::{Store, StoreResult};
use crate::kinds::{Role, Timestamp};

#[derive(Clone, Debug, FromRow)]
pub struct User {
    pub id: i64,
    pub name: String,
    pub role: Role,
    pub password_hash: String,
    pub pin_hash: Option<String>,
}

const USER_COLUMNS: &str = "SELECT id, name, role, password_hash, pin_hash FROM users";

impl Store {
    pub async fn user_count(&self) -> StoreResult<i64> {
        let (count,): (i64,) = sqlx::query_as("SELECT COUNT(*) FROM users")
            .fetch_one(&self.pool)
            .await?;
        Ok(count)
    }

    pub async fn user_by_name(&self, name: &str) -> StoreResult<Option<User>> {
        Ok(sqlx::query_as(&format!("{USER_COLUMNS} WHERE name = ?"))
            .bind(name)
            .fetch_optional(&self.pool)
            .await?)
    }

    pub async fn user_by_id(&self, id: i64) -> StoreResult<Option<User>> {
        Ok(sqlx::query_as(&format!("{USER_COLUMNS} WHERE id = ?"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?)
    }

    /// Inserts a user; a name already taken is a [`super::StoreError::Conflict`].
    pub async fn create_user(
        &self,
        name: &str,
        role: Role,
        password_hash: &str,
        pin_hash: Option<&str>,
        created_by: Option<i64>,
    ) -> StoreResult<i64> {
        let result = sqlx::query(
            "INSERT INTO users (name, role, password_hash, pin_hash, created_at, created_by)
             VALUES (?, ?, ?, ?, ?, ?)",
        )
        .bind(name)
        .bind(role)
        .bind(password_hash)
        .bind(pin_hash)
        .bind(Timestamp::now())
        .bind(created_by)
        .execute(&self.pool)
        .await;
        match result {
            Ok(done) => Ok(done.last_insert_rowid()),
            Err(sqlx::Error::Database(e)) if e.is_unique_violation() => Err(
                super::StoreError::Conflict(format!("a user named {name} exists already")),
            ),
            Err(e) => Err(e.into()),
        }
    }
}
