//! A REST API client for the tests: Bearer tokens created on the admin page, JSON in and out.

use reqwest::header::HeaderMap;
use reqwest::{Client, Method, StatusCode};
use serde_json::{Value, json};

use super::{Browser, field};

pub async fn create_token(admin: &Browser, name: &str, scope: &str) -> String {
    let page = admin.get("/admin/tokens").await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    let csrf = field(&page.html, "csrf");
    let created = admin
        .post(
            "/admin/tokens",
            &[("csrf", &csrf), ("name", name), ("scope", scope)],
        )
        .await;
    assert_eq!(created.status, StatusCode::OK, "{}", created.html);
    let key = "data-testid=\"new-token\">";
    let start = created.html.find(key).expect("token shown") + key.len();
    let end = created.html[start..].find('<').unwrap() + start;
    created.html[start..end].to_owned()
}

pub struct Reply {
    pub status: StatusCode,
    pub headers: HeaderMap,
    pub json: Value,
}

impl Reply {
    /// The problem document's code, for error replies.
    pub fn code(&self) -> &str {
        self.json["code"].as_str().unwrap_or("")
    }
}

/// An RFC 9457 problem document with this status and code, and every member set.
pub fn assert_problem(reply: &Reply, status: StatusCode, code: &str) {
    assert_eq!(reply.status, status, "{}", reply.json);
    assert_eq!(
        reply.headers["content-type"], "application/problem+json",
        "{}",
        reply.json
    );
    assert_eq!(reply.code(), code, "{}", reply.json);
    assert_eq!(
        reply.json["type"],
        format!("https://uframe.dev/problems/{code}")
    );
    assert_eq!(reply.json["status"], status.as_u16());
    assert!(reply.json["title"].is_string());
    assert!(!reply.json["detail"].as_str().unwrap().is_empty());
}

pub struct Api {
    pub client: Client,
    pub base: String,
    pub token: Option<String>,
    /// A signed-in browser's CSRF token, sent as `X-CSRF-Token` (the API with a login cookie).
    pub csrf: Option<String>,
}

impl Api {
    pub fn new(base: &str, token: Option<&str>) -> Self {
        Self {
            client: Client::new(),
            base: base.to_owned(),
            token: token.map(str::to_owned),
            csrf: None,
        }
    }

    /// The API as a signed-in browser calls it: its login cookie and its CSRF token.
    pub async fn of_browser(browser: &super::Browser) -> Self {
        Self {
            client: browser.client.clone(),
            base: browser.base.clone(),
            token: None,
            csrf: Some(browser.csrf().await),
        }
    }

    pub fn request(&self, method: Method, path: &str) -> reqwest::RequestBuilder {
        let builder = self.client.request(method, format!("{}{path}", self.base));
        let builder = match &self.csrf {
            Some(csrf) => builder.header("x-csrf-token", csrf),
            None => builder,
        };
        match &self.token {
            Some(token) => builder.bearer_auth(token),
            None => builder,
        }
    }

    pub async fn send(&self, builder: reqwest::RequestBuilder) -> Reply {
        let response = builder.send().await.unwrap();
        let status = response.status();
        let headers = response.headers().clone();
        let text = response.text().await.unwrap();
        let json = if text.is_empty() {
            Value::Null
        } else {
            serde_json::from_str(&text).unwrap_or(Value::String(text))
        };
        Reply {
            status,
            headers,
            json,
        }
    }

    pub async fn get(&self, path: &str) -> Reply {
        self.send(self.request(Method::GET, path)).await
    }

    pub async fn post(&self, path: &str, body: Value) -> Reply {
        self.send(self.request(Method::POST, path).json(&body))
            .await
    }
}

/// The API as a machine with a write token (created by the signed-in admin) calls it.
pub async fn writer(base: &str) -> Api {
    let browser = super::signed_in(base).await;
    let token = create_token(&browser, "mes", "write").await;
    Api::new(base, Some(&token))
}

/// Opens a session on `robot` at `station-1`; returns its id and the session document.
pub async fn create_session(
    api: &Api,
    robot: &str,
    layout: &str,
    frame_name: &str,
) -> (i64, Value) {
    let created = api
        .post(
            "/api/v1/sessions",
            json!({"robot": robot, "station": "station-1", "frame_name": frame_name, "layout": layout}),
        )
        .await;
    assert_eq!(created.status, StatusCode::CREATED, "{}", created.json);
    (created.json["id"].as_i64().unwrap(), created.json)
}

/// Asks for a capture of `marker` from the robot and checks it is refused because the robot
/// is not connected; returns the reason given.
pub async fn capture_refused_offline(api: &Api, session: i64, marker: &str) -> String {
    let refused = api
        .post(
            &format!("/api/v1/sessions/{session}/captures"),
            json!({"marker": marker}),
        )
        .await;
    assert_problem(
        &refused,
        StatusCode::SERVICE_UNAVAILABLE,
        "robot_not_connected",
    );
    refused.json["detail"].as_str().unwrap().to_owned()
}

/// Guides the simulated robot onto each marker with the simulator controls and captures it
/// from the robot, in order.
pub async fn guide_and_capture(api: &Api, id: i64, markers: &[impl AsRef<str>]) {
    for marker in markers {
        let marker = marker.as_ref();
        for step in ["sim/guide", "captures"] {
            let r = api
                .post(
                    &format!("/api/v1/sessions/{id}/{step}"),
                    json!({"marker": marker}),
                )
                .await;
            assert!(r.status.is_success(), "{step} {marker}: {}", r.json);
        }
    }
}

/// Polls a verification run until it has stopped (completed, cancelled, interrupted).
pub async fn until_stopped(api: &Api, id: i64) -> Value {
    for _ in 0..1200 {
        let r = api.get(&format!("/api/v1/verifications/{id}")).await;
        assert_eq!(r.status, StatusCode::OK, "{}", r.json);
        if !matches!(r.json["state"].as_str(), Some("running" | "paused")) {
            return r.json;
        }
        tokio::time::sleep(std::time::Duration::from_millis(25)).await;
    }
    panic!("run {id} did not stop");
}

/// Sets station-1's target accuracy over its work area, mm, through the API (a supervisor's
/// or an admin's `api`).
pub async fn set_target(api: &Api, accuracy_mm: f64) {
    let request = api.request(Method::PUT, "/api/v1/stations/station-1/target");
    let set = api
        .send(request.json(&json!({"accuracy_mm": accuracy_mm})))
        .await;
    assert_eq!(set.status, StatusCode::OK, "{}", set.json);
}

/// Captures `marker` of session `id` at `robot` (mm, measured elsewhere); asserts 201 and
/// returns the session state the API answers.
pub async fn capture_at(api: &Api, id: i64, marker: &str, robot: [f64; 3]) -> Value {
    let r = api
        .post(
            &format!("/api/v1/sessions/{id}/captures"),
            json!({"marker": marker, "robot": robot}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{marker}: {}", r.json);
    r.json
}

/// Calibrates `layout` on `sim-1` through the API (each marker guided to with the simulator
/// controls, then captured from the robot), accepts it and returns the frame version's id.
pub async fn accept_guided(api: &Api, layout: &str, frame_name: &str) -> i64 {
    let (id, created) = create_session(api, "sim-1", layout, frame_name).await;
    let markers: Vec<String> = created["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap().to_owned())
        .collect();
    guide_and_capture(api, id, &markers).await;
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    accepted.json["id"].as_i64().unwrap()
}
