//! Content negotiation against a real server: every `/v1` operation of the OpenAPI document
//! (but the WebSocket) answers 406 to an `Accept` header that allows none of its media types,
//! and says so; the plan endpoints answer CSV only for their plan, never for a
//! JointTrajectory; the probes and the page answer whatever the header says.

use crate::common;

use common::start_server;
use serde_json::{Value, json};

async fn send(base: &str, method: &str, path: &str, body: &Value, accept: &str) -> (u16, String) {
    let client = reqwest::Client::new();
    let url = format!("{base}{path}");
    let request = if method == "get" {
        client.get(url)
    } else {
        client.post(url).json(body)
    };
    let request = if accept.is_empty() {
        request
    } else {
        request.header("accept", accept)
    };
    // The answer's content type, then its body.
    let r = request.send().await.unwrap();
    let status = r.status().as_u16();
    let kind = r.headers()["content-type"].to_str().unwrap().to_string();
    let text = r.text().await.unwrap();
    (status, format!("{kind}\n{text}"))
}

/// Every `/v1` operation of the document with a body to send (its example, or `{}`) and the
/// path with its parameter filled in.
async fn operations(base: &str) -> Vec<(String, String, Value)> {
    let doc: Value = reqwest::get(format!("{base}/openapi.json"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let mut out = vec![];
    for (path, item) in doc["paths"].as_object().unwrap() {
        if !path.starts_with("/v1/") || path == "/v1/trajectories/stream" {
            continue;
        }
        for (method, op) in item.as_object().unwrap() {
            assert!(
                op["responses"].get("406").is_some(),
                "{method} {path} does not document its 406"
            );
            let example = op
                .pointer("/requestBody/content/application~1json/example")
                .cloned()
                .unwrap_or(json!({}));
            out.push((method.clone(), path.replace("{name}", "lwa"), example));
        }
    }
    out
}

#[tokio::test]
async fn every_v1_operation_refuses_an_accept_header_it_cannot_answer() {
    let base = start_server().await;
    let operations = operations(&base).await;
    assert!(operations.len() >= 12, "{}", operations.len());
    for (method, path, body) in &operations {
        let plans = path.starts_with("/v1/trajectories/");
        for accept in [
            "application/xml",
            "text/html",
            "application/json;q=0, */*",
            "application/*;q=0",
        ] {
            let (status, text) = send(&base, method, path, body, accept).await;
            if plans && accept.ends_with("*/*") {
                // JSON refused, CSV allowed: a plan's CSV.
                assert!(
                    status == 200 && text.starts_with("text/csv"),
                    "{path}: {text}"
                );
                continue;
            }
            assert_eq!(status, 406, "{method} {path} {accept}: {text}");
            assert!(
                text.starts_with("application/problem+json")
                    && text.contains("urn:swivel:problem:not-acceptable")
                    && text.contains(&format!("`{accept}`"))
                    && text.contains("application/json"),
                "{method} {path} {accept}: {text}"
            );
        }
        // The example answers where JSON is allowed, in any way of saying so (the URDF
        // endpoint's `{}` is no URDF: a 400, past the negotiation).
        for accept in [
            "",
            "application/json",
            "*/*",
            "application/*",
            "text/html, */*;q=0.1",
        ] {
            let (status, text) = send(&base, method, path, body, accept).await;
            assert!(
                status == 200 || (path == "/v1/robots/urdf" && status == 400),
                "{method} {path} {accept}: {status} {text}"
            );
        }
    }
}

fn line(format: Option<&str>) -> Value {
    let mut body = json!({
        "start": {"joints": [0.0, 0.5, 0.0, 1.5, 0.0, 0.5, 0.0]},
        "goal": {"joints": [0.2, 0.5, 0.0, 1.5, 0.0, 0.5, 0.0]},
        "waypoints": 5,
    });
    if let Some(f) = format {
        body["format"] = json!(f);
    }
    body
}

#[tokio::test]
async fn a_joint_trajectory_is_json_and_only_the_plan_is_csv() {
    let base = start_server().await;
    let path = "/v1/trajectories/line";
    let jt = line(Some("joint_trajectory"));
    // CSV preferred, JSON still allowed: the JointTrajectory asked for.
    let (status, text) = send(&base, "post", path, &jt, "text/csv, application/json;q=0.5").await;
    assert_eq!(status, 200, "{text}");
    assert!(
        text.starts_with("application/json") && text.contains("\"joint_names\""),
        "{text}"
    );
    // CSV only: the JointTrajectory cannot be answered, and the refusal says what can.
    let (status, text) = send(&base, "post", path, &jt, "text/csv").await;
    assert_eq!(status, 406, "{text}");
    assert!(text.contains("`format: plan`"), "{text}");
    // The plan, explicit or by default, in CSV where the client prefers it.
    for body in [line(None), line(Some("plan"))] {
        let (status, text) = send(&base, "post", path, &body, "text/csv").await;
        assert_eq!(status, 200, "{text}");
        assert!(
            text.starts_with("text/csv") && text.lines().count() == 1 + 1 + 5,
            "{text}"
        );
        let (status, text) = send(&base, "post", path, &body, "application/json, text/csv").await;
        assert_eq!(status, 200, "{text}");
        assert!(text.starts_with("application/json"), "{text}");
    }
    // Neither JSON nor CSV: refused before the body is read, as every endpoint does (an
    // invalid body is a 406 all the same), with the media types offered.
    for body in [line(None), json!({"start": 1})] {
        let (status, text) = send(&base, "post", path, &body, "image/png").await;
        assert_eq!(status, 406, "{text}");
        let problem: Value = serde_json::from_str(text.split_once('\n').unwrap().1).unwrap();
        assert_eq!(
            problem["offered"],
            json!(["application/json", "text/csv"]),
            "{problem}"
        );
    }
}

#[tokio::test]
async fn probes_and_the_page_answer_whatever_the_accept_header_says() {
    let base = start_server().await;
    for path in ["/healthz", "/readyz", "/openapi.json", "/"] {
        let (status, text) = send(&base, "get", path, &json!({}), "application/xml").await;
        assert_eq!(status, 200, "{path}: {text}");
    }
}
