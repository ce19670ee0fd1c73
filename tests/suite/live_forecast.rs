//! The forecast again from the fourth capture: the capture noise the residual heights show,
//! pooled with the one assumed, on the capture screen and in the session's API view.

use serde_json::Value;

use crate::common::api::{Api, capture_at, create_session, guide_and_capture};
use crate::common::{self, signed_in};

/// σ a capture's height is assumed to scatter by on `sim-1`: its touch σ (0.03 mm) and the
/// robot's own (RP 0.08 mm over 2.607), mm.
fn assumed_sigma_mm() -> f64 {
    0.03f64.hypot(0.08 / 2.607_289)
}

#[tokio::test]
async fn from_the_fourth_capture_the_residuals_update_the_expected_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::of_browser(&browser).await;
    let (id, created) = create_session(&api, "sim-1", "iso5-close", "live").await;
    assert_eq!(created["expected"], Value::Null, "{created}");

    // Typed positions at the identity frame: three captures define the frame exactly.
    let mut last = Value::Null;
    for (marker, robot) in [
        ("P1", [0.0, 0.0, 0.0]),
        ("P2", [200.0, 0.0, 0.0]),
        ("P3", [200.0, 150.0, 0.0]),
    ] {
        last = capture_at(&api, id, marker, robot).await;
    }
    assert_eq!(last["expected"], Value::Null, "{last}");

    // P4 0.4 mm too high: one residual degree of freedom, r² summing to 0.04 mm² (a plane
    // through four corners leaves ±0.1 mm at each).
    let fourth = capture_at(&api, id, "P4", [0.0, 150.0, 0.4]).await;
    let expected = &fourth["expected"];
    assert_eq!(expected["captures"], 4, "{fourth}");
    assert_eq!(expected["noise"]["residual_dof"], 1, "{fourth}");
    let number = |v: &Value| v.as_f64().unwrap();
    let assumed = assumed_sigma_mm();
    assert!((number(&expected["noise"]["assumed_sigma_mm"]) - assumed).abs() < 1e-6);
    assert!(
        (number(&expected["noise"]["observed_sigma_mm"]) - 0.2).abs() < 1e-6,
        "{fourth}"
    );
    let pooled = ((2.0 * assumed.powi(2) + 0.04) / 3.0).sqrt();
    assert!(
        (number(&expected["noise"]["sigma_mm"]) - pooled).abs() < 1e-6,
        "{fourth}"
    );
    // Five times the assumed noise: far from the robot's own repeatability now.
    let before = api
        .get("/api/v1/layouts/iso5-close/forecast?robot=sim-1")
        .await
        .json;
    let ratio = number(&expected["ratio_to_reference"]);
    assert!(
        ratio > 2.0 * number(&before["ratio_to_reference"]),
        "{ratio} {before}"
    );

    let page = browser.get(&format!("/wizard/{id}/capture")).await;
    let shown =
        format!("<strong>{ratio:.2} ×</strong> the robot's own repeatability once all 5 markers");
    assert!(
        page.html.contains("data-testid=\"expected-now\""),
        "{}",
        page.html
    );
    assert!(page.html.contains(&shown), "{shown}: {}", page.html);
    assert!(
        page.html.contains(&format!("σ {pooled:.3} mm")),
        "{}",
        page.html
    );
    server.stop().await.unwrap();
}

/// Nine guided captures on the simulator: `(forecast before, after)` ratio and the noise
/// estimate, on a table bowed by `bow_mm`.
async fn grid9_guided(bow_mm: f64) -> (f64, f64, Value) {
    let dir = tempfile::tempdir().unwrap();
    let mut settings = common::settings(&common::db_path(&dir));
    settings.robots[0].sim.time_scale = 0.0;
    settings.robots[0].sim.table_bow_mm = bow_mm;
    let (server, base, _) = common::start_with(settings).await;
    let api = Api::of_browser(&signed_in(&base).await).await;
    let before = api
        .get("/api/v1/layouts/grid9/forecast?robot=sim-1")
        .await
        .json["ratio_to_reference"]
        .as_f64()
        .unwrap();
    let (id, created) = create_session(&api, "sim-1", "grid9", "live-sim").await;
    let markers: Vec<String> = created["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap().to_owned())
        .collect();
    guide_and_capture(&api, id, &markers).await;
    let view = api.get(&format!("/api/v1/sessions/{id}")).await.json;
    let expected = view["expected"].clone();
    assert_eq!(expected["captures"], 9, "{view}");
    let after = expected["ratio_to_reference"].as_f64().unwrap();
    eprintln!(
        "grid9, table bow {bow_mm} mm: forecast {before:.3}, after 9 captures {after:.3}: {expected}"
    );
    server.stop().await.unwrap();
    (before, after, expected["noise"].clone())
}

/// On a flat simulated table the residuals come near the assumed noise and the updated ratio
/// stays near the forecast; on the simulator's bowed table (0.3 mm) they show the bow, which
/// no rigid frame removes, as noise well above the assumed.
#[tokio::test]
async fn guided_captures_show_the_noise_the_simulated_table_has() {
    let (before, after, noise) = grid9_guided(0.0).await;
    assert!(
        (after / before - 1.0).abs() < 0.35,
        "{before} → {after}: {noise}"
    );
    let (_, _, bowed) = grid9_guided(0.3).await;
    let sigma = |n: &Value, key: &str| n[key].as_f64().unwrap();
    assert!(
        sigma(&bowed, "observed_sigma_mm") > 2.0 * sigma(&bowed, "assumed_sigma_mm"),
        "{bowed}"
    );
}
