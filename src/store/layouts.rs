use super::{Store, StoreError, StoreResult};
use crate::kinds::Timestamp;
use crate::layouts::{Layout, LayoutKind, Marker};

impl Store {
    pub async fn custom_layout(&self, name: &str) -> StoreResult<Option<Layout>> {
        let row: Option<(i64, String, String)> =
            sqlx::query_as("SELECT id, name, description FROM layouts WHERE name = ?")
                .bind(name)
                .fetch_optional(&self.pool)
                .await?;
        match row {
            None => Ok(None),
            Some(row) => Ok(Some(self.with_markers(row).await?)),
        }
    }

    pub async fn custom_layouts(&self) -> StoreResult<Vec<Layout>> {
        let rows: Vec<(i64, String, String)> =
            sqlx::query_as("SELECT id, name, description FROM layouts ORDER BY name")
                .fetch_all(&self.pool)
                .await?;
        let mut layouts = Vec::with_capacity(rows.len());
        for row in rows {
            layouts.push(self.with_markers(row).await?);
        }
        Ok(layouts)
    }

    /// Stores a supervisor's layout; a name already taken is a conflict.
    pub async fn create_layout(
        &self,
        name: &str,
        description: &str,
        markers: &[Marker],
        created_by: i64,
    ) -> StoreResult<i64> {
        let mut tx = self.pool.begin().await?;
        let inserted = sqlx::query(
            "INSERT INTO layouts (name, description, created_by, created_at) VALUES (?, ?, ?, ?)",
        )
        .bind(name)
        .bind(description)
        .bind(created_by)
        .bind(Timestamp::now())
        .execute(&mut *tx)
        .await;
        let id = match inserted {
            Ok(done) => done.last_insert_rowid(),
            Err(sqlx::Error::Database(e)) if e.is_unique_violation() => {
                return Err(StoreError::Conflict(format!(
                    "a layout named {name} exists already"
                )));
            }
            Err(e) => return Err(e.into()),
        };
        for (idx, m) in markers.iter().enumerate() {
            sqlx::query(
                "INSERT INTO layout_markers (layout_id, idx, name, x, y, z) VALUES (?, ?, ?, ?, ?, ?)",
            )
            .bind(id)
            .bind(idx as i64)
            .bind(&m.name)
            .bind(m.x)
            .bind(m.y)
            .bind(m.z)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(id)
    }

    async fn with_markers(
        &self,
        (id, name, description): (i64, String, String),
    ) -> StoreResult<Layout> {
        let markers: Vec<(String, f64, f64, f64)> = sqlx::query_as(
            "SELECT name, x, y, z FROM layout_markers WHERE layout_id = ? ORDER BY idx",
        )
        .bind(id)
        .fetch_all(&self.pool)
        .await?;
        Ok(Layout {
            name,
            description,
            kind: LayoutKind::Touched,
            markers: markers
                .into_iter()
                .map(|(name, x, y, z)| Marker { name, x, y, z })
                .collect(),
            builtin: false,
        })
    }
}
