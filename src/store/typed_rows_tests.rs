//! What existing databases hold keeps working: rows written as text by earlier versions decode
//! into the typed rows, and what is written now is the same text.

use super::{NewCalibSession, Store};
use crate::calib::Method;
use crate::kinds::{Role, SessionStatus, Step, Timestamp};

const OLD: &str = "2025-01-31T09:15:02.007Z";

async fn store() -> (tempfile::TempDir, Store) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("typed.db")).await.unwrap();
    (dir, store)
}

#[tokio::test]
async fn rows_written_as_text_decode_into_typed_rows() {
    let (_dir, store) = store().await;
    sqlx::query(
        "INSERT INTO users (id, name, role, password_hash, created_at)
         VALUES (7, 'ann', 'supervisor', 'x', ?)",
    )
    .bind(OLD)
    .execute(&store.pool)
    .await
    .unwrap();
    sqlx::query(
        "INSERT INTO calib_sessions (robot, station, frame_name, layout_name,
            layout_markers_json, method, status, step, operator_id, created_at, updated_at)
         VALUES ('sim-1', 'station-1', 'table', 'five', '[]', 'best_fit', 'discarded', 'capture',
            7, ?, '2025-01-31T09:20:00.000Z')",
    )
    .bind(OLD)
    .execute(&store.pool)
    .await
    .unwrap();
    let user = store.user_by_name("ann").await.unwrap().unwrap();
    assert_eq!(user.role, Role::Supervisor);
    let session = store.open_calib_sessions(10).await.unwrap();
    assert!(session.is_empty(), "a discarded session is not open");
    let session = store.calib_session(1).await.unwrap().unwrap();
    assert_eq!(session.method, Method::BestFit);
    assert_eq!(session.status, SessionStatus::Discarded);
    assert_eq!(session.step, Step::Capture);
    assert_eq!(session.created_at.to_string(), OLD);
    assert_eq!(session.updated_at.to_string(), "2025-01-31T09:20:00.000Z");
}

#[tokio::test]
async fn timestamps_and_names_are_written_as_before() {
    let (_dir, store) = store().await;
    let user = store
        .create_user("bob", Role::Operator, "x", None, None)
        .await
        .unwrap();
    let opened: Timestamp = OLD.parse().unwrap();
    let id = store
        .create_calib_session(NewCalibSession {
            robot: "sim-1",
            station: "station-1",
            frame_name: "table",
            layout_name: "three",
            markers: &[],
            method: Method::ThreePoint,
            operator_id: user,
            start_opened_at: opened,
        })
        .await
        .unwrap();
    let (method, status, step, created_at): (String, String, String, String) =
        sqlx::query_as("SELECT method, status, step, created_at FROM calib_sessions WHERE id = ?")
            .bind(id)
            .fetch_one(&store.pool)
            .await
            .unwrap();
    assert_eq!(
        (method.as_str(), status.as_str(), step.as_str()),
        ("three_point", "open", "placement")
    );
    let parsed: Timestamp = created_at.parse().unwrap();
    assert_eq!(
        parsed.to_string(),
        created_at,
        "RFC 3339 UTC, milliseconds, Z"
    );
    assert_eq!(created_at.len(), OLD.len());
    let (started_at,): (String,) = sqlx::query_as(
        "SELECT started_at FROM session_steps WHERE session_id = ? AND step = 'start'",
    )
    .bind(id)
    .fetch_one(&store.pool)
    .await
    .unwrap();
    assert_eq!(started_at, OLD);
    let (role,): (String,) = sqlx::query_as("SELECT role FROM users WHERE id = ?")
        .bind(user)
        .fetch_one(&store.pool)
        .await
        .unwrap();
    assert_eq!(role, "operator");
}
