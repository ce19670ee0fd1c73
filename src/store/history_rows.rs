//! The whole filtered history as a stream of rows, for the exports: chunks of rows read one
//! after the other inside one read transaction (keyset: each starts after the last row of
//! the one before), handed over as the receiver takes them, so memory stays at a few chunks
//! however long the history is, and the count matches the rows (one snapshot).

use futures::StreamExt;
use futures::stream::{self, BoxStream};
use sqlx::{QueryBuilder, Sqlite};
use tokio::sync::{mpsc, oneshot};
use tokio_stream::wrappers::ReceiverStream;

use super::history::{history_chunk, push_filter};
use super::{Cursor, HistoryFilter, HistoryRow, Store, StoreError, StoreResult};
use crate::kinds::Timestamp;

/// Rows per chunk: one query, one text handed over by sqlx.
const CHUNK_ROWS: i64 = 256;

/// Chunks read ahead of the receiver.
const READ_AHEAD: usize = 2;

/// How many sessions the filter matches, and the stream of them, newest first.
pub struct HistoryRows {
    pub count: i64,
    pub rows: BoxStream<'static, StoreResult<HistoryRow>>,
}

impl Store {
    /// Every session of `filter` as of `now`, newest first. Dropping the stream ends the read.
    pub async fn history_rows(
        &self,
        filter: HistoryFilter,
        now: Timestamp,
    ) -> StoreResult<HistoryRows> {
        let (count_tx, count_rx) = oneshot::channel();
        let (chunk_tx, chunks) = mpsc::channel(READ_AHEAD);
        let pool = self.pool.clone();
        tokio::spawn(async move {
            let mut tx = match pool.begin().await {
                Ok(tx) => tx,
                Err(e) => {
                    let _ = count_tx.send(Err(StoreError::from(e)));
                    return;
                }
            };
            let mut count =
                QueryBuilder::<Sqlite>::new("SELECT COUNT(*) FROM calib_sessions s WHERE 1 = 1");
            push_filter(&mut count, &filter);
            let counted = count.build_query_scalar::<i64>().fetch_one(&mut *tx).await;
            let failed = counted.is_err();
            if count_tx.send(counted.map_err(StoreError::from)).is_err() || failed {
                return;
            }
            let mut after: Option<Cursor> = None;
            loop {
                let chunk = history_chunk(&mut *tx, &filter, now, after.as_ref(), CHUNK_ROWS).await;
                let last = match &chunk {
                    Ok(rows) if rows.len() as i64 == CHUNK_ROWS => rows.last().map(|r| Cursor {
                        created_at: r.created_at,
                        id: r.id,
                    }),
                    // A short chunk is the last; an error ends the read.
                    _ => None,
                };
                // A closed receiver (the client left) ends the read too.
                if chunk_tx.send(chunk).await.is_err() || last.is_none() {
                    return;
                }
                after = last;
            }
        });
        // Only a panic of the reading task drops the sender unsent.
        let count = count_rx
            .await
            .map_err(|_| StoreError::Sql(sqlx::Error::WorkerCrashed))??;
        let rows = ReceiverStream::new(chunks).flat_map(|chunk| {
            let (rows, failed) = match chunk {
                Ok(rows) => (rows, None),
                Err(e) => (Vec::new(), Some(e)),
            };
            stream::iter(rows.into_iter().map(Ok).chain(failed.map(Err)))
        });
        Ok(HistoryRows {
            count,
            rows: rows.boxed(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Doubles whose shortest text has 17 digits, tiny, huge and negative ones: JSON's 15
    /// digits would change them.
    const AWKWARD: [f64; 6] = [
        0.1 + 0.2,
        1.0 / 3.0,
        5e-324,
        1.7976931348623157e308,
        -2.5e-7,
        0.0,
    ];

    /// 600 sessions, two by two at the same time (the keyset's id decides), across three
    /// chunks: every one once, newest first, its reals bit for bit.
    #[tokio::test]
    async fn chunks_cover_every_session_once_in_order_with_exact_reals() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("rows.db")).await.unwrap();
        sqlx::query(
            "INSERT INTO users (id, name, role, password_hash, created_at)
             VALUES (1, 'ann', 'operator', 'x', '2025-01-01T00:00:00.000Z')",
        )
        .execute(&store.pool)
        .await
        .unwrap();
        let base: Timestamp = "2025-01-01T06:00:00.000Z".parse().unwrap();
        for i in 0..600i64 {
            let at = base + chrono::Duration::minutes(i / 2);
            let id = sqlx::query(
                "INSERT INTO calib_sessions (robot, station, frame_name, layout_name,
                    layout_markers_json, method, status, step, operator_id, created_at,
                    updated_at)
                 VALUES ('r', 's', 'f', 'l', '[1,2,3]', 'best_fit', 'open', 'capture', 1, ?, ?)",
            )
            .bind(at)
            .bind(at)
            .execute(&store.pool)
            .await
            .unwrap()
            .last_insert_rowid();
            // Written as the wizard writes a fit: serde_json's shortest exact text.
            let fit = serde_json::json!({"quality": {"rms_mm": AWKWARD[i as usize % 6]}});
            sqlx::query(
                "INSERT INTO solutions (session_id, method, result_json, created_at)
                 VALUES (?, 'best_fit', ?, ?)",
            )
            .bind(id)
            .bind(fit.to_string())
            .bind(at)
            .execute(&store.pool)
            .await
            .unwrap();
        }
        let rows = store
            .history_rows(HistoryFilter::default(), Timestamp::now())
            .await
            .unwrap();
        assert_eq!(rows.count, 600);
        let rows: Vec<HistoryRow> = rows.rows.map(Result::unwrap).collect().await;
        let ids: Vec<i64> = rows.iter().map(|r| r.id).collect();
        assert_eq!(ids, (1..=600).rev().collect::<Vec<i64>>());
        for row in &rows {
            let stored: f64 = sqlx::query_scalar(
                "SELECT json_extract(result_json, '$.quality.rms_mm') FROM solutions
                 WHERE session_id = ?",
            )
            .bind(row.id)
            .fetch_one(&store.pool)
            .await
            .unwrap();
            assert_eq!(
                row.rms_mm.map(f64::to_bits),
                Some(stored.to_bits()),
                "{}",
                row.id
            );
            assert_eq!(row.rp_all_mm, None);
        }
    }
}
