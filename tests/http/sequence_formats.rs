//! A sequence as CSV (`Accept: text/csv`) against a real server: the line endpoint's columns
//! and `segment`, every number read back equal to the JSON answer's, and failures still
//! problem documents.

use crate::common;

use common::{lwa_sequence::HOME, numbers, post, start_server};
use serde_json::{Value, json};

fn sequence() -> Value {
    json!({
        "start": {"joints": HOME},
        "segments": [
            {"type": "ptp", "goal": {"joints": [0.5, 0.7, -0.1, 1.3, 0.3, 0.8, 0.2]}},
            {"type": "ptp", "goal": {"joints": HOME}},
        ],
        "limits": {"joint_velocity": [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
                   "joint_acceleration": [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0]},
        "sample_time": 0.02,
    })
}

async fn csv(base: &str, body: &Value) -> reqwest::Response {
    reqwest::Client::new()
        .post(format!("{base}/v1/trajectories/sequence"))
        .header("accept", "text/csv")
        .json(body)
        .send()
        .await
        .unwrap()
}

#[tokio::test]
async fn csv_reads_back_to_the_numbers_of_the_json_with_the_segment() {
    let base = start_server().await;
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &sequence()).await;
    assert_eq!(status, 200, "{plan}");
    let r = csv(&base, &sequence()).await;
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let text = r.text().await.unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut expected = vec!["t".to_string(), "s".to_string()];
    for prefix in ["q", "dq", "ddq"] {
        expected.extend((1..=7).map(|j| format!("{prefix}{j}")));
    }
    expected.extend(["x", "y", "z", "qw", "qx", "qy", "qz", "psi", "segment"].map(String::from));
    assert_eq!(header, expected);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let waypoints = plan["waypoints"].as_array().unwrap();
    assert_eq!(rows.len(), waypoints.len());
    let mut segments = std::collections::BTreeSet::new();
    for (row, w) in rows.iter().zip(waypoints) {
        let mut json_row = vec![w["t"].as_f64().unwrap(), w["s"].as_f64().unwrap()];
        for member in ["joints", "velocities", "accelerations"] {
            json_row.extend(numbers(&w[member]));
        }
        json_row.extend(numbers(&w["pose"]["position"]));
        let q = &w["pose"]["quaternion"];
        json_row.extend(["w", "x", "y", "z"].map(|c| q[c].as_f64().unwrap()));
        json_row.push(w["arm_angle"].as_f64().unwrap());
        json_row.push(w["segment"].as_f64().unwrap());
        assert_eq!(*row, json_row, "exactly the same numbers");
        segments.insert(w["segment"].as_u64().unwrap());
    }
    assert_eq!(segments.into_iter().collect::<Vec<_>>(), vec![0, 1]);
}

#[tokio::test]
async fn a_failure_is_a_problem_document_whatever_the_accept_header() {
    let base = start_server().await;
    let mut bad = sequence();
    bad["sample_time"] = json!(0.0);
    let r = csv(&base, &bad).await;
    assert_eq!(r.status(), 422);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let problem: Value = r.json().await.unwrap();
    assert_eq!(problem["errors"][0]["pointer"], "/sample_time", "{problem}");
}
