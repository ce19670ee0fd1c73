//! A ROS robot that cannot be reached: the server starts and keeps serving, the robot shows
//! as not connected with the reason (home, start screen, API), and operations on it are
//! refused with that reason instead of hanging. Needs no ROS installation.

use crate::common::api::{Api, capture_refused_offline, create_session, create_token};
use crate::common::{self, signed_in};
use reqwest::StatusCode;
use uframe::config::{BackendKind, RobotSettings};

#[tokio::test]
async fn an_unreachable_ros_robot_shows_why_and_the_server_keeps_running() {
    let dir = tempfile::tempdir().unwrap();
    let mut settings = common::settings(&common::db_path(&dir));
    // Nothing listens on port 9 of loopback: every connection is refused at once.
    settings.robots.push(RobotSettings {
        name: "cobot-away".into(),
        backend: BackendKind::Ros1,
        master_uri: Some("http://127.0.0.1:9".into()),
        pose_topic: Some("/away/tcp_pose".into()),
        ..RobotSettings::default_sim()
    });
    let (_server, base, _fleet) = common::start_with(settings).await;
    let browser = signed_in(&base).await;
    let token = create_token(&browser, "mes", "write").await;
    let api = Api::new(&base, Some(&token));

    // Give the link its first attempt.
    let mut connection = serde_json::Value::Null;
    for _ in 0..50 {
        let robots = api.get("/api/v1/robots").await;
        connection = robots
            .json
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == "cobot-away")
            .unwrap()["connection"]
            .clone();
        if connection["state"] == "reconnecting" {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    }
    assert_eq!(connection["state"], "reconnecting", "{connection}");
    assert!(
        connection["reason"]
            .as_str()
            .unwrap()
            .contains("http://127.0.0.1:9"),
        "{connection}"
    );

    for path in ["/", "/wizard/new"] {
        let page = browser.get(path).await;
        assert_eq!(page.status, StatusCode::OK, "{path}");
        assert!(
            page.html
                .contains("data-testid=\"robot-status-cobot-away\""),
            "{path}"
        );
        assert!(
            page.html
                .contains("not connected: the ROS master at http://127.0.0.1:9"),
            "{path}: {}",
            page.html
        );
        assert!(
            page.html.contains("<strong>sim-1</strong> connected"),
            "{path}"
        );
    }

    let (id, _) = create_session(&api, "cobot-away", "iso5-close", "t").await;
    let reason = capture_refused_offline(&api, id, "P1").await;
    assert!(reason.contains("http://127.0.0.1:9"), "{reason}");

    // The simulator robot beside it works as ever.
    assert_eq!(api.get("/healthz").await.status, StatusCode::OK);
}
