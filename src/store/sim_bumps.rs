//! The simulator's bumps: a supervisor shifted and turned a simulated table. Append-only;
//! replayed in order when the server starts, so the simulated table stays where it was bumped.

use sqlx::FromRow;

use super::{Store, StoreResult, from_json, to_json};
use crate::kinds::Timestamp;
use crate::robot::SimBump;

/// A stored bump of a simulated robot's table.
#[derive(Clone, Debug)]
pub struct SimBumpRow {
    pub id: i64,
    pub robot: String,
    pub bump: SimBump,
    pub bumped_by_name: String,
    pub bumped_at: Timestamp,
}

#[derive(FromRow)]
struct BumpDbRow {
    id: i64,
    robot: String,
    bump_json: String,
    bumped_by_name: String,
    bumped_at: Timestamp,
}

const BUMP_SELECT: &str = "SELECT b.id, b.robot, b.bump_json, u.name AS bumped_by_name,
        b.bumped_at
    FROM sim_bumps b JOIN users u ON u.id = b.bumped_by";

impl TryFrom<BumpDbRow> for SimBumpRow {
    type Error = super::StoreError;
    fn try_from(r: BumpDbRow) -> StoreResult<Self> {
        Ok(SimBumpRow {
            bump: from_json("sim_bumps.bump_json", &r.bump_json)?,
            id: r.id,
            robot: r.robot,
            bumped_by_name: r.bumped_by_name,
            bumped_at: r.bumped_at,
        })
    }
}

impl Store {
    pub async fn insert_sim_bump(&self, robot: &str, bump: &SimBump, by: i64) -> StoreResult<i64> {
        let id = sqlx::query(
            "INSERT INTO sim_bumps (robot, bump_json, bumped_by, bumped_at) VALUES (?, ?, ?, ?)",
        )
        .bind(robot)
        .bind(to_json(bump)?)
        .bind(by)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?
        .last_insert_rowid();
        Ok(id)
    }

    /// The bumps of `robot`, oldest first (the order they are replayed in).
    pub async fn sim_bumps(&self, robot: &str) -> StoreResult<Vec<SimBumpRow>> {
        let rows: Vec<BumpDbRow> =
            sqlx::query_as(&format!("{BUMP_SELECT} WHERE b.robot = ? ORDER BY b.id"))
                .bind(robot)
                .fetch_all(&self.pool)
                .await?;
        rows.into_iter().map(SimBumpRow::try_from).collect()
    }

    pub async fn sim_bump(&self, id: i64) -> StoreResult<Option<SimBumpRow>> {
        let row: Option<BumpDbRow> = sqlx::query_as(&format!("{BUMP_SELECT} WHERE b.id = ?"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        row.map(SimBumpRow::try_from).transpose()
    }
}
