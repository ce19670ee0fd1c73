//! The whole filtered history as a stream of rows, for the exports: one query inside one read
//! transaction, its rows handed over as the receiver takes them, so memory stays at a few
//! rows however long the history is, and the count matches the rows (one snapshot).

use futures::StreamExt;
use sqlx::{QueryBuilder, Sqlite};
use tokio::sync::{mpsc, oneshot};
use tokio_stream::wrappers::ReceiverStream;

use super::history::{HistoryDbRow, history_query, push_filter};
use super::{HistoryFilter, HistoryRow, Store, StoreError, StoreResult};
use crate::kinds::Timestamp;

/// Rows read ahead of the receiver.
const READ_AHEAD: usize = 256;

/// How many sessions the filter matches, and the stream of them, newest first.
pub struct HistoryRows {
    pub count: i64,
    pub rows: ReceiverStream<StoreResult<HistoryRow>>,
}

impl Store {
    /// Every session of `filter` as of `now`, newest first. Dropping the stream ends the query.
    pub async fn history_rows(
        &self,
        filter: HistoryFilter,
        now: Timestamp,
    ) -> StoreResult<HistoryRows> {
        let (count_tx, count_rx) = oneshot::channel();
        let (row_tx, rows) = mpsc::channel(READ_AHEAD);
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
            let mut query = history_query("", &filter, now, None, None);
            let mut fetched = query.build_query_as::<HistoryDbRow>().fetch(&mut *tx);
            while let Some(row) = fetched.next().await {
                let failed = row.is_err();
                let row = row.map(HistoryRow::from).map_err(StoreError::from);
                // A closed receiver (the client left) or an error ends the read.
                if row_tx.send(row).await.is_err() || failed {
                    return;
                }
            }
        });
        // Only a panic of the reading task drops the sender unsent.
        let count = count_rx
            .await
            .map_err(|_| StoreError::Sql(sqlx::Error::WorkerCrashed))??;
        Ok(HistoryRows {
            count,
            rows: ReceiverStream::new(rows),
        })
    }
}
