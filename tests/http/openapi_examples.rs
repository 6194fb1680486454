//! The OpenAPI document as generators and API browsers read it (issue 25 points 2 and 3):
//! every JSON request body has an example the real server answers 200, the plan answers have
//! examples holding every member their schema requires, fixed-size arrays are `items` with
//! counts (no tuple schemas), the problem's extension members are declared, and the bounds the
//! server checks are stated.

use crate::common;

use serde_json::Value;

fn document() -> Value {
    serde_json::from_str(&swivel::api::openapi::document()).unwrap()
}

/// `schema` with its `$ref` (one level, as utoipa writes them) resolved in `doc`.
fn resolved<'a>(doc: &'a Value, schema: &'a Value) -> &'a Value {
    match schema["$ref"].as_str() {
        Some(r) => {
            let name = r.trim_start_matches("#/components/schemas/");
            resolved(doc, &doc["components"]["schemas"][name])
        }
        None => schema,
    }
}

/// Every member `value` lacks that `schema` requires, by JSON pointer, through objects,
/// arrays, `allOf` and (for an untagged union) the first `oneOf` branch that fits.
fn missing(doc: &Value, schema: &Value, value: &Value, at: &str) -> Vec<String> {
    let schema = resolved(doc, schema);
    let mut out = Vec::new();
    if let Some(parts) = schema["allOf"].as_array() {
        for part in parts {
            out.extend(missing(doc, part, value, at));
        }
    }
    if let Some(branches) = schema["oneOf"].as_array() {
        let fits: Vec<Vec<String>> = branches
            .iter()
            .map(|b| missing(doc, b, value, at))
            .collect();
        if !fits.iter().any(Vec::is_empty) {
            out.push(format!("{at}: no branch of oneOf fits ({fits:?})"));
        }
    }
    if let (Some(required), Some(object)) = (schema["required"].as_array(), value.as_object()) {
        for name in required.iter().filter_map(Value::as_str) {
            if !object.contains_key(name) {
                out.push(format!("{at}/{name}"));
            }
        }
    }
    if let (Some(properties), Some(object)) = (schema["properties"].as_object(), value.as_object())
    {
        for (name, v) in object {
            if let Some(s) = properties.get(name) {
                out.extend(missing(doc, s, v, &format!("{at}/{name}")));
            }
        }
    }
    if let (Some(items), Some(array)) = (schema.get("items"), value.as_array()) {
        for (i, v) in array.iter().enumerate() {
            out.extend(missing(doc, items, v, &format!("{at}/{i}")));
        }
    }
    out
}

#[tokio::test]
async fn every_json_request_example_is_answered_200() {
    let doc = document();
    let base = common::start_server().await;
    let mut posted = 0;
    for (path, item) in doc["paths"].as_object().unwrap() {
        let Some(body) = item["post"]["requestBody"]["content"].as_object() else {
            continue;
        };
        if let Some(json) = body.get("application/json") {
            let example = json
                .get("example")
                .unwrap_or_else(|| panic!("POST {path} has no request example"));
            let (status, answer) = common::post(&base, path, example).await;
            assert_eq!(status, 200, "POST {path} {example}: {answer}");
            posted += 1;
        }
    }
    // fk, fk/batch, ik, ik/batch, feasible, profile, workspace, line, sequence.
    assert_eq!(posted, 9);
}

#[tokio::test]
async fn the_urdf_example_imports_as_the_iiwa14() {
    let doc = document();
    let example = doc["paths"]["/v1/robots/urdf"]["post"]["requestBody"]["content"]
        ["application/xml"]["example"]
        .as_str()
        .unwrap()
        .to_string();
    let base = common::start_server().await;
    let r = reqwest::Client::new()
        .post(format!("{base}/v1/robots/urdf"))
        .header("content-type", "application/xml")
        .body(example)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let robot: Value = r.json().await.unwrap();
    for q in [
        [0.3, 0.5, -0.2, -1.2, 0.4, 0.8, 0.1],
        [-1.0, -0.5, 1.0, 0.7, -2.0, -1.1, 2.0],
    ] {
        let (_, mine) = common::post(
            &base,
            "/v1/fk",
            &serde_json::json!({"joints": q, "robot": robot}),
        )
        .await;
        let (_, model) = common::post(
            &base,
            "/v1/fk",
            &serde_json::json!({"joints": q, "robot": {"model": "iiwa14"}}),
        )
        .await;
        for i in 0..3 {
            let (a, b) = (&mine["pose"], &model["pose"]);
            assert!(
                (a["position"][i].as_f64().unwrap() - b["position"][i].as_f64().unwrap()).abs()
                    < 1e-12
            );
            for j in 0..3 {
                let d =
                    a["rotation"][i][j].as_f64().unwrap() - b["rotation"][i][j].as_f64().unwrap();
                assert!(d.abs() < 1e-12, "{a} {b}");
            }
        }
    }
}

