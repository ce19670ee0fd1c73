//! A five-point calibration on the simulator, completed by taps in headless Chromium at tablet
//! size (800 × 1280, portrait), with a screenshot of every step under
//! `target/tmp/screenshots/`. Needs Debian's `chromium` and `chromium-driver`: without them
//! the test is skipped with the reason printed, except where `CI` (or
//! `UFRAME_REQUIRE_BROWSER`) is set, where it fails. Every page it visits, the supervisor's
//! and the admin's included, must load without a Content-Security-Policy violation.

use crate::common::{self, FIVE};

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use fantoccini::wd::WebDriverCompatibleCommand;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::json;

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// Whether a missing browser must fail the test instead of skipping it.
fn browser_required() -> bool {
    ["CI", "UFRAME_REQUIRE_BROWSER"].iter().any(|v| {
        std::env::var(v)
            .map(|v| !v.is_empty() && v != "0" && v != "false")
            .unwrap_or(false)
    })
}

/// chromedriver, stopped when dropped.
pub(crate) struct Driver {
    child: Child,
    url: String,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub(crate) async fn start_driver() -> Option<Driver> {
    for path in [CHROMIUM, CHROMEDRIVER] {
        if !std::path::Path::new(path).exists() {
            let why = format!("{path} is missing (apt-get install chromium chromium-driver)");
            assert!(!browser_required(), "browser test required but {why}");
            eprintln!("SKIPPED browser test: {why}");
            return None;
        }
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port");
    let child = Command::new(CHROMEDRIVER)
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromedriver starts");
    let driver = Driver {
        child,
        url: format!("http://127.0.0.1:{port}"),
    };
    for _ in 0..100 {
        if tokio::net::TcpStream::connect(("127.0.0.1", port))
            .await
            .is_ok()
        {
            return Some(driver);
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("chromedriver did not listen on port {port}");
}

pub(crate) async fn open_browser(driver: &Driver, width: u32, height: u32) -> Client {
    let caps = json!({
        "goog:chromeOptions": {
            "binary": CHROMIUM,
            "args": [
                "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--disable-quic", "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync",
                format!("--window-size={width},{height}"),
            ],
        },
        // The console, where Chromium reports what the Content-Security-Policy blocked.
        "goog:loggingPrefs": { "browser": "ALL" },
    });
    let caps = match caps {
        serde_json::Value::Object(map) => map,
        _ => unreachable!("built as an object"),
    };
    ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&driver.url)
        .await
        .expect("chromium starts under chromedriver")
}

fn screenshot_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("screenshots");
    std::fs::create_dir_all(&dir).expect("screenshot folder");
    dir
}

/// Saves a screenshot of the page, after checking that nothing on it (or on the pages since
/// the last check) was blocked by the Content-Security-Policy.
pub(crate) async fn screenshot(client: &Client, name: &str) {
    assert_no_csp_violation(client, name).await;
    let png = client.screenshot().await.expect("screenshot");
    std::fs::write(screenshot_dir().join(format!("{name}.png")), png).expect("write screenshot");
}

/// chromedriver's console log since the last read (the log empties on every read).
#[derive(Debug)]
struct BrowserLog;

impl WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base: &url::Url,
        session: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base.join(&format!("session/{}/se/log", session.unwrap_or_default()))
    }

    fn method_and_body(&self, _: &url::Url) -> (axum::http::Method, Option<String>) {
        (
            axum::http::Method::POST,
            Some(json!({"type": "browser"}).to_string()),
        )
    }
}

pub(crate) async fn assert_no_csp_violation(client: &Client, page: &str) {
    let log = client.issue_cmd(BrowserLog).await.expect("the browser log");
    let violations: Vec<&str> = log
        .as_array()
        .expect("log entries")
        .iter()
        .filter_map(|entry| entry["message"].as_str())
        .filter(|message| message.contains("Content Security Policy"))
        .collect();
    assert!(violations.is_empty(), "{page}: {violations:#?}");
}

/// Opens `path` as the signed-in user, waits for its `content` and checks that the page
/// loaded without a CSP violation.
async fn visit(client: &Client, base: &str, path: &str, content: &str) {
    client.goto(&format!("{base}{path}")).await.unwrap();
    client
        .wait()
        .at_most(Duration::from_secs(10))
        .for_element(Locator::Css(content))
        .await
        .unwrap_or_else(|e| panic!("{path} has no {content}: {e}"));
    assert_no_csp_violation(client, path).await;
}

