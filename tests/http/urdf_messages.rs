//! URDF imports refused with their true cause (issue 23 point 6): a joint without `<limit>`
//! named, XML that is not well-formed with its line and column, XML that is not URDF, an
//! undeclared link named, and xacro with the advice to expand it; all 400
//! `malformed-document`, none a `not_srs`.

use crate::common;

use serde_json::Value;

const IIWA14: &str = include_str!("../data/iiwa14.urdf");

async fn import(base: &str, document: &str) -> (u16, Value) {
    let r = reqwest::Client::new()
        .post(format!("{base}/v1/robots/urdf"))
        .header("content-type", "application/xml")
        .body(document.to_string())
        .send()
        .await
        .unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

/// The answer must be a 400 `malformed-document` whose detail holds every one of `words`.
fn assert_malformed(answer: &(u16, Value), words: &[&str]) {
    let (status, problem) = answer;
    assert_eq!(*status, 400, "{problem}");
    assert_eq!(
        problem["type"], "urn:swivel:problem:malformed-document",
        "{problem}"
    );
    let detail = problem["detail"].as_str().unwrap();
    for w in words {
        assert!(detail.contains(w), "{detail:?} does not say {w:?}");
    }
}

/// The fixture with the `<limit .../>` of joint `name` removed.
fn without_limit(name: &str) -> String {
    let at = IIWA14.find(&format!("<joint name=\"{name}\"")).unwrap();
    let limit = at + IIWA14[at..].find("<limit").unwrap();
    let end = limit + IIWA14[limit..].find("/>").unwrap() + 2;
    format!("{}{}", &IIWA14[..limit], &IIWA14[end..])
}

#[tokio::test]
async fn the_fixture_imports() {
    let base = common::start_server().await;
    assert_eq!(import(&base, IIWA14).await.0, 200);
}

#[tokio::test]
async fn a_revolute_joint_without_limit_is_named() {
    let base = common::start_server().await;
    let answer = import(&base, &without_limit("A3")).await;
    assert_malformed(&answer, &["\"A3\"", "no <limit>", "continuous"]);
    assert!(answer.1.get("code").is_none());
}

#[tokio::test]
async fn a_continuous_joint_needs_no_limit() {
    let base = common::start_server().await;
    let document = without_limit("A1").replacen(
        "<joint name=\"A1\" type=\"revolute\">",
        "<joint name=\"A1\" type=\"continuous\">",
        1,
    );
    let (status, robot) = import(&base, &document).await;
    assert_eq!(status, 200, "{robot}");
}

/// Line and column (1-based) of byte `at` in `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = at - before.rfind('\n').map_or(0, |n| n + 1) + 1;
    (line, column)
}

#[tokio::test]
async fn xml_that_is_not_well_formed_says_where() {
    let base = common::start_server().await;
    // A closing tag that does not match, on a known line.
    let at = IIWA14.find("<link name=\"link_3\"/>").unwrap();
    let broken = format!(
        "{}<link name=\"link_3\"></joint>{}",
        &IIWA14[..at],
        &IIWA14[at + 21..]
    );
    let (line, _) = line_column(&broken, at);
    assert_malformed(
        &import(&base, &broken).await,
        &["not well-formed XML", &format!("line {line}, column")],
    );
    // Truncated: the document ends inside an element.
    let cut = IIWA14.find("<joint name=\"A4\"").unwrap() + 10;
    let truncated = &IIWA14[..cut];
    let (line, _) = line_column(truncated, cut);
    assert_malformed(
        &import(&base, truncated).await,
        &["not well-formed XML", &format!("line {line}, column")],
    );
}

#[tokio::test]
async fn xml_that_is_not_urdf_is_malformed() {
    let base = common::start_server().await;
    assert_malformed(
        &import(&base, "<foo><bar/></foo>").await,
        &["not a URDF document", "<foo>", "<robot>"],
    );
}

#[tokio::test]
async fn an_undeclared_link_is_named() {
    let base = common::start_server().await;
    let document = IIWA14.replacen("<link name=\"link_3\"/>", "", 1);
    assert_malformed(
        &import(&base, &document).await,
        &["\"A3\"", "child link \"link_3\"", "declares"],
    );
}

#[tokio::test]
async fn xacro_is_told_to_run_xacro_first() {
    let base = common::start_server().await;
    let declared = IIWA14.replacen(
        "<robot name=\"lbr_iiwa14_r820\">",
        "<robot name=\"lbr_iiwa14_r820\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n  <xacro:property name=\"d\" value=\"0.36\"/>",
        1,
    );
    let undeclared = IIWA14.replacen(
        "<robot name=\"lbr_iiwa14_r820\">",
        "<robot name=\"lbr_iiwa14_r820\">\n  <xacro:include filename=\"arm.xacro\"/>",
        1,
    );
    let substituted = IIWA14.replacen("xyz=\"0 0 0.1575\"", "xyz=\"0 0 ${d}\"", 1);
    for document in [declared, undeclared, substituted] {
        assert_malformed(
            &import(&base, &document).await,
            &["xacro", "expand it first"],
        );
    }
}

#[tokio::test]
async fn limits_the_model_refuses_name_the_joint() {
    let base = common::start_server().await;
    let at = IIWA14.find("<joint name=\"A3\"").unwrap();
    let limit = at + IIWA14[at..].find("<limit").unwrap();
    let end = limit + IIWA14[limit..].find("/>").unwrap() + 2;
    let document = format!(
        "{}<limit lower=\"0\" upper=\"0\" effort=\"1\" velocity=\"1\"/>{}",
        &IIWA14[..limit],
        &IIWA14[end..]
    );
    let (status, problem) = import(&base, &document).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["code"], "invalid_limits", "{problem}");
    assert_eq!(problem["joint"], "A3", "{problem}");
    assert_eq!(problem["title"], "A joint's limits are refused");
}
