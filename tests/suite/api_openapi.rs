//! The OpenAPI document describes the router: every route the server answers under /api/v1
//! is in the document with exactly its methods, every route of the contract is there,
//! every `$ref` resolves, and every protected operation documents its 401.

use std::collections::BTreeSet;
use std::sync::Arc;

use crate::common::api::{Api, create_token};
use crate::common::{self, FakeRobot, signed_in};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

const METHODS: [&str; 5] = ["get", "post", "put", "patch", "delete"];

/// The contract of issue 5.
const CONTRACT: &[(&str, &str)] = &[
    ("post", "/api/v1/solve"),
    ("post", "/api/v1/convert"),
    ("post", "/api/v1/repeatability"),
    ("get", "/api/v1/robots"),
    ("get", "/api/v1/stations"),
    ("get", "/api/v1/layouts"),
    ("post", "/api/v1/sessions"),
    ("get", "/api/v1/sessions"),
    ("get", "/api/v1/sessions/{id}"),
    ("post", "/api/v1/sessions/{id}/captures"),
    ("post", "/api/v1/sessions/{id}/sim/guide"),
    ("post", "/api/v1/sessions/{id}/solve"),
    ("post", "/api/v1/sessions/{id}/accept"),
    ("post", "/api/v1/sessions/{id}/discard"),
    ("get", "/api/v1/frames"),
    ("get", "/api/v1/frames/{id}"),
    ("get", "/api/v1/frames/{id}/versions"),
    ("post", "/api/v1/frames/{id}/transform"),
    ("get", "/api/v1/openapi.json"),
    ("get", "/api/v1/webhooks/deliveries"),
    ("post", "/api/v1/frames/{id}/verifications"),
    ("get", "/api/v1/verifications/{id}"),
    ("post", "/api/v1/robots/{name}/reference-runs"),
    ("get", "/api/v1/stats/times"),
    ("get", "/api/v1/stats/drift"),
];

fn refs(value: &Value, out: &mut BTreeSet<String>) {
    match value {
        Value::Object(map) => {
            if let Some(Value::String(r)) = map.get("$ref") {
                out.insert(r.clone());
            }
            map.values().for_each(|v| refs(v, out));
        }
        Value::Array(items) => items.iter().for_each(|v| refs(v, out)),
        _ => {}
    }
}

/// True when the router itself has no such route (its fallbacks answered).
fn unrouted(status: StatusCode, body: &Value) -> bool {
    status == StatusCode::METHOD_NOT_ALLOWED
        || (status == StatusCode::NOT_FOUND && body["detail"] == "there is no such API route")
}

#[tokio::test]
async fn every_route_is_in_the_openapi_document_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let browser = signed_in(&server.base).await;
    let api = Api::new(
        &server.base,
        Some(&create_token(&browser, "w", "write").await),
    );
    let doc = api.get("/api/v1/openapi.json").await.json;
    assert!(doc["openapi"].as_str().unwrap().starts_with("3.1"));
    let paths = doc["paths"].as_object().unwrap();

    let documented: BTreeSet<(String, String)> = paths
        .iter()
        .flat_map(|(path, item)| {
            METHODS
                .iter()
                .filter(|m| item.get(**m).is_some())
                .map(move |m| ((*m).to_owned(), path.clone()))
        })
        .collect();
    for (method, path) in CONTRACT {
        assert!(
            documented.contains(&((*method).to_owned(), (*path).to_owned())),
            "{method} {path} is not documented"
        );
    }

    // Walk every path the document names with every method: the router answers exactly the
    // documented ones (a handler's 4xx is fine; its fallbacks are not).
    for path in paths.keys() {
        let concrete = path.replace("{id}", "1").replace("{name}", "sim-1");
        for method in METHODS {
            let reply = api
                .send(
                    api.request(
                        Method::from_bytes(method.to_uppercase().as_bytes()).unwrap(),
                        &concrete,
                    )
                    .json(&json!({})),
                )
                .await;
            let is_documented = documented.contains(&(method.to_owned(), path.clone()));
            assert_eq!(
                !unrouted(reply.status, &reply.json),
                is_documented,
                "{method} {path}: {} {}",
                reply.status,
                reply.json
            );
        }
    }
    // Paths next to the documented ones are not routed.
    for path in [
        "/api/v1/frame",
        "/api/v1/sessions/1/capture",
        "/api/v1/solve/x",
    ] {
        let reply = api.get(path).await;
        assert!(unrouted(reply.status, &reply.json), "{path}");
    }

    // Every schema reference resolves.
    let mut all = BTreeSet::new();
    refs(&doc, &mut all);
    let schemas = doc["components"]["schemas"].as_object().unwrap();
    for r in &all {
        let name = r.trim_start_matches("#/components/schemas/");
        assert!(schemas.contains_key(name), "dangling {r}");
    }
    for name in [
        "SolveRequest",
        "SolveResponse",
        "ConvertRequest",
        "FrameFormats",
        "RepeatabilityRequest",
        "RepeatabilityResponse",
        "Problem",
        "SessionView",
        "FrameView",
        "VerificationView",
        "TimesReport",
        "DriftReport",
    ] {
        assert!(schemas.contains_key(name), "no schema {name}");
    }
    // Vectors are [x, y, z] arrays, mm.
    let point = &schemas["PointInput"]["properties"]["robot"];
    assert_eq!(point["type"], "array", "{point}");

    // Every operation but the document itself needs credentials and says so.
    for (method, path) in &documented {
        let op = &paths[path][method];
        if path == "/api/v1/openapi.json" {
            assert!(op.get("security").is_none());
            continue;
        }
        assert!(
            op["responses"].get("401").is_some(),
            "{method} {path} has no 401"
        );
        assert!(op["security"].is_array(), "{method} {path} has no security");
    }
    server.server.stop().await.unwrap();
}