/// Taps a button or link that loads a new page, and waits until the new page has replaced
/// the old one (the old document's elements go stale).
pub(crate) async fn tap(client: &Client, testid: &str) {
    let old_page = client.find(Locator::Css("html")).await.expect("a page");
    find(client, testid).await.click().await.expect("tap");
    for _ in 0..200 {
        if old_page.tag_name().await.is_err() {
            return;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("tapping {testid} did not load a page");
}

/// Taps a control that stays on the page (a radio button), scrolled to the middle of the
/// screen first, clear of the sticky action bar at the bottom.
pub(crate) async fn choose(client: &Client, testid: &str) {
    let control = find(client, testid).await;
    let script = "arguments[0].scrollIntoView({block: 'center'});";
    let arg = serde_json::to_value(&control).expect("an element as a script argument");
    client.execute(script, vec![arg]).await.expect("scrolled");
    control.click().await.expect("tap");
}

pub(crate) async fn find(client: &Client, testid: &str) -> fantoccini::elements::Element {
    let selector = format!("[data-testid='{testid}']");
    client
        .wait()
        .at_most(Duration::from_secs(10))
        .for_element(Locator::Css(&selector))
        .await
        .unwrap_or_else(|e| panic!("no {selector}: {e}"))
}

pub(crate) async fn text_of(client: &Client, testid: &str) -> String {
    find(client, testid).await.text().await.expect("text")
}

/// Waits until the live state on the capture screen says the robot stands still (up to 30 s:
/// the whole suite shares two cores with the browsers, and a busy run once needed over 10 s).
pub(crate) async fn wait_until_still(client: &Client) {
    let mut state = String::new();
    for _ in 0..300 {
        state = text_of(client, "motion").await;
        if state.to_lowercase().contains("still") {
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("the capture screen never showed the robot as still in 30 s; it said {state:?}");
}

/// Signs in as the admin from the login page the browser is on.
pub(crate) async fn sign_in(client: &Client) {
    find(client, "login-name")
        .await
        .send_keys("admin")
        .await
        .unwrap();
    find(client, "login-secret")
        .await
        .send_keys(common::ADMIN_PASSWORD)
        .await
        .unwrap();
    tap(client, "login-submit").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn five_point_calibration_by_taps_at_tablet_size() {
    let Some(driver) = start_driver().await else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let client = open_browser(&driver, 800, 1280).await;

    client.goto(&format!("{base}/")).await.unwrap();
    screenshot(&client, "0-login").await;
    sign_in(&client).await;
    tap(&client, "new-calibration").await;
    screenshot(&client, "1-start").await;
    choose(&client, "layout-iso5-close").await;
    tap(&client, "start").await;

    text_of(&client, "layout-drawing").await;
    screenshot(&client, "2-placement").await;
    tap(&client, "confirm-placement").await;

    for (i, marker) in FIVE.iter().enumerate() {
        let current = client
            .wait()
            .at_most(Duration::from_secs(10))
            .for_element(Locator::Css("[data-testid='current-marker']"))
            .await
            .unwrap();
        assert_eq!(
            current.attr("data-marker").await.unwrap().as_deref(),
            Some(*marker)
        );
        tap(&client, "guide").await;
        wait_until_still(&client).await;
        if i == 3 {
            // From the third capture on, the screen predicts where the next marker is.
            assert!(text_of(&client, "predicted").await.contains("mm"));
            screenshot(&client, "3-capture-with-prediction").await;
        }
        tap(&client, "capture").await;
        if i + 1 < FIVE.len() {
            let count = text_of(&client, "capture-count").await;
            assert_eq!(count, format!("{} of 5", i + 1));
        }
        if i == 0 {
            screenshot(&client, "3-capture").await;
        }
    }
    // The last capture computes the frame: the result screen follows without a tap.

    let verdict = client
        .wait()
        .at_most(Duration::from_secs(10))
        .for_element(Locator::Css("[data-testid='verdict']"))
        .await
        .unwrap();
    let level = verdict
        .attr("data-level")
        .await
        .unwrap()
        .unwrap_or_default();
    assert!(
        ["green", "amber", "red"].contains(&level.as_str()),
        "{level}"
    );
    assert!(text_of(&client, "rms").await.ends_with("mm"));
    screenshot(&client, "4-result").await;
    // The verdict and the one action are in view together, in portrait and in landscape.
    for (width, height) in [(1280, 800), (800, 1280)] {
        client.set_window_size(width, height).await.unwrap();
        let in_view = client
            .execute(
                "window.scrollTo(0, 0);
                 const v = document.querySelector(\"[data-testid='verdict']\").getBoundingClientRect();
                 const a = document.querySelector(\"[data-testid='actions']\").getBoundingClientRect();
                 return v.top >= 0 && a.bottom <= window.innerHeight;",
                vec![],
            )
            .await
            .unwrap();
        assert_eq!(
            in_view,
            json!(true),
            "verdict and action not both in view at {width} × {height}"
        );
        screenshot(&client, &format!("4-result-{width}x{height}")).await;
    }
    // Discard asks first; "No" goes back to the result.
    tap(&client, "discard").await;
    screenshot(&client, "4-discard-confirm").await;
    tap(&client, "keep").await;
    if level == "red" {
        // The simulator's noise can give a red result now and then: as an admin, with a reason.
        find(&client, "reason")
            .await
            .send_keys("the browser walk accepts whatever the simulator gives")
            .await
            .unwrap();
        tap(&client, "accept-red").await;
    } else {
        tap(&client, "accept").await;
    }
    assert_eq!(text_of(&client, "frame-version").await, "1");
    screenshot(&client, "5-accepted").await;
    let verify = find(&client, "verify-frame")
        .await
        .attr("href")
        .await
        .unwrap();
    let frame = verify.unwrap_or_default().replace("/verify", "");

    // A second calibration's screens in landscape, and the capture screen on a phone.
    client.set_window_size(1280, 800).await.unwrap();
    tap(&client, "new-calibration").await;
    screenshot(&client, "6-start-landscape").await;
    tap(&client, "start").await;
    tap(&client, "confirm-placement").await;
    tap(&client, "guide").await;
    wait_until_still(&client).await;
    screenshot(&client, "7-capture-landscape").await;
    client.set_window_size(390, 844).await.unwrap();
    screenshot(&client, "8-capture-phone").await;
    let overflow = client
        .execute("return document.documentElement.scrollWidth;", vec![])
        .await
        .unwrap();
    assert!(
        overflow.as_f64().unwrap_or(f64::MAX) <= 390.0,
        "the page is {overflow} px wide on a 390 px phone"
    );
    // The Capture button fits the phone's width.
    let capture = find(&client, "capture").await;
    let (_, _, width, _) = capture.rectangle().await.unwrap();
    assert!(width <= 390.0, "{width}");
    assert_no_csp_violation(&client, "the second calibration").await;

    // The supervisor's and the admin's pages.
    client.set_window_size(1280, 800).await.unwrap();
    for (path, content) in [
        ("/history", "[data-testid='history']"),
        ("/times", "[data-testid='step-times']"),
        ("/methods", "[data-testid='layout-iso5-close']"),
        ("/drift", "[data-testid^='drift-']"),
        (frame.as_str(), "[data-testid='matrix']"),
        ("/layouts", "[data-testid='layout-create']"),
        ("/admin/tokens", "[data-testid='create-token']"),
        // Built by api-docs.js from the OpenAPI document.
        ("/api/docs", "details.api-op"),
    ] {
        visit(&client, &base, path, content).await;
    }

    client.close().await.unwrap();
    server.stop().await.unwrap();
}

/// The two tablet screens the line uses: portrait and landscape.
const TABLET: [(u32, u32); 2] = [(800, 1280), (1280, 800)];

/// Saves a screenshot as `legible-NAME.png` in the system's temporary folder, after the CSP
/// check, for a person to look at.
async fn legible_screenshot(client: &Client, name: &str) {
    assert_no_csp_violation(client, name).await;
    let png = client.screenshot().await.expect("screenshot");
    let path = std::env::temp_dir().join(format!("legible-{name}.png"));
    std::fs::write(path, png).expect("write screenshot");
}

/// Runs `script` (which returns a JSON value) on the page.
async fn measure(client: &Client, script: &str) -> serde_json::Value {
    client
        .execute(script, vec![])
        .await
        .expect("the script runs")
}

/// The drawing's labels as drawn: the smallest on-screen font size (CSS px: the size in
/// drawing units times the SVG's scale), and every pair of things that overlap on screen
/// (a marker's label block, an axis label, an axis arrow).
const DRAWING_LABELS: &str = r#"
    const svg = document.querySelector("[data-testid='layout-drawing']");
    svg.scrollIntoView();
    const scale = svg.getScreenCTM().a;
    const texts = Array.from(svg.querySelectorAll("text"));
    const smallest = Math.min(...texts.map(t => parseFloat(getComputedStyle(t).fontSize) * scale));
    const union = rects => rects.reduce((a, r) => ({
        left: Math.min(a.left, r.left), right: Math.max(a.right, r.right),
        top: Math.min(a.top, r.top), bottom: Math.max(a.bottom, r.bottom)}));
    const things = [];
    svg.querySelectorAll("g.marker").forEach(g => things.push(["label of " + g.dataset.marker,
        union(Array.from(g.querySelectorAll("text")).map(t => t.getBoundingClientRect()))]));
    svg.querySelectorAll("text.axis-label").forEach(t => things.push([t.textContent, t.getBoundingClientRect()]));
    svg.querySelectorAll("line.axis").forEach(l => things.push([l.dataset.testid, l.getBoundingClientRect()]));
    const overlaps = [];
    for (let i = 0; i < things.length; i++) for (let j = i + 1; j < things.length; j++) {
        const [a, ra] = things[i], [b, rb] = things[j];
        if (ra.left < rb.right && rb.left < ra.right && ra.top < rb.bottom && rb.top < ra.bottom)
            overlaps.push(a + " / " + b);
    }
    return {smallest, overlaps, compared: things.length};
"#;

async fn assert_drawing_legible(client: &Client, screen: &str) {
    let drawn = measure(client, DRAWING_LABELS).await;
    let smallest = drawn["smallest"].as_f64().unwrap();
    eprintln!("{screen}: smallest drawing label {smallest:.1} px");
    assert!(
        smallest >= 18.0,
        "{screen}: a drawing label is {smallest:.1} px: {drawn}"
    );
    // Five markers' labels, "+X", "+Y" and the two arrows.
    assert!(drawn["compared"].as_u64() >= Some(9), "{screen}: {drawn}");
    assert_eq!(drawn["overlaps"], json!([]), "{screen}: {drawn}");
}

/// The font size, CSS px, of the element `testid`.
async fn font_px(client: &Client, testid: &str) -> f64 {
    let script = format!(
        "const e = document.querySelector(\"[data-testid='{testid}']\"); \
         return parseFloat(getComputedStyle(e).fontSize);"
    );
    measure(client, &script).await.as_f64().unwrap()
}

/// Moves the keyboard focus with Tab until it is on `testid`; its focus ring as drawn.
async fn focus_ring_by_keyboard(client: &Client, testid: &str) -> serde_json::Value {
    measure(
        client,
        "document.activeElement.blur(); window.scrollTo(0, 0); return 0;",
    )
    .await;
    for _ in 0..60 {
        let on = client.active_element().await.unwrap();
        if on.attr("data-testid").await.unwrap().as_deref() == Some(testid) {
            break;
        }
        on.send_keys(&fantoccini::key::Key::Tab.to_string())
            .await
            .unwrap();
    }
    measure(
        client,
        "const e = document.activeElement; const s = getComputedStyle(e);
         return {testid: e.dataset.testid, visible: e.matches(':focus-visible'),
                 width: parseFloat(s.outlineWidth), style: s.outlineStyle,
                 colour: s.outlineColor, background: s.backgroundColor,
                 offset: parseFloat(s.outlineOffset)};",
    )
    .await
}

/// Issue 13, point 10 and the frame-name rule of point 9, measured in Chromium at both
/// tablet sizes: drawing labels of 18 px or more that overlap nothing, a focus ring of 3 px
/// or more on a primary button, key figures of 32 px or more, the frame-name rule in view.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn legible_at_arms_length_in_portrait_and_landscape() {
    let Some(driver) = start_driver().await else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let client = open_browser(&driver, 800, 1280).await;
    client.goto(&format!("{base}/login")).await.unwrap();
    sign_in(&client).await;

    // Start: the frame-name rule beside the field and in its title; a ring on Start.
    for (width, height) in TABLET {
        client.set_window_size(width, height).await.unwrap();
        visit(
            &client,
            &base,
            "/wizard/new",
            "[data-testid='frame-name-rule']",
        )
        .await;
        let hint = measure(
            &client,
            "const h = document.querySelector(\"[data-testid='frame-name-rule']\");
             const r = h.getBoundingClientRect(); const s = getComputedStyle(h);
             const input = document.querySelector(\"[data-testid='frame-name']\");
             return {text: h.textContent, height: r.height, width: r.width,
                     shown: s.display !== 'none' && s.visibility === 'visible' && parseFloat(s.opacity) > 0,
                     size: parseFloat(s.fontSize), title: input.title,
                     below_field: r.top >= input.getBoundingClientRect().bottom};",
        )
        .await;
        assert!(
            hint["shown"] == json!(true) && hint["height"].as_f64().unwrap() > 0.0,
            "{hint}"
        );
        assert!(hint["size"].as_f64().unwrap() >= 16.0, "{hint}");
        assert!(hint["below_field"] == json!(true), "{hint}");
        assert!(
            hint["text"].as_str().unwrap().contains("no spaces"),
            "{hint}"
        );
        assert!(
            hint["title"].as_str().unwrap().contains("no spaces"),
            "{hint}"
        );
        let ring = focus_ring_by_keyboard(&client, "start").await;
        eprintln!("{width} × {height}: focus ring on Start {ring}");
        assert_eq!(ring["testid"], "start", "{ring}");
        assert_eq!(ring["visible"], json!(true), "{ring}");
        assert!(ring["width"].as_f64().unwrap() >= 3.0, "{ring}");
        assert_eq!(ring["style"], "solid", "{ring}");
        assert_ne!(ring["colour"], ring["background"], "{ring}");
        legible_screenshot(&client, &format!("start-focus-{width}x{height}")).await;
    }
    // The browser's own refusal of a bad name says the rule (the title), and so does the
    // server's.
    let name = find(&client, "frame-name").await;
    name.clear().await.unwrap();
    name.send_keys("table A").await.unwrap();
    let refused = measure(
        &client,
        "const i = document.querySelector(\"[data-testid='frame-name']\");
         return {valid: i.checkValidity(), title: i.title};",
    )
    .await;
    assert_eq!(refused["valid"], json!(false), "{refused}");
    measure(
        &client,
        "document.querySelector(\"[data-testid='frame-name']\").removeAttribute('pattern'); return 0;",
    )
    .await;
    tap(&client, "start").await;
    assert!(
        text_of(&client, "start-refused")
            .await
            .contains("no spaces")
    );
    assert_eq!(
        find(&client, "frame-name")
            .await
            .prop("value")
            .await
            .unwrap()
            .as_deref(),
        Some("table A")
    );
    legible_screenshot(&client, "start-refused").await;
    let name = find(&client, "frame-name").await;
    name.clear().await.unwrap();
    name.send_keys("table-A").await.unwrap();
    tap(&client, "start").await;
    tap(&client, "confirm-placement").await;

    // Capture: the drawing's labels, in portrait (where it is smallest) and landscape.
    for (i, _) in FIVE.iter().enumerate() {
        tap(&client, "guide").await;
        wait_until_still(&client).await;
        if i == 0 {
            for (width, height) in TABLET {
                client.set_window_size(width, height).await.unwrap();
                assert_drawing_legible(&client, &format!("capture {width} × {height}")).await;
                legible_screenshot(&client, &format!("capture-{width}x{height}")).await;
            }
        }
        tap(&client, "capture").await;
    }

    // Result (the last capture computed it): the residual drawing and the key figures.
    for (width, height) in TABLET {
        client.set_window_size(width, height).await.unwrap();
        find(&client, "verdict").await;
        assert_drawing_legible(&client, &format!("result {width} × {height}")).await;
        for figure in ["key-expected-error", "key-ratio", "key-rms"] {
            let px = font_px(&client, figure).await;
            eprintln!("{width} × {height}: {figure} {px} px");
            assert!(px >= 32.0, "{figure} is {px} px at {width} × {height}");
        }
        measure(&client, "window.scrollTo(0, 0); return 0;").await;
        legible_screenshot(&client, &format!("result-{width}x{height}")).await;
    }
    let level = find(&client, "verdict")
        .await
        .attr("data-level")
        .await
        .unwrap();
    if level.as_deref() == Some("red") {
        find(&client, "reason")
            .await
            .send_keys("the legibility walk accepts whatever the simulator gives")
            .await
            .unwrap();
        tap(&client, "accept-red").await;
    } else {
        let ring = focus_ring_by_keyboard(&client, "accept").await;
        assert!(ring["width"].as_f64().unwrap() >= 3.0, "{ring}");
        tap(&client, "accept").await;
    }

    // Done: the accepted frame's figures, large.
    for (width, height) in TABLET {
        client.set_window_size(width, height).await.unwrap();
        let px = font_px(&client, "key-expected-error").await;
        assert!(
            px >= 32.0,
            "done: expected error is {px} px at {width} × {height}"
        );
        legible_screenshot(&client, &format!("done-{width}x{height}")).await;
    }

    // Times: m:ss on the charts as in the tables.
    for (width, height) in TABLET {
        client.set_window_size(width, height).await.unwrap();
        visit(&client, &base, "/times", "[data-testid='trend-chart']").await;
        measure(
            &client,
            "document.querySelector(\"[data-testid='times-chart']\").scrollIntoView(); return 0;",
        )
        .await;
        legible_screenshot(&client, &format!("times-{width}x{height}")).await;
    }

    client.close().await.unwrap();
    server.stop().await.unwrap();
}
