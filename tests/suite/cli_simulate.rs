//! `uframe simulate` from the command line.

use serde_json::Value;

use crate::common::uframe;

#[test]
fn simulate_json_has_the_documented_shape() {
    let out = uframe()
        .args([
            "simulate", "--layout", "wide", "--cycles", "10", "--seed", "4", "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (
            v["layout"].as_str(),
            v["cycles"].as_u64(),
            v["seed"].as_u64()
        ),
        (Some("wide"), Some(10), Some(4))
    );
    let methods = v["methods"].as_array().unwrap();
    let names: Vec<(&str, u64)> = methods
        .iter()
        .map(|m| (m["method"].as_str().unwrap(), m["points"].as_u64().unwrap()))
        .collect();
    assert_eq!(
        names,
        [
            ("three_point", 3),
            ("best_fit", 5),
            ("affine", 5),
            ("best_fit", 9),
            ("single_landmark", 1),
            ("multi_landmark", 4)
        ]
    );
    for m in methods {
        let available = m["unavailable"].is_null();
        // On the wide layout one landmark's frame may err beyond the probe's range.
        if m["method"] == "single_landmark" && !available {
            let why = m["unavailable"].as_str().unwrap();
            assert!(why.contains("beyond what the probe can measure"), "{m}");
            continue;
        }
        assert_eq!(available, m["method"] != "affine", "{m}");
        // The per-axis tables (the study's 1–3), x, y and z, five poses each.
        assert_eq!(
            m["axes"]["rp_mm"].as_array().map(|a| a.len()),
            available.then_some(3),
            "{m}"
        );
        for key in [
            "rp_all_mm",
            "ratio_to_reference",
            "accuracy_mean_mm",
            "accuracy_max_mm",
        ] {
            assert_eq!(m[key].is_f64(), available, "{key} in {m}");
        }
        assert_eq!(
            m["rp_mm"].as_array().map(Vec::len),
            available.then_some(5),
            "{m}"
        );
    }
    assert_eq!(v["reference"]["rp_mm"].as_array().unwrap().len(), 5);
    assert!(v["reference"]["rp_all_mm"].as_f64().unwrap() > 0.0);
}

#[test]
fn simulate_prints_the_table_and_refuses_too_few_cycles() {
    let out = uframe()
        .args(["simulate", "--cycles", "5"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success());
    assert!(
        text.contains("\"close\" layout")
            && text.contains("RP_all")
            && text.contains("three-point")
            && text.contains("single landmark (RPS)")
            && text.contains("RP along user z"),
        "{text}"
    );
    uframe()
        .args(["simulate", "--cycles", "1"])
        .assert()
        .code(2);
}
