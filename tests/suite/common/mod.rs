//! Starts the real server on port 0 with a fresh SQLite file and drives it like a browser:
//! a cookie store, forms posted with the CSRF token parsed out of the page.

pub mod api;
pub mod fake_robot;
pub mod ros;
pub mod ros2;
pub mod ros_graph;
pub mod rosbridge_server;
pub mod simulator;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use reqwest::{Client, StatusCode};
use uframe::config::{RobotSettings, Settings};
use uframe::fleet::{Fleet, FleetRobot};
use uframe::server::{self, RunningServer};

pub use fake_robot::FakeRobot;

pub const ADMIN_PASSWORD: &str = "admin-test-password";

/// The markers of the five-point layouts, in capture order.
pub const FIVE: [&str; 5] = ["P1", "P2", "P3", "P4", "P5"];

/// `iso5-close`'s markers at their user positions, mm: robot positions of an exact capture
/// with the identity frame.
pub const CLOSE_FIVE_MM: [(&str, [f64; 3]); 5] = [
    ("P1", [0.0, 0.0, 0.0]),
    ("P2", [200.0, 0.0, 0.0]),
    ("P3", [200.0, 150.0, 0.0]),
    ("P4", [0.0, 150.0, 0.0]),
    ("P5", [100.0, 75.0, 0.0]),
];

pub struct TestServer {
    pub server: RunningServer,
    pub base: String,
    pub robot: Arc<FakeRobot>,
}

pub fn settings(database: &Path) -> Settings {
    Settings {
        bind: "127.0.0.1:0".parse().unwrap(),
        database: database.to_owned(),
        admin_password: Some(ADMIN_PASSWORD.into()),
        ..Settings::default()
    }
}

pub async fn start(database: &Path, robot: Arc<FakeRobot>) -> TestServer {
    let fleet = Fleet::new([FleetRobot {
        settings: RobotSettings::default_sim(),
        backend: robot.clone(),
    }]);
    let server = server::start(settings(database), fleet)
        .await
        .expect("server starts");
    let base = format!("http://{}", server.addr);
    TestServer {
        server,
        base,
        robot,
    }
}

/// The server as `uframe serve` builds it from settings: the real simulator, at full speed.
pub async fn start_on_simulator(database: &Path) -> (RunningServer, String) {
    start_on_simulator_at(database, 0.0).await
}

/// The same at `time_scale` (0: instantaneous; a little more to watch a run mid-way).
pub async fn start_on_simulator_at(database: &Path, time_scale: f64) -> (RunningServer, String) {
    let mut settings = settings(database);
    settings.robots[0].sim.time_scale = time_scale;
    let (server, base, _) = start_with(settings).await;
    (server, base)
}

/// The server with these settings' robots, as `uframe serve` builds them; also returns the
/// fleet, so a test can act as the robot's surroundings (move it onto a marker).
pub async fn start_with(settings: Settings) -> (RunningServer, String, Fleet) {
    let fleet = Fleet::from_settings(&settings).expect("the robots start");
    let server = server::start(settings, fleet.clone())
        .await
        .expect("server starts");
    let base = format!("http://{}", server.addr);
    (server, base, fleet)
}

pub fn db_path(dir: &tempfile::TempDir) -> PathBuf {
    dir.path().join("uframe.db")
}

/// The built `uframe` binary, as a command to run.
pub fn uframe() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("uframe").unwrap()
}

/// The value of the first `<input name=NAME value=...>` in a page.
pub fn field(html: &str, name: &str) -> String {
    let key = format!("name=\"{name}\" value=\"");
    let start = html
        .find(&key)
        .unwrap_or_else(|| panic!("no field {name} in\n{html}"))
        + key.len();
    let end = html[start..].find('"').unwrap() + start;
    html[start..end].to_owned()
}

/// A browser signed in as the admin, on the home page with its "New calibration" action.
pub async fn signed_in(base: &str) -> Browser {
    let browser = Browser::new(base);
    let home = browser.login("admin", ADMIN_PASSWORD).await;
    assert_eq!(home.status, StatusCode::OK, "{}", home.html);
    assert!(
        home.html.contains("data-testid=\"new-calibration\""),
        "{}",
        home.html
    );
    browser
}

