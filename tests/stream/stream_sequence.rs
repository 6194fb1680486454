//! Sequences over the trajectory WebSocket (`"endpoint": "sequence"`) with a real client
//! against the real server: the same waypoints, summary and segments as
//! `POST /v1/trajectories/sequence`, the same problems with their pointers under `/request`,
//! lines unchanged, cancel, realtime pace and the memory budget.

use std::time::{Duration, Instant};

use futures_util::SinkExt;
use serde_json::{Value, json};
use swivel::api::budget::{plan_bytes, sequence_streamed_bytes};
use swivel::api::{AppState, Settings};
use tokio_tungstenite::tungstenite::Message;

use crate::common;
use common::{
    Socket, connect,
    lwa_sequence::{down, pick_and_place},
    next, post, send, start_server, start_server_with, x_line,
};

const SEQUENCE: &str = "/v1/trajectories/sequence";

/// A short sequence: the first two segments of the pick and place, sampled every 0.02 s.
fn short() -> Value {
    let mut body = pick_and_place();
    body["segments"].as_array_mut().unwrap().truncate(2);
    body["sample_time"] = json!(0.02);
    body
}

fn plan(id: &str, request: Value) -> Value {
    json!({"type": "plan", "id": id, "endpoint": "sequence", "request": request})
}

/// started, N waypoints (without `type` and `id`), done.
async fn collect(ws: &mut Socket, id: &str) -> (Value, Vec<Value>, Value) {
    let started = next(ws).await;
    assert_eq!(
        (started["type"].as_str(), started["id"].as_str()),
        (Some("started"), Some(id)),
        "{started}"
    );
    let n = started["waypoints"].as_u64().unwrap() as usize;
    let mut waypoints = Vec::with_capacity(n);
    for _ in 0..n {
        let mut w = next(ws).await;
        assert_eq!(
            (w["type"].as_str(), w["id"].as_str()),
            (Some("waypoint"), Some(id))
        );
        let o = w.as_object_mut().unwrap();
        o.remove("type");
        o.remove("id");
        waypoints.push(w);
    }
    let done = next(ws).await;
    assert_eq!(
        (done["type"].as_str(), done["id"].as_str()),
        (Some("done"), Some(id)),
        "{done}"
    );
    (started, waypoints, done)
}

/// The next message's raw text.
async fn next_text(ws: &mut Socket) -> String {
    next(ws).await.to_string()
}

#[tokio::test]
async fn a_streamed_sequence_equals_rest() {
    let base = start_server().await;
    let (status, rest) = post(&base, SEQUENCE, &pick_and_place()).await;
    assert_eq!(status, 200, "{rest}");
    let mut ws = connect(&base).await;
    send(&mut ws, plan("pp", pick_and_place())).await;
    let (started, waypoints, done) = collect(&mut ws, "pp").await;
    for member in ["configuration", "duration", "joint_names"] {
        assert_eq!(started[member], rest[member], "{member}");
    }
    let rest_waypoints = rest["waypoints"].as_array().unwrap();
    assert_eq!(started["waypoints"], rest_waypoints.len());
    assert_eq!(
        (started["fraction"].as_f64(), started.get("failure")),
        (Some(1.0), None)
    );
    // Every member, every number, as REST's.
    assert_eq!(waypoints, *rest_waypoints);
    let segments: Vec<u64> = waypoints
        .iter()
        .map(|w| w["segment"].as_u64().expect("a segment"))
        .collect();
    assert_eq!((segments[0], segments[segments.len() - 1]), (0, 4));
    assert_eq!(done["summary"], rest["summary"]);
    assert_eq!(done["segments"], rest["segments"]);
    assert_eq!(done["segments"].as_array().map(Vec::len), Some(5));
    assert_eq!(
        (done["fraction"].as_f64(), done.get("failure")),
        (Some(1.0), None)
    );
    assert_eq!(done.get("warnings"), rest.get("warnings"));
}

#[tokio::test]
async fn under_a_jerk_limit_done_has_the_max_joint_jerk() {
    let base = start_server().await;
    let mut body = short();
    body["limits"]["joint_jerk"] = json!([40.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0]);
    let (status, rest) = post(&base, SEQUENCE, &body).await;
    assert_eq!(status, 200, "{rest}");
    assert!(
        rest["summary"]["max_joint_jerk"].is_array(),
        "{}",
        rest["summary"]
    );
    let mut ws = connect(&base).await;
    send(&mut ws, plan("j", body)).await;
    let (_, waypoints, done) = collect(&mut ws, "j").await;
    assert_eq!(waypoints, *rest["waypoints"].as_array().unwrap());
    assert_eq!(done["summary"], rest["summary"]);
}

