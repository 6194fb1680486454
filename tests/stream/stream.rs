//! The trajectory WebSocket with a real client (tokio-tungstenite) against the real server.

use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use swivel::api::stream::StreamSettings;
use swivel::api::{AppState, Settings};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;

use crate::common;
use common::{Socket, connect, next, send, start_server, start_server_with, x_line};

/// started, N waypoints, done: the waypoints and the final message.
async fn collect(ws: &mut Socket, id: &str) -> (Value, Vec<Value>, Value) {
    let started = next(ws).await;
    assert_eq!(started["type"], "started", "{started}");
    assert_eq!(started["id"], id);
    let n = started["waypoints"].as_u64().unwrap() as usize;
    let mut waypoints = Vec::with_capacity(n);
    for _ in 0..n {
        let mut w = next(ws).await;
        assert_eq!(w["type"], "waypoint");
        assert_eq!(w["id"], id);
        let o = w.as_object_mut().unwrap();
        o.remove("type");
        o.remove("id");
        waypoints.push(w);
    }
    let done = next(ws).await;
    assert_eq!(done["type"], "done", "{done}");
    (started, waypoints, done)
}

#[tokio::test]
async fn a_full_stream_equals_rest() {
    let base = start_server().await;
    let rest: Value = reqwest::Client::new()
        .post(format!("{base}/v1/trajectories/line"))
        .json(&x_line(100))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let mut ws = connect(&base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "x", "request": x_line(100)}),
    )
    .await;
    let (started, waypoints, done) = collect(&mut ws, "x").await;
    assert_eq!(started["configuration"], rest["configuration"]);
    assert_eq!(started["duration"], rest["duration"]);
    assert_eq!(Value::Array(waypoints), rest["waypoints"]);
    assert_eq!(done["summary"], rest["summary"]);
}

#[tokio::test]
async fn two_plans_run_in_order() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "a", "request": x_line(10)}),
    )
    .await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "b", "request": x_line(20)}),
    )
    .await;
    let (_, a, _) = collect(&mut ws, "a").await;
    let (_, b, _) = collect(&mut ws, "b").await;
    assert_eq!((a.len(), b.len()), (10, 20));
}

#[tokio::test]
async fn cancel_stops_a_plan() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut req = x_line(100);
    req["duration"] = json!(5.0);
    send(
        &mut ws,
        json!({"type": "plan", "id": "slow", "request": req, "pace": "realtime"}),
    )
    .await;
    assert_eq!(next(&mut ws).await["type"], "started");
    assert_eq!(next(&mut ws).await["type"], "waypoint");
    send(&mut ws, json!({"type": "cancel", "id": "slow"})).await;
    // Waypoints already on the wire may arrive before the answer; nothing after it.
    loop {
        let m = next(&mut ws).await;
        if m["type"] == "cancelled" {
            assert_eq!(m["id"], "slow");
            break;
        }
        assert_eq!(m["type"], "waypoint");
    }
    send(
        &mut ws,
        json!({"type": "plan", "id": "after", "request": x_line(5)}),
    )
    .await;
    let (_, w, _) = collect(&mut ws, "after").await;
    assert_eq!(w.len(), 5);
    // Cancelling what does not exist is an error naming the id.
    send(&mut ws, json!({"type": "cancel", "id": "nothing"})).await;
    let e = next(&mut ws).await;
    assert_eq!(
        (e["type"].as_str(), e["id"].as_str()),
        (Some("error"), Some("nothing"))
    );
}

#[tokio::test]
async fn a_duplicate_plan_id_is_refused_until_its_plan_ends() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut slow = x_line(100);
    slow["duration"] = json!(5.0);
    send(
        &mut ws,
        json!({"type": "plan", "id": "d", "request": slow, "pace": "realtime"}),
    )
    .await;
    assert_eq!(next(&mut ws).await["type"], "started");
    // While "d" streams, a second "d" is refused, with no id (the first "d" goes on) and not
    // queued: the cancel below names one plan, and nothing of a second "d" follows it.
    send(
        &mut ws,
        json!({"type": "plan", "id": "d", "request": x_line(3)}),
    )
    .await;
    let refused = loop {
        let m = next(&mut ws).await;
        if m["type"] != "waypoint" {
            break m;
        }
        assert_eq!(m["id"], "d");
    };
    assert_eq!(refused["type"], "error", "{refused}");
    assert_eq!(refused["id"], Value::Null);
    assert_eq!(refused["problem"]["code"], "duplicate_id");
    assert_eq!(refused["problem"]["status"], 422);
    assert_eq!(refused["problem"]["id"], "d");
    let detail = refused["problem"]["detail"].as_str().unwrap();
    assert!(detail.contains("\"d\""), "{detail}");
    send(&mut ws, json!({"type": "cancel", "id": "d"})).await;
    loop {
        let m = next(&mut ws).await;
        if m["type"] == "cancelled" {
            assert_eq!(m["id"], "d");
            break;
        }
        assert_eq!(m["type"], "waypoint");
    }
    // Cancelled, the id is free: a new "d" runs, and then a cancel of "d" names nothing.
    send(
        &mut ws,
        json!({"type": "plan", "id": "d", "request": x_line(4)}),
    )
    .await;
    let (_, w, _) = collect(&mut ws, "d").await;
    assert_eq!(w.len(), 4);
    send(&mut ws, json!({"type": "cancel", "id": "d"})).await;
    let e = next(&mut ws).await;
    assert_eq!(
        (e["type"].as_str(), e["id"].as_str()),
        (Some("error"), Some("d"))
    );
    assert_eq!(e["problem"]["status"], 404);
}

