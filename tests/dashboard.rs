//! The dashboard in a real headless Chromium (WebDriver through chromedriver) against the real
//! server: plan the thesis' X line, an unreachable goal, the self-motion view; screenshots of
//! each go to target/dashboard-*.png.
//!
//! Ignored by default because it needs Debian's `chromium` and `chromium-driver`; `.ci/run`
//! installs both and runs it with `--include-ignored`. It fails, never skips, when they are
//! missing.

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::{Value, json};

mod common;
use common::start_server;

/// chromedriver and the profile directory its browser uses.
struct Driver(Child, String);

impl Drop for Driver {
    // The browsers chromedriver started go with it, even when the test fails half-way: they are
    // found by their profile directory, which is this test's alone.
    fn drop(&mut self) {
        let _ = Command::new("pkill")
            .arg("-KILL")
            .arg("-f")
            .arg(&self.1)
            .status();
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

async fn browser() -> (Driver, Client) {
    let chromedriver =
        std::env::var("CHROMEDRIVER").unwrap_or_else(|_| "/usr/bin/chromedriver".into());
    let chrome = std::env::var("CHROME").unwrap_or_else(|_| "/usr/bin/chromium".into());
    assert!(
        std::path::Path::new(&chromedriver).exists(),
        "{chromedriver} is missing: apt-get install chromium-driver"
    );
    assert!(
        std::path::Path::new(&chrome).exists(),
        "{chrome} is missing: apt-get install chromium"
    );
    let port = free_port();
    let child = Command::new(&chromedriver)
        .arg(format!("--port={port}"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromedriver starts");
    let profile = std::env::temp_dir().join(format!("swivel-chrome-{port}"));
    let driver = Driver(child, profile.display().to_string());
    let caps = json!({
        "goog:chromeOptions": {
            "binary": chrome,
            "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                     "--no-first-run", "--disable-background-networking", "--disable-component-update",
                     "--disable-sync", "--window-size=1280,800", format!("--user-data-dir={}", profile.display())]
        }
    });
    let serde_json::Value::Object(caps) = caps else {
        unreachable!()
    };
    let url = format!("http://127.0.0.1:{port}");
    for _ in 0..100 {
        let mut builder =
            ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new());
        builder.capabilities(caps.clone());
        if let Ok(client) = builder.connect(&url).await {
            return (driver, client);
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("chromedriver did not accept a session on {url}");
}

async fn by_test_id(c: &Client, id: &str) -> fantoccini::elements::Element {
    c.wait()
        .at_most(Duration::from_secs(20))
        .for_element(Locator::Css(&format!("[data-testid=\"{id}\"]")))
        .await
        .unwrap_or_else(|e| panic!("no element {id}: {e}"))
}

/// `[series name, data-points]` of every series drawn in the element with this test id.
async fn series(c: &Client, id: &str) -> Vec<(String, usize)> {
    let script = format!(
        "return [...document.querySelectorAll('[data-testid=\"{id}\"] [data-series]')].map(e => [e.getAttribute('data-series'), +e.getAttribute('data-points')]);"
    );
    let v = c.execute(&script, vec![]).await.unwrap();
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p[0].as_str().unwrap().to_string(),
                p[1].as_u64().unwrap() as usize,
            )
        })
        .collect()
}

async fn wait_until(c: &Client, script: &str, what: &str) {
    for _ in 0..200 {
        if c.execute(script, vec![]).await.unwrap() == Value::Bool(true) {
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    screenshot(c, "timeout").await;
    let state = c
        .execute(
            "return [document.getElementById('status').textContent, document.getElementById('error').textContent, window.swivelErrors];",
            vec![],
        )
        .await
        .unwrap();
    panic!("timed out waiting for {what}; status, error, page errors: {state}");
}

async fn screenshot(c: &Client, name: &str) {
    let png = c.screenshot().await.unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(format!("dashboard-{name}.png")), png).unwrap();
}

fn points(all: &[(String, usize)], name: &str) -> Option<usize> {
    all.iter().find(|s| s.0 == name).map(|s| s.1)
}

#[tokio::test]
#[ignore = "needs chromium and chromedriver; bash .ci/run installs them and runs this test"]
async fn dashboard_plans_and_shows_errors_and_self_motion() {
    let base = start_server().await;
    let (_driver, c) = browser().await;
    c.goto(&format!("{base}/")).await.unwrap();
    wait_until(
        &c,
        "return document.getElementById('status').textContent === 'connected';",
        "the WebSocket",
    )
    .await;

    // The thesis' X line.
    by_test_id(&c, "preset-x-line").await.click().await.unwrap();
    by_test_id(&c, "plan").await.click().await.unwrap();
    wait_until(
        &c,
        "return document.getElementById('status').textContent.startsWith('planned');",
        "the plan",
    )
    .await;
    let visible = c
        .execute(
            "return document.querySelector('[data-testid=\"joint-plot\"]').offsetParent !== null;",
            vec![],
        )
        .await
        .unwrap();
    assert_eq!(visible, json!(true));
    let joints = series(&c, "joint-plot").await;
    for j in 1..=7 {
        assert_eq!(
            points(&joints, &format!("q{j}")),
            Some(100),
            "joint trace q{j}: {joints:?}"
        );
    }
    let band = series(&c, "band-plot").await;
    assert!(points(&band, "band").unwrap_or(0) >= 100, "{band:?}");
    assert_eq!(points(&band, "arm-angle"), Some(100));
    let paths = series(&c, "path-plot").await;
    for p in [
        "elbow-xy", "elbow-xz", "elbow-yz", "tool-xy", "tool-xz", "tool-yz",
    ] {
        assert_eq!(points(&paths, p), Some(100), "{p}: {paths:?}");
    }
    let summary = by_test_id(&c, "summary").await.text().await.unwrap();
    assert!(summary.contains("configuration"), "{summary}");
    assert!(
        summary
            .lines()
            .any(|l| l.starts_with("configuration") && (l.contains('+') || l.contains('-'))),
        "{summary}"
    );
    screenshot(&c, "plan").await;

    // The same line with both orientations given as quaternions.
    c.execute(
        "for (const p of ['start', 'goal']) { const s = document.getElementById(p + '-orientation'); \
         s.value = 'quaternion'; s.dispatchEvent(new Event('change')); }",
        vec![],
    )
    .await
    .unwrap();
    by_test_id(&c, "plan").await.click().await.unwrap();
    wait_until(
        &c,
        "return document.getElementById('status').textContent.startsWith('planned');",
        "the quaternion plan",
    )
    .await;
    assert_eq!(points(&series(&c, "joint-plot").await, "q1"), Some(100));
    by_test_id(&c, "preset-x-line").await.click().await.unwrap();

    // An unreachable goal shows the planner's message where the person is looking.
    let x = by_test_id(&c, "goal-position-x").await;
    x.clear().await.unwrap();
    x.send_keys("1.5").await.unwrap();
    by_test_id(&c, "plan").await.click().await.unwrap();
    wait_until(
        &c,
        "return !document.querySelector('[data-testid=error]').hidden;",
        "the error",
    )
    .await;
    let error = by_test_id(&c, "error").await.text().await.unwrap();
    assert!(
        error.contains("out of reach") && error.contains("waypoint"),
        "{error}"
    );
    screenshot(&c, "unreachable").await;

    // Self-motion of the start pose: seven curves and the feasible band.
    by_test_id(&c, "preset-x-line").await.click().await.unwrap();
    by_test_id(&c, "self-motion-tab")
        .await
        .click()
        .await
        .unwrap();
    wait_until(
        &c,
        "return document.querySelectorAll('[data-testid=\"self-motion-plot\"] [data-series^=\"q\"]').length >= 7;",
        "the self-motion curves",
    )
    .await;
    let shown = c
        .execute(
            "return [document.getElementById('self-motion-view').offsetParent !== null, document.getElementById('plan-view').offsetParent === null];",
            vec![],
        )
        .await
        .unwrap();
    assert_eq!(
        shown,
        json!([true, true]),
        "the self-motion view replaces the plan view"
    );
    let self_motion = series(&c, "self-motion-plot").await;
    for j in 1..=7 {
        assert_eq!(
            points(&self_motion, &format!("q{j}")),
            Some(361),
            "{self_motion:?}"
        );
    }
    assert!(
        points(&self_motion, "feasible").unwrap_or(0) >= 1,
        "{self_motion:?}"
    );
    screenshot(&c, "self-motion").await;

    // Readable on a phone-width screen: nothing wider than the window.
    c.set_window_size(390, 844).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    let fits = c
        .execute(
            "return document.documentElement.scrollWidth <= window.innerWidth + 1;",
            vec![],
        )
        .await
        .unwrap();
    screenshot(&c, "phone").await;
    assert_eq!(
        fits,
        json!(true),
        "the page scrolls sideways at phone width"
    );

    let errors = c
        .execute("return window.swivelErrors;", vec![])
        .await
        .unwrap();
    assert_eq!(errors, json!([]), "the page met errors");
    c.close().await.unwrap();
}