/// A browser: cookie store, follows redirects.
pub struct Browser {
    pub client: Client,
    pub base: String,
}

pub struct Page {
    pub status: StatusCode,
    pub url: String,
    pub html: String,
}

impl Browser {
    pub fn new(base: &str) -> Self {
        Self {
            client: Client::builder().cookie_store(true).build().unwrap(),
            base: base.to_owned(),
        }
    }

    pub async fn get(&self, path: &str) -> Page {
        let response = self
            .client
            .get(format!("{}{path}", self.base))
            .send()
            .await
            .unwrap();
        page(response).await
    }

    pub async fn post(&self, path: &str, form: &[(&str, &str)]) -> Page {
        let response = self
            .client
            .post(format!("{}{path}", self.base))
            .form(form)
            .send()
            .await
            .unwrap();
        page(response).await
    }

    pub async fn login(&self, name: &str, secret: &str) -> Page {
        let login = self.get("/login").await;
        let token = field(&login.html, "login_token");
        self.post(
            "/login",
            &[("login_token", &token), ("name", name), ("secret", secret)],
        )
        .await
    }

    /// The CSRF token of the signed-in session, read from the home page.
    pub async fn csrf(&self) -> String {
        field(&self.get("/").await.html, "csrf")
    }

    /// Submits the Start screen for sim-1 at station-1; the page it lands on.
    pub async fn submit_start(&self, layout: &str, frame_name: &str) -> Page {
        let start = self.get("/wizard/new").await;
        assert_eq!(start.status, StatusCode::OK, "{}", start.html);
        let csrf = field(&start.html, "csrf");
        let opened = field(&start.html, "opened_at");
        self.post(
            "/wizard",
            &[
                ("csrf", &csrf),
                ("opened_at", &opened),
                ("robot", "sim-1"),
                ("station", "station-1"),
                ("frame_name", frame_name),
                ("layout", layout),
            ],
        )
        .await
    }

    /// Starts a session and returns its id (the page lands on Placement).
    pub async fn start_session(&self, layout: &str, frame_name: &str) -> i64 {
        let placed = self.submit_start(layout, frame_name).await;
        assert_eq!(placed.status, StatusCode::OK, "{}", placed.html);
        assert!(placed.url.ends_with("/placement"), "{}", placed.url);
        placed
            .url
            .trim_end_matches("/placement")
            .rsplit('/')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    }

    /// Guides the simulated robot to `guide_to` and captures it as `capture_as`.
    pub async fn guide_and_capture(&self, id: i64, guide_to: &str, capture_as: &str) -> Page {
        let csrf = self.csrf().await;
        let guided = self
            .post(
                &format!("/wizard/{id}/guide"),
                &[("csrf", &csrf), ("marker", guide_to)],
            )
            .await;
        assert_eq!(guided.status, StatusCode::OK, "{}", guided.html);
        self.post(
            &format!("/wizard/{id}/capture"),
            &[("csrf", &csrf), ("marker", capture_as)],
        )
        .await
    }

    pub async fn action(&self, id: i64, action: &str) -> Page {
        let csrf = self.csrf().await;
        self.post(&format!("/wizard/{id}/{action}"), &[("csrf", &csrf)])
            .await
    }
}

async fn page(response: reqwest::Response) -> Page {
    Page {
        status: response.status(),
        url: response.url().to_string(),
        html: response.text().await.unwrap(),
    }
}

/// A running reference run on sim-1 written straight into the store, beside whatever else is
/// open: the state a database from before "one robot, one job" can hold. Returns its id.
pub async fn live_run_beside(store: &uframe::store::Store) -> i64 {
    use uframe::iso9283::{Measurement, Pose, RunKind, RunSpec, Target};
    let spec = RunSpec {
        kind: RunKind::Reference,
        poses: vec![Pose {
            name: "C1".into(),
            target: Target::RobotMm(nalgebra::Vector3::new(500.0, 0.0, 100.0)),
        }],
        cycles: 30,
        measurement: Measurement::Probe1d,
    };
    store
        .create_verification_run(uframe::store::NewVerificationRun {
            robot: "sim-1",
            frame_version_id: None,
            session_id: None,
            spec: &spec,
            created_by: 1,
        })
        .await
        .unwrap()
}