#[tokio::test]
async fn a_line_is_streamed_as_before_with_or_without_its_endpoint() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut texts = Vec::new();
    for endpoint in [None, Some("line")] {
        let mut message = json!({"type": "plan", "id": "x", "request": x_line(20)});
        if let Some(e) = endpoint {
            message["endpoint"] = json!(e);
        }
        send(&mut ws, message).await;
        let mut these = Vec::new();
        loop {
            let text = next_text(&mut ws).await;
            let end = text.contains(r#""type":"done""#);
            these.push(text);
            if end {
                break;
            }
        }
        texts.push(these);
    }
    assert_eq!(texts[0].len(), 22);
    assert_eq!(texts[0], texts[1]);
    // A line's messages have no sequence members.
    assert!(
        texts[0].iter().all(|t| !t.contains("segment")),
        "{}",
        texts[0][1]
    );
}

/// REST's problem as the stream answers it: every pointer (of `errors`, and a located 422's
/// `pointer` and `errors`) under `/request`, and so the detail of an invalid request, which
/// names its pointers.
fn under_request(rest: &Value) -> Value {
    let mut expected = rest.clone();
    if let Some(p) = rest["pointer"].as_str() {
        expected["pointer"] = json!(format!("/request{p}"));
    }
    let mut detail = rest["detail"].as_str().unwrap().to_string();
    if let Some(errors) = expected.get_mut("errors").and_then(Value::as_array_mut) {
        for e in errors {
            let p = e["pointer"].as_str().unwrap().to_string();
            e["pointer"] = json!(format!("/request{p}"));
            if rest["type"] == "urn:swivel:problem:invalid-request" {
                detail = detail.replacen(&format!("{p}: "), &format!("/request{p}: "), 1);
            }
        }
    }
    expected["detail"] = json!(detail);
    expected
}

#[tokio::test]
async fn an_invalid_sequence_is_the_rest_problem_under_request() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut both = pick_and_place();
    both["segments"][3]["center"] = json!([0.4, -0.15, 0.4]);
    let mut spline = pick_and_place();
    spline["segments"][1]["type"] = json!("spline");
    let mut on_a_line = pick_and_place();
    on_a_line["segments"][3]["interim"] = json!([0.4, -0.15, 0.4]);
    let mut overlap = pick_and_place();
    overlap["segments"][2]["blend_radius"] = json!(0.06);
    let mut far = pick_and_place();
    far["segments"][0]["goal"] = down(2.0, 0.1, 0.4);
    let cases = [
        (both, "/request/segments/3/interim"),
        (spline, "/request/segments/1"),
        (on_a_line, "/request/segments/3/interim"),
        (overlap, "/request/segments/2/blend_radius"),
        (far, ""),
    ];
    for (i, (body, pointer)) in cases.into_iter().enumerate() {
        let (status, rest) = post(&base, SEQUENCE, &body).await;
        assert_eq!(status, 422, "{rest}");
        let id = format!("bad{i}");
        send(&mut ws, plan(&id, body)).await;
        let e = next(&mut ws).await;
        assert_eq!(
            (e["type"].as_str(), e["id"].as_str()),
            (Some("error"), Some(id.as_str())),
            "{e}"
        );
        assert_eq!(e["problem"], under_request(&rest), "case {i}");
        if !pointer.is_empty() {
            let at = e["problem"]["errors"][0]["pointer"].as_str().unwrap();
            assert!(at.starts_with(pointer), "case {i}: {at}");
        }
    }
    // An unknown endpoint is refused at `/endpoint`, whatever the request.
    send(
        &mut ws,
        json!({"type": "plan", "id": "e", "endpoint": "spline", "request": pick_and_place()}),
    )
    .await;
    let e = next(&mut ws).await;
    assert_eq!(
        (e["type"].as_str(), e["id"].as_str()),
        (Some("error"), Some("e"))
    );
    assert_eq!(e["problem"]["status"], 422);
    assert_eq!(e["problem"]["errors"][0]["pointer"], "/endpoint");
    // A sequence in a REST format only is refused at its member.
    let mut ros = short();
    ros["format"] = json!("joint_trajectory");
    send(&mut ws, plan("ros", ros)).await;
    let e = next(&mut ws).await;
    assert_eq!(e["problem"]["errors"][0]["pointer"], "/request/format");
    // And the socket is still open: a good sequence streams whole.
    send(&mut ws, plan("ok", short())).await;
    let (started, waypoints, _) = collect(&mut ws, "ok").await;
    assert_eq!(started["waypoints"], waypoints.len());
}

