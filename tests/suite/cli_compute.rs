//! The built `uframe` binary on files and stdin: the JSON contract and every error path.

use serde_json::{Value, json};

use crate::common::uframe;

fn five_points() -> Value {
    // A frame shifted to (450, -150, 20) and turned 90° about z: robot = (450 − y, −150 + x, 20).
    let users = [
        [0.0, 0.0],
        [200.0, 0.0],
        [200.0, 150.0],
        [0.0, 150.0],
        [100.0, 75.0],
    ];
    let points: Vec<Value> = users
        .iter()
        .enumerate()
        .map(|(i, [x, y])| json!({"name": format!("P{}", i + 1), "user": [x, y, 0.0], "robot": [450.0 - y, -150.0 + x, 20.0]}))
        .collect();
    json!({"method": "best_fit", "points": points})
}

fn run_json(args: &[&str], stdin: &str) -> (i32, Value) {
    let out = uframe()
        .args(args)
        .write_stdin(stdin.to_string())
        .output()
        .unwrap();
    let code = out.status.code().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    (
        code,
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}")),
    )
}

#[test]
fn solve_from_a_file_gives_the_contract_shape() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("points.json");
    std::fs::write(&file, five_points().to_string()).unwrap();
    let out = uframe()
        .args(["solve", "--json"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["method"], "best_fit");
    let m = &v["frame"]["matrix"];
    assert!((m[0][3].as_f64().unwrap() - 450.0).abs() < 1e-9);
    assert!(
        (m[1][0].as_f64().unwrap() - 1.0).abs() < 1e-12,
        "user x is robot +y"
    );
    let q = &v["quality"];
    for key in [
        "residuals_mm",
        "rms_mm",
        "max_mm",
        "loo_mm",
        "distance_check",
        "flatness_mm",
        "singular_values",
        "outlier",
    ] {
        assert!(q.get(key).is_some(), "quality.{key} missing");
    }
    assert_eq!(q["residuals_mm"].as_array().unwrap().len(), 5);
    assert_eq!(q["distance_check"].as_array().unwrap().len(), 10);
    assert!(q["outlier"].is_null());
    let f = &v["formats"];
    assert_eq!(f["ur"].as_array().unwrap().len(), 6);
    assert!(
        (f["ur"][0].as_f64().unwrap() - 0.45).abs() < 1e-12,
        "UR is in metres"
    );
    assert_eq!(f["abb"].as_array().unwrap().len(), 7);
    assert!((f["kuka"][3].as_f64().unwrap() - 90.0).abs() < 1e-9);
    assert!((f["fanuc"][5].as_f64().unwrap() - 90.0).abs() < 1e-9);
    assert_eq!(f["ros"]["rotation_xyzw"].as_array().unwrap().len(), 4);
}

#[test]
fn solve_from_stdin_prints_a_report_with_units() {
    let out = uframe()
        .arg("solve")
        .write_stdin(five_points().to_string())
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("P_robot = M · P_user"), "{text}");
    assert!(text.contains("RMS 0.000 mm"), "{text}");
    assert!(text.contains("p[0.450000"), "{text}");
}

#[test]
fn three_point_without_user_coordinates() {
    let doc = json!({"method": "three_point", "points": [
        {"name": "O", "robot": [400.0, 0.0, 10.0]},
        {"name": "X", "robot": [600.0, 0.0, 10.0]},
        {"name": "Y", "robot": [420.0, 150.0, 10.0]},
    ]});
    let (code, v) = run_json(&["solve", "--json", "-"], &doc.to_string());
    assert_eq!(code, 0, "{v}");
    assert!(v["quality"]["loo_mm"].is_null());
    assert_eq!(v["frame"]["matrix"][0][3], 400.0);
}

