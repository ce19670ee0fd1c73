//! The API keeps its own contract: schemathesis (PyPI) generates requests from
//! `/api/v1/openapi.json`, valid and invalid, single calls and stateful chains (create a
//! session, capture, solve, accept, verify), sends them to the real server on the simulator
//! with a write token, and runs every check (`--checks all`) on the answers: no 5xx, every
//! status and content type documented, every answer matching its schema, schema-valid
//! requests accepted and schema-invalid ones refused, 405 with `Allow` for other methods, 401
//! without credentials. Any failure fails this test, with schemathesis' report printed.
//! `tests/schemathesis/schemathesis.toml` says why a 422 counts as accepting a valid request.
//!
//! schemathesis is found through `UFRAME_SCHEMATHESIS` (`.ci/run` sets it), else on `PATH`.
//! Without it the test is skipped with the reason printed, except where `CI` (or
//! `UFRAME_REQUIRE_SCHEMATHESIS`) is set, where it fails.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use crate::common::{self, api::create_token, signed_in};

/// Examples per operation and phase: about 2,800 cases, about 20 s on 2 cores.
const MAX_EXAMPLES: &str = "50";
/// A fixed seed, so a failure found in CI is found again on a laptop.
const SEED: &str = "1";

fn schemathesis_required() -> bool {
    ["CI", "UFRAME_REQUIRE_SCHEMATHESIS"].iter().any(|v| {
        std::env::var(v)
            .map(|v| !v.is_empty() && v != "0" && v != "false")
            .unwrap_or(false)
    })
}

/// The schemathesis command, if one answers `--version`.
fn schemathesis() -> Option<PathBuf> {
    let program = std::env::var_os("UFRAME_SCHEMATHESIS")
        .map_or_else(|| PathBuf::from("schemathesis"), PathBuf::from);
    let answers = Command::new(&program)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if answers {
        return Some(program);
    }
    let why = format!(
        "{} does not run (pip install schemathesis, or set UFRAME_SCHEMATHESIS)",
        program.display()
    );
    assert!(!schemathesis_required(), "schemathesis required but {why}");
    eprintln!("SKIPPED schemathesis test: {why}");
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_no_failure_with_every_check() {
    let Some(program) = schemathesis() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let admin = signed_in(&base).await;
    let token = create_token(&admin, "schemathesis", "write").await;
    let config =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/schemathesis/schemathesis.toml");
    let mut command = Command::new(&program);
    command
        .arg("--config-file")
        .arg(&config)
        .args(["run", &format!("{base}/api/v1/openapi.json")])
        .args(["--checks", "all"])
        .args(["--header", &format!("Authorization: Bearer {token}")])
        .args(["--max-examples", MAX_EXAMPLES, "--seed", SEED])
        .args(["--generation-database", "none", "--no-color"])
        .current_dir(dir.path());
    let started = Instant::now();
    let output = tokio::task::spawn_blocking(move || command.output())
        .await
        .unwrap()
        .expect("schemathesis runs");
    let report = String::from_utf8_lossy(&output.stdout);
    let summary = report
        .lines()
        .rev()
        .find(|l| l.contains("generated"))
        .unwrap_or("no summary line");
    eprintln!(
        "schemathesis: {} in {:.1} s",
        summary.trim(),
        started.elapsed().as_secs_f64()
    );
    server.stop().await.unwrap();
    assert!(
        output.status.success(),
        "schemathesis found failures:\n{report}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        summary.contains("passed") && !summary.contains("failure"),
        "{report}"
    );
}