#[tokio::test]
async fn the_located_problems_point_under_request_in_pointer_too() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut body = pick_and_place();
    body["segments"][3]["interim"] = json!([0.4, -0.15, 0.4]);
    send(&mut ws, plan("c", body)).await;
    let e = next(&mut ws).await;
    let problem = &e["problem"];
    assert_eq!(problem["code"], "circle_undefined", "{problem}");
    assert_eq!(problem["segment"], 3);
    assert_eq!(problem["pointer"], "/request/segments/3/interim");
    assert_eq!(
        problem["errors"][0]["pointer"],
        "/request/segments/3/interim"
    );
}

#[tokio::test]
async fn cancel_stops_a_streaming_sequence() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut message = plan("slow", pick_and_place());
    message["pace"] = json!("realtime");
    send(&mut ws, message).await;
    let started = next(&mut ws).await;
    assert_eq!(started["type"], "started", "{started}");
    assert!(started["duration"].as_f64().unwrap() > 1.0, "{started}");
    assert_eq!(next(&mut ws).await["type"], "waypoint");
    send(&mut ws, json!({"type": "cancel", "id": "slow"})).await;
    // Waypoints already on the wire may arrive before the answer; nothing after it.
    loop {
        let m = next(&mut ws).await;
        if m["type"] == "cancelled" {
            assert_eq!(m["id"], "slow");
            break;
        }
        assert_eq!(
            (m["type"].as_str(), m["id"].as_str()),
            (Some("waypoint"), Some("slow"))
        );
    }
    send(&mut ws, plan("after", short())).await;
    collect(&mut ws, "after").await;
    // "slow" is over: cancelling it names nothing.
    send(&mut ws, json!({"type": "cancel", "id": "slow"})).await;
    let e = next(&mut ws).await;
    assert_eq!(
        (e["id"].as_str(), e["problem"]["status"].as_u64()),
        (Some("slow"), Some(404))
    );
}

#[tokio::test]
async fn cancel_while_a_sequence_is_planned_or_streamed_ends_it() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    // Sent together: the cancel comes while the plan is planned or, at realtime pace over
    // seconds, while it streams; either way "cancelled" is the last message about it.
    let mut message = plan("p", pick_and_place());
    message["pace"] = json!("realtime");
    let cancel = json!({"type": "cancel", "id": "p"});
    for m in [message, cancel] {
        ws.feed(Message::Text(m.to_string().into())).await.unwrap();
    }
    ws.flush().await.unwrap();
    loop {
        let m = next(&mut ws).await;
        assert_eq!(m["id"], "p", "{m}");
        if m["type"] == "cancelled" {
            break;
        }
        assert!(m["type"] == "started" || m["type"] == "waypoint", "{m}");
    }
    send(&mut ws, plan("q", short())).await;
    collect(&mut ws, "q").await;
}

#[tokio::test]
async fn realtime_waypoints_of_a_sequence_are_not_sent_before_their_time() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut message = plan("r", short());
    message["pace"] = json!("realtime");
    // The plan starts after it is sent, so waypoint k cannot arrive before t_k from here.
    let sent = Instant::now();
    send(&mut ws, message).await;
    let started = next(&mut ws).await;
    let n = started["waypoints"].as_u64().unwrap();
    assert!(n > 10, "{started}");
    // Duration::from_secs_f64 rounds to the nanosecond.
    let slack = 1e-6;
    for k in 0..n {
        let w = next(&mut ws).await;
        assert_eq!(
            (w["type"].as_str(), w["index"].as_u64()),
            (Some("waypoint"), Some(k))
        );
        let elapsed = sent.elapsed().as_secs_f64();
        let t = w["t"].as_f64().unwrap();
        assert!(
            elapsed >= t - slack,
            "waypoint {k} at {elapsed} s, due at {t} s"
        );
    }
    let done = next(&mut ws).await;
    assert_eq!(done["type"], "done");
    let duration = started["duration"].as_f64().unwrap();
    assert!(sent.elapsed().as_secs_f64() >= duration - slack);
}