#[test]
fn every_solve_error_path_exits_2_with_a_json_reason() {
    let mut bad_name = five_points();
    bad_name["points"][1]["name"] = json!("P1");
    let mut collinear = five_points();
    for (i, p) in collinear["points"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .enumerate()
    {
        p["user"] = json!([i as f64 * 50.0, 0.0, 0.0]);
    }
    let mut close = five_points();
    close["points"][1]["robot"] = json!([450.0, -149.6, 20.0]);
    let mut missing_user = five_points();
    missing_user["points"][2]
        .as_object_mut()
        .unwrap()
        .remove("user");
    let cases: Vec<(String, &str, &str)> = vec![
        ("{not json".into(), "invalid_json", "not a valid document"),
        (
            json!({"method": "magic", "points": []}).to_string(),
            "invalid_json",
            "unknown variant",
        ),
        (
            json!({"method": "best_fit", "points": []}).to_string(),
            "point_count",
            "needs at least 3 points",
        ),
        (bad_name.to_string(), "duplicate_name", "both named P1"),
        (
            collinear.to_string(),
            "collinear_points",
            "lie almost on one line",
        ),
        (
            close.to_string(),
            "too_close",
            "P1 and P2 are 0.4 mm apart (robot coordinates); markers must be at least 10 mm apart",
        ),
        (
            missing_user.to_string(),
            "invalid_input",
            "P3 has no user coordinates",
        ),
        (
            five_points()
                .to_string()
                .replacen("\"best_fit\"", "\"affine\"", 1),
            "coplanar_points",
            "do not lie in one plane",
        ),
        (
            five_points().to_string().replacen("450.0", "1e400", 1),
            "invalid_json",
            "number out of range",
        ),
    ];
    for (input, code, message) in cases {
        let (exit, v) = run_json(&["solve", "--json"], &input);
        assert_eq!(exit, 2, "{input}");
        assert_eq!(v["error"]["code"], code, "{input}: {v}");
        let got = v["error"]["message"].as_str().unwrap();
        assert!(got.contains(message), "{input}: {got}");
    }
}

#[test]
fn errors_without_json_go_to_stderr() {
    let out = uframe().arg("solve").write_stdin("[]").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .starts_with("uframe: the input is not a valid document")
    );
    let out = uframe()
        .args(["solve", "/no/such/file.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("cannot read /no/such/file.json")
    );
}

#[test]
fn convert_gives_every_format_and_round_trips() {
    let (code, v) = run_json(
        &[
            "convert",
            "--from",
            "kuka",
            "--pose",
            "450,-150,20,30,90,10",
            "--json",
        ],
        "",
    );
    assert_eq!(code, 0, "{v}");
    let kuka: Vec<f64> = serde_json::from_value(v["formats"]["kuka"].clone()).unwrap();
    let pose = kuka
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let (_, back) = run_json(
        &["convert", "--from", "kuka", "--pose", &pose, "--json"],
        "",
    );
    for r in 0..3 {
        for c in 0..4 {
            let (a, b) = (
                v["frame"]["matrix"][r][c].as_f64().unwrap(),
                back["frame"]["matrix"][r][c].as_f64().unwrap(),
            );
            assert!((a - b).abs() < 1e-9);
        }
    }
    let ur = v["formats"]["ur"].as_array().unwrap();
    let pose = ur
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let (code, _) = run_json(&["convert", "--from", "ur", "--pose", &pose, "--json"], "");
    assert_eq!(code, 0);
}

#[test]
fn convert_error_paths() {
    for (args, code, message) in [
        (
            vec!["--from", "motoman", "--pose", "1,2,3,4,5,6"],
            "invalid_input",
            "unknown format \"motoman\"",
        ),
        (
            vec!["--from", "kuka", "--pose", "1,2,3"],
            "invalid_pose",
            "expected 6 values",
        ),
        (
            vec!["--from", "kuka", "--pose", "1,2,x,4,5,6"],
            "invalid_pose",
            "\"x\" in --pose is not a number",
        ),
        (
            vec!["--from", "abb", "--pose", "0,0,0,2,0,0,0"],
            "invalid_pose",
            "length 2.0000",
        ),
        (
            vec!["--from", "ros", "--pose", "0,0,NaN,0,0,0,1"],
            "not_finite",
            "ros z (m) is not a finite number (NaN)",
        ),
    ] {
        let mut full = vec!["convert", "--json"];
        full.extend(args);
        let (exit, v) = run_json(&full, "");
        assert_eq!(exit, 2);
        assert_eq!(v["error"]["code"], code, "{v}");
        assert!(
            v["error"]["message"].as_str().unwrap().contains(message),
            "{v}"
        );
    }
}

#[test]
fn repeatability_1d_and_3d() {
    let doc = json!({"kind": "1d", "poses": [
        {"name": "P1", "samples": [1.0, 1.2, 1.4, 1.6], "commanded": 1.25},
        {"name": "P2", "samples": [1.0, 1.0, 1.0, 1.0]},
    ]});
    let (code, v) = run_json(&["repeatability", "--json"], &doc.to_string());
    assert_eq!(code, 0, "{v}");
    let p1 = &v["poses"][0];
    assert_eq!(p1["n"], 4);
    assert!((p1["mean"].as_f64().unwrap() - 1.3).abs() < 1e-12);
    let rp1 = 0.2 + 3.0 * (0.04f64 / 3.0).sqrt();
    assert!((p1["rp_mm"].as_f64().unwrap() - rp1).abs() < 1e-12);
    assert!((p1["ap_mm"].as_f64().unwrap() - 0.05).abs() < 1e-12);
    assert!(p1["box"]["median"].is_number() && p1["box"]["outliers"].is_array());
    assert!(v["poses"][1]["ap_mm"].is_null());
    let rp_all = (rp1 * rp1 / 2.0).sqrt();
    assert!((v["rp_all_mm"].as_f64().unwrap() - rp_all).abs() < 1e-12);

    let doc = json!({"kind": "3d", "poses": [{"name": "P1", "samples": [[9.0, 0.0, 0.0], [11.0, 0.0, 0.0]], "commanded": [10.0, 0.0, 3.0]}]});
    let (code, v) = run_json(&["repeatability", "--json"], &doc.to_string());
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["poses"][0]["mean"], json!([10.0, 0.0, 0.0]));
    assert!((v["poses"][0]["rp_mm"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert!((v["poses"][0]["ap_mm"].as_f64().unwrap() - 3.0).abs() < 1e-12);
}

#[test]
fn repeatability_error_paths() {
    for (doc, code, message) in [
        (
            json!({"kind": "1d", "poses": [{"name": "P1", "samples": [1.0]}]}),
            "too_few_samples",
            "pose P1 has 1 sample(s)",
        ),
        (
            json!({"kind": "1d", "poses": []}),
            "invalid_input",
            "no poses given",
        ),
        (
            json!({"kind": "1d", "poses": [{"name": "P1", "samples": [1.0, [1.0, 2.0, 3.0]]}]}),
            "invalid_input",
            "P1 sample 2 is a triple",
        ),
        (
            json!({"kind": "3d", "poses": [{"name": "P1", "samples": [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]], "commanded": 2.0}]}),
            "invalid_input",
            "P1 commanded position is a single number",
        ),
        (
            json!({"kind": "2d", "poses": []}),
            "invalid_json",
            "unknown variant",
        ),
    ] {
        let (exit, v) = run_json(&["repeatability", "--json"], &doc.to_string());
        assert_eq!(exit, 2, "{doc}");
        assert_eq!(v["error"]["code"], code, "{v}");
        assert!(
            v["error"]["message"].as_str().unwrap().contains(message),
            "{v}"
        );
    }
    let out = uframe()
        .arg("repeatability")
        .write_stdin(r#"{"kind":"1d","poses":[{"name":"P9","samples":[2]}]}"#)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("pose P9 has 1 sample(s)")
    );
}