#[test]
fn plan_answers_have_examples_with_every_required_member() {
    let doc = document();
    for path in ["/v1/trajectories/line", "/v1/trajectories/sequence"] {
        let content =
            &doc["paths"][path]["post"]["responses"]["200"]["content"]["application/json"];
        let example = content
            .get("example")
            .unwrap_or_else(|| panic!("{path}'s 200 has no example"));
        let gaps = missing(&doc, &content["schema"], example, "");
        assert!(gaps.is_empty(), "{path}: the example lacks {gaps:?}");
        assert!(example["waypoints"].as_array().unwrap().len() >= 3);
    }
}

#[test]
fn the_required_member_check_finds_a_missing_member() {
    // The check above must be able to fail: a waypoint without its joints is caught.
    let doc = document();
    let content = &doc["paths"]["/v1/trajectories/line"]["post"]["responses"]["200"]["content"]["application/json"];
    let mut example = content["example"].clone();
    example["waypoints"][1]
        .as_object_mut()
        .unwrap()
        .remove("joints");
    let gaps = missing(&doc, &content["schema"], &example, "");
    assert!(!gaps.is_empty());
}

/// Every subschema of `v`, depth first.
fn walk<'a>(v: &'a Value, out: &mut Vec<&'a Value>) {
    out.push(v);
    match v {
        Value::Object(m) => m.values().for_each(|x| walk(x, out)),
        Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
        _ => {}
    }
}

#[test]
fn fixed_size_arrays_are_items_with_counts() {
    let doc = document();
    let mut all = Vec::new();
    walk(&doc, &mut all);
    for v in all {
        if let Some(o) = v.as_object() {
            assert!(!o.contains_key("prefixItems"), "a tuple schema: {v}");
            assert!(
                o.get("items") != Some(&Value::Bool(false)),
                "items: false: {v}"
            );
        }
    }
    let pose = &doc["components"]["schemas"]["PoseIn"]["oneOf"];
    let matrix = pose
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["title"] == "homogeneous matrix")
        .unwrap();
    let m = &matrix["properties"]["matrix"];
    assert_eq!(
        (m["minItems"].as_u64(), m["maxItems"].as_u64()),
        (Some(4), Some(4))
    );
    assert_eq!(m["items"]["minItems"].as_u64(), Some(4));
}

#[test]
fn the_problem_declares_its_extension_members() {
    let doc = document();
    let problem = &doc["components"]["schemas"]["Problem"];
    for member in [
        "type",
        "title",
        "status",
        "detail",
        "errors",
        "code",
        "waypoint",
        "s",
        "segment",
        "blocking_joints",
        "blocking_constraints",
        "joints",
        "configuration",
        "minimum_duration",
        "t",
        "constraint",
        "clearance",
        "pointer",
    ] {
        assert!(
            problem["properties"].get(member).is_some(),
            "Problem lacks {member}"
        );
    }
    assert_eq!(problem["additionalProperties"], Value::Bool(true));
}

#[tokio::test]
async fn the_members_of_real_refusals_are_declared() {
    let doc = document();
    let declared = doc["components"]["schemas"]["Problem"]["properties"]
        .as_object()
        .unwrap()
        .clone();
    let base = common::start_server().await;
    let i = serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    let refusals = [
        (
            "/v1/trajectories/line",
            serde_json::json!({"start": {"position": [0.2, -0.3, 0.3], "rotation": i},
                               "goal": {"position": [0.2, -0.9, 0.3], "rotation": i}}),
        ),
        (
            "/v1/trajectories/sequence",
            serde_json::json!({"start": {"joints": [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1]},
                               "segments": [{"type": "lin", "goal": {"position": [0.2, -0.9, 0.3], "rotation": i}}],
                               "limits": {"joint_acceleration": [3, 3, 3, 3, 3, 3, 3]}}),
        ),
        ("/v1/fk", serde_json::json!({"joints": [0, 0, 0]})),
    ];
    for (path, body) in refusals {
        let (status, problem) = common::post(&base, path, &body).await;
        assert_eq!(status, 422, "{problem}");
        for member in problem.as_object().unwrap().keys() {
            assert!(
                declared.contains_key(member),
                "{path}: `{member}` is not declared"
            );
        }
        assert!(missing(&doc, &doc["components"]["schemas"]["Problem"], &problem, "").is_empty());
    }
}

#[test]
fn the_bounds_the_server_checks_are_stated() {
    let doc = document();
    let s = &doc["components"]["schemas"];
    let segments = &s["SequenceRequestDto"]["properties"]["segments"];
    assert_eq!(segments["minItems"].as_u64(), Some(1));
    assert_eq!(segments["maxItems"].as_u64(), Some(100));
    for batch in ["FkBatchRequest", "IkBatchRequest"] {
        assert_eq!(
            s[batch]["properties"]["items"]["maxItems"].as_u64(),
            Some(10_000),
            "{batch}"
        );
    }
}