#[tokio::test]
async fn bad_messages_get_errors_and_the_socket_stays_open() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    ws.send(Message::Text("{not json".into())).await.unwrap();
    let e = next(&mut ws).await;
    assert_eq!(e["type"], "error");
    assert_eq!(e["id"], Value::Null);
    assert_eq!(e["problem"]["status"], 400);
    send(&mut ws, json!({"type": "dance"})).await;
    let e = next(&mut ws).await;
    assert_eq!(
        (e["type"].as_str(), e["id"].clone()),
        (Some("error"), Value::Null)
    );
    // A plan with an invalid request is an error about that plan.
    let mut bad = x_line(1);
    bad["waypoints"] = json!(1);
    send(
        &mut ws,
        json!({"type": "plan", "id": "bad", "request": bad}),
    )
    .await;
    let e = next(&mut ws).await;
    assert_eq!(e["id"], "bad");
    assert_eq!(e["problem"]["errors"][0]["pointer"], "/request/waypoints");
    // A bad speed limit points into the request too.
    let mut bad = x_line(10);
    bad["robot"] = json!({"joint_velocity_limits": [1, 1, 1, 0, 1, 1, 1]});
    send(
        &mut ws,
        json!({"type": "plan", "id": "slow", "request": bad}),
    )
    .await;
    let e = next(&mut ws).await;
    assert_eq!(e["id"], "slow");
    assert_eq!(
        e["problem"]["errors"][0]["pointer"],
        "/request/robot/joint_velocity_limits/3"
    );
    // An impossible plan is an error with the planner's location.
    let mut far = x_line(100);
    far["goal"]["position"] = json!([0.2, -1.6, 0.3]);
    send(
        &mut ws,
        json!({"type": "plan", "id": "far", "request": far}),
    )
    .await;
    let e = next(&mut ws).await;
    assert_eq!(e["problem"]["code"], "out_of_reach");
    assert!(e["problem"]["waypoint"].as_u64().is_some());
    send(
        &mut ws,
        json!({"type": "plan", "id": "ok", "request": x_line(3)}),
    )
    .await;
    collect(&mut ws, "ok").await;
}

#[tokio::test]
async fn an_oversized_message_closes_with_1009() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let big = format!(
        "{{\"type\": \"plan\", \"id\": \"{}\"}}",
        "x".repeat(1 << 21)
    );
    let _ = ws.send(Message::Text(big.into())).await;
    let closed = loop {
        match tokio::time::timeout(Duration::from_secs(10), ws.next())
            .await
            .expect("an answer")
        {
            Some(Ok(Message::Close(frame))) => break frame,
            Some(Ok(_)) => continue,
            other => panic!("expected a close frame, got {other:?}"),
        }
    };
    assert_eq!(
        closed.expect("a close frame with a code").code,
        CloseCode::Size
    );
}

#[tokio::test]
async fn a_client_that_disconnects_mid_stream_leaves_the_server_well() {
    let base = start_server().await;
    let mut ws = connect(&base).await;
    let mut req = x_line(1000);
    req["duration"] = json!(30.0);
    send(
        &mut ws,
        json!({"type": "plan", "id": "gone", "request": req, "pace": "realtime"}),
    )
    .await;
    assert_eq!(next(&mut ws).await["type"], "started");
    drop(ws);
    let mut ws = connect(&base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "next", "request": x_line(10)}),
    )
    .await;
    collect(&mut ws, "next").await;
}

#[tokio::test]
async fn a_client_that_never_reads_is_closed() {
    let settings = StreamSettings {
        ping_interval: Duration::from_millis(100),
        idle_timeout: Duration::from_millis(400),
        send_timeout: Duration::from_millis(300),
    };
    let base = start_server_with(AppState::new(Settings {
        stream: settings,
        ..Settings::with_blocking_limit(2)
    }))
    .await;
    let mut ws = connect(&base).await;
    // Not reading: pings go unanswered and, with a long plan, sends back up.
    send(
        &mut ws,
        json!({"type": "plan", "id": "flood", "request": x_line(100_000)}),
    )
    .await;
    tokio::time::sleep(Duration::from_secs(3)).await;
    // Drain: the stream must end (closed by the server), not run on.
    let ended = tokio::time::timeout(Duration::from_secs(20), async {
        while let Some(m) = ws.next().await {
            match m {
                Ok(Message::Close(_)) | Err(_) => return true,
                Ok(_) => {}
            }
        }
        true
    })
    .await
    .unwrap_or(false);
    assert!(ended, "the server kept a client that did not read");
}

#[tokio::test]
async fn an_idle_client_is_closed() {
    let settings = StreamSettings {
        ping_interval: Duration::from_millis(100),
        idle_timeout: Duration::from_millis(300),
        send_timeout: Duration::from_secs(5),
    };
    let base = start_server_with(AppState::new(Settings {
        stream: settings,
        ..Settings::with_blocking_limit(2)
    }))
    .await;
    let mut ws = connect(&base).await;
    // Not reading means not answering pings: after the idle timeout the server closes. Reading
    // then meets the server's close frame (code 1000), or, when the client first tries to answer
    // the stale pings, the closed connection.
    tokio::time::sleep(Duration::from_secs(1)).await;
    let outcome = loop {
        match tokio::time::timeout(Duration::from_secs(5), ws.next())
            .await
            .expect("the server acts")
        {
            Some(Ok(Message::Close(f))) => break Some(f.expect("a code").code),
            Some(Ok(_)) => continue,
            Some(Err(_)) | None => break None,
        }
    };
    assert!(
        matches!(outcome, None | Some(CloseCode::Normal)),
        "{outcome:?}"
    );
    // And the socket is gone for good.
    let _ = ws.send(Message::Text("{}".into())).await;
    let after = tokio::time::timeout(Duration::from_secs(5), ws.next())
        .await
        .expect("no hang");
    assert!(!matches!(after, Some(Ok(Message::Text(_)))));
}