#[tokio::test]
async fn a_streamed_sequence_holds_its_paths_of_the_budget_and_gives_them_back_as_it_sends() {
    let state = AppState::new(Settings::with_blocking_limit(2));
    let base = start_server_with(state.clone()).await;
    let mut ws = connect(&base).await;
    // About 32 000 waypoints, 25 MB of messages: far more than the socket's buffers hold, so
    // until this client has read them the server cannot have sent them all.
    let mut body = pick_and_place();
    body["sample_time"] = json!(0.0001);
    send(&mut ws, plan("m", body)).await;
    let started = next(&mut ws).await;
    assert_eq!(started["type"], "started", "{started}");
    let n = started["waypoints"].as_u64().unwrap() as usize;
    assert!(n > 30_000, "{n}");
    // Its timed paths' reservation (its samples are built as they are sent, never held
    // together): two paths, the LIN down and the blended run.
    let session = swivel::api::state::SESSION_BYTES;
    let held = state.memory_in_use();
    assert!(
        held > session + sequence_streamed_bytes(0) && held < plan_bytes(n / 10),
        "{held} bytes held for {n} waypoints"
    );
    for k in 0..n {
        let w = next(&mut ws).await;
        assert_eq!(w["index"], k);
        if k == n / 2 {
            assert!(state.memory_in_use() <= held);
        }
    }
    // Every path is given back once its samples are sent: what is left until `done` is the
    // answer's own share and the open session's.
    assert!(state.memory_in_use() <= session + sequence_streamed_bytes(0));
    assert_eq!(next(&mut ws).await["type"], "done");
    let mut left = state.memory_in_use();
    for _ in 0..100 {
        if left == session {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
        left = state.memory_in_use();
    }
    assert_eq!(left, session);
}

#[tokio::test]
async fn a_sequence_over_the_memory_budget_is_the_rest_422_too_large() {
    let base = start_server_with(AppState::new(Settings {
        memory_budget: 1 << 20,
        ..Settings::with_blocking_limit(2)
    }))
    .await;
    let (status, rest) = post(&base, SEQUENCE, &short()).await;
    assert_eq!(
        (status, &rest["code"]),
        (422, &json!("too_large")),
        "{rest}"
    );
    let mut ws = connect(&base).await;
    send(&mut ws, plan("big", short())).await;
    let e = next(&mut ws).await;
    assert_eq!(
        (e["type"].as_str(), e["id"].as_str()),
        (Some("error"), Some("big"))
    );
    assert_eq!(e["problem"], rest);
    // Nothing was held, and the socket is open: a cancel of nothing is answered.
    send(&mut ws, json!({"type": "cancel", "id": "big"})).await;
    assert_eq!(next(&mut ws).await["problem"]["status"], 404);
}

/// A partial sequence (`allow_partial`) streams REST's partial plan: its waypoints, and in
/// `started` and `done` REST's `fraction` and `failure` (a problem without pointers: the same)
/// and its warning.
#[tokio::test]
async fn a_partial_sequence_streams_rests_fraction_and_failure() {
    let base = start_server().await;
    let mut body = pick_and_place();
    // The LIN down leaves the reach part way; the segments after it are not planned.
    body["segments"][1]["goal"] = down(0.5, 0.1, -1.5);
    body["allow_partial"] = json!(true);
    let (status, rest) = post(&base, SEQUENCE, &body).await;
    assert_eq!(status, 200, "{rest}");
    let fraction = rest["fraction"].as_f64().unwrap();
    assert!(fraction > 0.2 && fraction < 0.4, "{fraction}");
    assert_eq!(rest["failure"]["segment"], 1);
    let mut ws = connect(&base).await;
    send(&mut ws, plan("part", body)).await;
    let (started, waypoints, done) = collect(&mut ws, "part").await;
    assert_eq!(waypoints, *rest["waypoints"].as_array().unwrap());
    for message in [&started, &done] {
        assert_eq!(message["fraction"], rest["fraction"]);
        assert_eq!(message["failure"], rest["failure"]);
    }
    assert_eq!(done["segments"], rest["segments"]);
    assert_eq!(done["warnings"], rest["warnings"]);
}
