//! The dashboard in a real headless Chromium (WebDriver through chromedriver) against the real
//! server: plan the thesis' X line and look at every view (the 3D arm, positions, velocities,
//! accelerations, paths), rotate the 3D view, download the exports, plan on an iiwa 7 and from
//! start joints, an unreachable goal, the self-motion view; edit, plan and export a sequence;
//! keep the iiwa 14 within its own limits (the pick and place example on the model's defaults,
//! a "one for all" 200 deg/s held to them, a scaling factor, a time-optimal line); screenshots
//! of each go to /tmp/dash-*.png (desktop and phone width).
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

/// chromedriver, the profile directory its browser uses and the browser's download directory.
struct Driver(Child, String, std::path::PathBuf);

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
        let _ = std::fs::remove_dir_all(&self.2);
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
    let downloads = std::env::temp_dir().join(format!("swivel-downloads-{port}"));
    std::fs::create_dir_all(&downloads).unwrap();
    let driver = Driver(child, profile.display().to_string(), downloads.clone());
    let caps = json!({
        "goog:chromeOptions": {
            "binary": chrome,
            "args": ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                     "--no-first-run", "--disable-background-networking", "--disable-component-update",
                     "--disable-sync", "--window-size=1280,800", format!("--user-data-dir={}", profile.display())],
            "prefs": {"download.default_directory": downloads.display().to_string(),
                      "download.prompt_for_download": false,
                      "profile.default_content_setting_values.automatic_downloads": 1}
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
            "return [document.getElementById('status').textContent, document.getElementById('connection').textContent, document.getElementById('error').textContent, window.swivelErrors];",
            vec![],
        )
        .await
        .unwrap();
    panic!("timed out waiting for {what}; status, connection, error, page errors: {state}");
}

/// A screenshot of the window as it is, to /tmp/dash-NAME.png.
async fn screenshot(c: &Client, name: &str) {
    let png = c.screenshot().await.unwrap();
    std::fs::write(std::env::temp_dir().join(format!("dash-{name}.png")), png).unwrap();
}

/// Click the element with this test id, scrolled to the middle of the window first (the form's
/// sticky Plan button would cover it at the bottom edge).
async fn click(c: &Client, id: &str) {
    let e = by_test_id(c, id).await;
    c.execute(
        "arguments[0].scrollIntoView({block: 'center'});",
        vec![serde_json::to_value(&e).unwrap()],
    )
    .await
    .unwrap();
    e.click().await.unwrap();
}

/// Where two JSON documents differ (a JSON pointer and both values), numbers compared as f64
/// (the browser writes 1.0 as 1).
fn difference(a: &Value, b: &Value, at: &str) -> Option<String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) if x.as_f64() == y.as_f64() => None,
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| difference(p, q, &format!("{at}/{i}"))),
        (Value::Object(x), Value::Object(y))
            if x.keys().collect::<Vec<_>>() == y.keys().collect::<Vec<_>>() =>
        {
            x.iter()
                .find_map(|(k, p)| difference(p, &y[k], &format!("{at}/{k}")))
        }
        _ if a == b => None,
        _ => Some(format!("{at}: {a} against {b}")),
    }
}

/// The robot description the server makes of a URDF document.
async fn urdf_description(base: &str, urdf: &str) -> Value {
    reqwest::Client::new()
        .post(format!("{base}/v1/robots/urdf"))
        .header("content-type", "application/xml")
        .body(urdf.to_string())
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

/// Import a URDF document through the page's form; the URDF model is then selected.
async fn import_urdf(c: &Client, urdf: &str) {
    c.execute(
        "document.getElementById('urdf-box').open = true; document.getElementById('urdf-text').value = arguments[0]; \
         document.querySelector('[data-testid=\"robot-select\"]').value = 'lwa';",
        vec![json!(urdf)],
    )
    .await
    .unwrap();
    click(c, "urdf-import").await;
    wait_until(
        c,
        "return document.querySelector('[data-testid=\"robot-select\"]').value === 'urdf';",
        "the URDF import",
    )
    .await;
}

/// A screenshot of the element with this test id, to /tmp/dash-NAME.png.
async fn element_shot(c: &Client, id: &str, name: &str) {
    let e = by_test_id(c, id).await;
    // In view first: Chromium paints an element below the fold only in part.
    c.execute(
        "arguments[0].scrollIntoView({block: 'center'});",
        vec![serde_json::to_value(&e).unwrap()],
    )
    .await
    .unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let png = e.screenshot().await.unwrap();
    std::fs::write(std::env::temp_dir().join(format!("dash-{name}.png")), png).unwrap();
}

/// A screenshot of the window scrolled to the element with this test id.
async fn scrolled_shot(c: &Client, id: &str, name: &str) {
    let e = by_test_id(c, id).await;
    c.execute(
        "arguments[0].scrollIntoView({block: 'start'}); window.scrollBy(0, -60);",
        vec![serde_json::to_value(&e).unwrap()],
    )
    .await
    .unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    screenshot(c, name).await;
}

/// A screenshot of the whole page at this width (the window made as tall as the page).
async fn full_page(c: &Client, width: u32, name: &str) {
    c.set_window_size(width, 900).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    let height = c
        .execute("return document.documentElement.scrollHeight;", vec![])
        .await
        .unwrap()
        .as_u64()
        .unwrap() as u32;
    c.set_window_size(width, height.clamp(900, 6000) + 120)
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    screenshot(c, name).await;
}

async fn js(c: &Client, script: &str) -> Value {
    c.execute(script, vec![]).await.unwrap()
}

/// A file the browser downloaded, once it is complete.
async fn downloaded(dir: &std::path::Path, name: &str) -> String {
    let path = dir.join(name);
    for _ in 0..100 {
        if let Ok(text) = std::fs::read_to_string(&path)
            && !text.is_empty()
        {
            return text;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let listing: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    panic!("no download {name} in {}: {listing:?}", dir.display());
}

async fn plan_and_wait(c: &Client, what: &str) {
    click(c, "plan").await;
    wait_until(
        c,
        "return document.getElementById('status').textContent.startsWith('planned');",
        what,
    )
    .await;
}

/// Pairs of legend or title texts that overlap, in every plot under the element with this id.
async fn overlapping_labels(c: &Client, id: &str) -> Value {
    js(
        c,
        &format!(
            "const out = []; for (const svg of document.querySelectorAll('[data-testid=\"{id}\"] svg')) {{ \
               const texts = [...svg.querySelectorAll('text.legend, text[font-weight=\"600\"]')].map(t => [t.textContent, t.getBBox()]); \
               for (let i = 0; i < texts.length; i++) for (let k = i + 1; k < texts.length; k++) {{ \
                 const [a, A] = texts[i], [b, B] = texts[k]; \
                 if (A.x < B.x + B.width && B.x < A.x + A.width && A.y < B.y + B.height && B.y < A.y + A.height) out.push([a, b]); \
                 }} \
               for (const [a, A] of texts) if (A.x + A.width > +svg.getAttribute('width') + 1) out.push([a, 'the right edge']); }} \
             return out;"
        ),
    )
    .await
}

fn points(all: &[(String, usize)], name: &str) -> Option<usize> {
    all.iter().find(|s| s.0 == name).map(|s| s.1)
}

#[tokio::test]
#[ignore = "needs chromium and chromedriver; bash .ci/run installs them and runs this test"]
async fn dashboard_plans_and_shows_errors_and_self_motion() {
    let base = start_server().await;
    let (driver, c) = browser().await;
    let downloads = driver.2.clone();
    c.goto(&format!("{base}/")).await.unwrap();
    wait_until(
        &c,
        "return document.getElementById('connection').dataset.state === 'connected';",
        "the WebSocket",
    )
    .await;
    // The help panel explains psi, the configuration signs and the strategies.
    let help = js(
        &c,
        "return document.querySelector('[data-testid=\"help\"]').textContent;",
    )
    .await;
    for words in [
        "psi",
        "q2, q4 and q6",
        "continuous",
        "fraction",
        "max margin",
        "fixed",
    ] {
        assert!(help.as_str().unwrap().contains(words), "help: {words}");
    }
    // Before any plan the plots say so, with no made-up axes.
    let empty = js(
        &c,
        "return document.querySelector('[data-testid=\"joint-plot\"] svg').getAttribute('data-empty');",
    )
    .await;
    assert!(
        empty.as_str().unwrap_or("").starts_with("No plan"),
        "{empty}"
    );

    // The thesis' X line.
    click(&c, "preset-x-line").await;
    plan_and_wait(&c, "the plan").await;
    let visible = c
        .execute(
            "return document.querySelector('[data-testid=\"joint-plot\"]').offsetParent !== null;",
            vec![],
        )
        .await
        .unwrap();
    assert_eq!(visible, json!(true));
    for plot in ["joint-plot", "velocity-plot", "acceleration-plot"] {
        let drawn = series(&c, plot).await;
        for j in 1..=7 {
            assert_eq!(
                points(&drawn, &format!("q{j}")),
                Some(100),
                "{plot} q{j}: {drawn:?}"
            );
        }
    }
    // Each joint's plot has its own two limits (the LWA has no speed limits).
    let joints = series(&c, "joint-plot").await;
    for j in 1..=7 {
        for side in ["lower", "upper"] {
            assert_eq!(
                points(&joints, &format!("q{j}-{side}-limit")),
                Some(2),
                "{joints:?}"
            );
        }
    }
    assert_eq!(
        points(&series(&c, "velocity-plot").await, "q1-upper-limit"),
        None
    );
    let band = series(&c, "band-plot").await;
    assert!(points(&band, "band").unwrap_or(0) >= 100, "{band:?}");
    assert_eq!(points(&band, "arm-angle"), Some(100));
    let paths = series(&c, "path-plot").await;
    for p in [
        "elbow-xy", "elbow-xz", "elbow-yz", "tool-xy", "tool-xz", "tool-yz",
    ] {
        assert_eq!(points(&paths, p), Some(100), "{p}: {paths:?}");
    }
    for p in ["start-xy", "goal-xy", "arm-xz"] {
        assert!(points(&paths, p).is_some(), "{p}: {paths:?}");
    }
    // The path plots' axes hold the whole arm: the base (0, 0) is inside the XZ plot's frame.
    let base_inside = js(
        &c,
        "const svg = document.querySelectorAll('[data-testid=\"path-plot\"] svg')[1]; \
         const arm = svg.querySelector('[data-series=\"arm-xz\"]').getAttribute('d'); \
         const [x, y] = arm.slice(1).split(/[ML]/)[0].split(',').map(Number); \
         const f = svg.querySelector('rect.frame'); \
         return x > +f.getAttribute('x') && x < +f.getAttribute('x') + +f.getAttribute('width') \
             && y > +f.getAttribute('y') && y < +f.getAttribute('y') + +f.getAttribute('height');",
    )
    .await;
    assert_eq!(base_inside, json!(true), "the base is off the XZ plot");
    let summary = by_test_id(&c, "summary").await.text().await.unwrap();
    assert!(
        summary
            .lines()
            .any(|l| l.starts_with("configuration") && (l.contains('+') || l.contains('-'))),
        "{summary}"
    );

    // The plan as the API sends it.
    let plan = js(&c, "return window.swivelPlan;").await;
    let wps = plan["waypoints"].as_array().expect("swivelPlan.waypoints");
    assert_eq!(wps.len(), 100);
    assert_eq!(plan["joint_names"][0], "joint_1");
    assert!(plan["summary"]["path_length"].as_f64().unwrap() > 0.39);
    assert!(wps[0].get("type").is_none() && wps[0].get("id").is_none());
    assert_eq!(wps[0]["velocities"].as_array().unwrap().len(), 7);

    // ... member for member the REST answer to the same request.
    let identity = json!([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    let (status, rest) = common::post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": identity},
                "goal": {"position": [-0.2, -0.6, 0.3], "rotation": identity},
                "waypoints": 100, "time_scaling": "trapezoidal", "duration_policy": "stretch",
                "arm_angle": {"strategy": "continuous"}, "robot": {"model": "lwa"},
                "include": ["feasible_intervals"]}),
    )
    .await;
    assert_eq!(status, 200);
    assert_eq!(
        difference(&plan, &rest, ""),
        None,
        "window.swivelPlan is not the API's plan"
    );

    // The 3D view: the arm's five points where /v1/fk puts them, the paths, the circle.
    let arm3d = series(&c, "arm-3d").await;
    assert_eq!(points(&arm3d, "arm"), Some(5), "{arm3d:?}");
    assert_eq!(points(&arm3d, "elbow-path"), Some(100), "{arm3d:?}");
    assert_eq!(points(&arm3d, "tool-path"), Some(100), "{arm3d:?}");
    assert!(points(&arm3d, "redundancy-circle").unwrap_or(0) >= 36);
    assert_eq!(points(&arm3d, "start"), Some(1));
    assert_eq!(points(&arm3d, "goal"), Some(1));
    let arm_coords = async |c: &Client| -> Vec<Vec<f64>> {
        let v = js(
            c,
            "return JSON.parse(document.querySelector('[data-testid=\"arm-3d\"] [data-series=\"arm\"]').getAttribute('data-coords'));",
        )
        .await;
        serde_json::from_value(v).unwrap()
    };
    let fk_points = async |joints: &Value, robot: Value| -> Vec<Vec<f64>> {
        let (status, fk) =
            common::post(&base, "/v1/fk", &json!({"joints": joints, "robot": robot})).await;
        assert_eq!(status, 200, "{fk}");
        let p = &fk["points"];
        ["shoulder", "elbow", "wrist", "flange"]
            .iter()
            .map(|k| serde_json::from_value(p[k].clone()).unwrap())
            .collect()
    };
    let close = |a: &[Vec<f64>], b: &[Vec<f64>]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(p, q)| p.iter().zip(q).all(|(x, y)| (x - y).abs() < 1e-5))
    };
    let drawn = arm_coords(&c).await;
    assert_eq!(drawn[0], vec![0.0, 0.0, 0.0], "the base");
    let fk = fk_points(&wps[0]["joints"], json!({"model": "lwa"})).await;
    assert!(close(&drawn[1..], &fk), "3D arm {drawn:?}, FK {fk:?}");

    // The slider moves the arm: at waypoint 60 the 3D arm is FK of waypoint 60's joints.
    js(
        &c,
        "const s = document.getElementById('slider'); s.value = 60; s.dispatchEvent(new Event('input'));",
    )
    .await;
    let drawn = arm_coords(&c).await;
    let fk = fk_points(&wps[60]["joints"], json!({"model": "lwa"})).await;
    assert!(close(&drawn[1..], &fk), "3D arm at 60 {drawn:?}, FK {fk:?}");
    let cursor_moved = js(
        &c,
        "return [...document.querySelectorAll('[data-testid=\"velocity-plot\"] line.cursor')].every(l => l.getAttribute('visibility') === 'visible');",
    )
    .await;
    assert_eq!(cursor_moved, json!(true));

    // Orbit by dragging: the view and the projected points change; reset brings them back.
    let view = async |c: &Client| {
        js(
            c,
            "const svg = document.querySelector('[data-testid=\"arm-3d\"] svg'); \
             return [svg.getAttribute('data-view'), svg.querySelector('[data-series=\"arm\"]').getAttribute('d')];",
        )
        .await
    };
    let before = view(&c).await;
    let svg = c
        .find(Locator::Css("[data-testid=\"arm-3d\"] svg"))
        .await
        .unwrap();
    use fantoccini::actions::{InputSource, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};
    let drag = MouseActions::new("mouse".into())
        .then(PointerAction::MoveToElement {
            element: svg.clone(),
            duration: None,
            x: 0.0,
            y: 0.0,
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::MoveBy {
            duration: Some(Duration::from_millis(200)),
            x: 80.0,
            y: 30.0,
        })
        .then(PointerAction::Up {
            button: MOUSE_BUTTON_LEFT,
        });
    c.perform_actions(drag).await.unwrap();
    let after = view(&c).await;
    assert_ne!(before[0], after[0], "the view did not rotate");
    assert_ne!(before[1], after[1], "the projected arm did not move");
    js(
        &c,
        "document.querySelector('[data-testid=\"arm-3d\"] svg').dispatchEvent(new WheelEvent('wheel', {deltaY: -300, cancelable: true}));",
    )
    .await;
    let zoomed = view(&c).await;
    assert!(
        zoomed[0].as_str().unwrap().contains("zoom=1.57"),
        "{zoomed}"
    );
    click(&c, "arm-3d-reset").await;
    assert_eq!(view(&c).await, before);

    // Play runs the slider to the end, the 3D arm with it.
    click(&c, "play").await;
    wait_until(
        &c,
        "return document.getElementById('slider').value === '99' && document.getElementById('play').textContent === '▶';",
        "play to reach the end",
    )
    .await;
    let drawn = arm_coords(&c).await;
    let fk = fk_points(&wps[99]["joints"], json!({"model": "lwa"})).await;
    assert!(close(&drawn[1..], &fk), "3D arm at the end {drawn:?}");

    // No legend runs into another or into a title.
    for id in [
        "joint-plot",
        "velocity-plot",
        "band-plot",
        "path-plot",
        "arm-3d",
    ] {
        assert_eq!(overlapping_labels(&c, id).await, json!([]), "{id}");
    }
    screenshot(&c, "desktop").await;
    for id in [
        "arm-3d",
        "joint-plot",
        "velocity-plot",
        "acceleration-plot",
        "path-plot",
        "band-plot",
    ] {
        element_shot(&c, id, &format!("desktop-{id}")).await;
    }
    full_page(&c, 1280, "desktop-plan").await;
    c.set_window_size(1280, 800).await.unwrap();

    // Exports: the plan as JSON, CSV and JointTrajectory, the plots as SVG.
    click(&c, "export-json").await;
    let exported: Value = serde_json::from_str(&downloaded(&downloads, "swivel-plan.json").await)
        .expect("the JSON export parses");
    assert_eq!(
        difference(&exported, &plan, ""),
        None,
        "the JSON export is window.swivelPlan"
    );
    click(&c, "export-csv").await;
    let csv = downloaded(&downloads, "swivel-plan.csv").await;
    let lines: Vec<_> = csv.lines().collect();
    assert!(lines[0].starts_with("t,s,q1,"), "{}", lines[0]);
    assert_eq!(lines.len(), 101, "a header and 100 waypoints");
    let columns = lines[0].split(',').count();
    for l in &lines[1..] {
        let values: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(values.len(), columns);
    }
    let q1: f64 = lines[1].split(',').nth(2).unwrap().parse().unwrap();
    assert!((q1 - wps[0]["joints"][0].as_f64().unwrap()).abs() < 1e-12);
    click(&c, "export-joint-trajectory").await;
    let jt: Value =
        serde_json::from_str(&downloaded(&downloads, "swivel-joint-trajectory.json").await)
            .expect("the JointTrajectory export parses");
    assert_eq!(jt["joint_names"], plan["joint_names"]);
    assert_eq!(jt["points"].as_array().unwrap().len(), 100);
    assert_eq!(jt["points"][0]["positions"], wps[0]["joints"]);
    click(&c, "export-svg").await;
    let svg = downloaded(&downloads, "swivel-plots.svg").await;
    assert!(svg.starts_with("<?xml") && svg.contains("data-series=\"q1\""));

    // The same line with both orientations given as quaternions.
    c.execute(
        "for (const p of ['start', 'goal']) { const s = document.getElementById(p + '-orientation'); \
         s.value = 'quaternion'; s.dispatchEvent(new Event('change')); }",
        vec![],
    )
    .await
    .unwrap();
    plan_and_wait(&c, "the quaternion plan").await;
    assert_eq!(points(&series(&c, "joint-plot").await, "q1"), Some(100));
    click(&c, "preset-x-line").await;

    // The iiwa 7: its joint names, and its speed limits drawn and kept.
    js(
        &c,
        "const s = document.querySelector('[data-testid=\"robot-select\"]'); s.value = 'iiwa7'; s.dispatchEvent(new Event('change'));",
    )
    .await;
    plan_and_wait(&c, "the iiwa 7 plan").await;
    let iiwa = js(&c, "return window.swivelPlan;").await;
    assert_eq!(iiwa["joint_names"][0], "A1");
    let velocities = series(&c, "velocity-plot").await;
    for j in 1..=7 {
        assert_eq!(points(&velocities, &format!("q{j}")), Some(100));
        assert_eq!(points(&velocities, &format!("q{j}-upper-limit")), Some(2));
    }
    let (_, robots) = {
        let r = reqwest::get(format!("{base}/v1/robots/iiwa7"))
            .await
            .unwrap();
        (r.status(), r.json::<Value>().await.unwrap())
    };
    let speed = robots["joint_velocity_limits"].as_array().unwrap();
    for w in iiwa["waypoints"].as_array().unwrap() {
        for (v, limit) in w["velocities"].as_array().unwrap().iter().zip(speed) {
            assert!(v.as_f64().unwrap().abs() <= limit.as_f64().unwrap() + 1e-9);
        }
    }
    let drawn = arm_coords(&c).await;
    let fk = fk_points(&iiwa["waypoints"][0]["joints"], json!({"model": "iiwa7"})).await;
    assert!(close(&drawn[1..], &fk), "iiwa 3D arm {drawn:?}, FK {fk:?}");
    element_shot(&c, "velocity-plot", "desktop-iiwa7-velocity-plot").await;
    element_shot(&c, "arm-3d", "desktop-iiwa7-arm-3d").await;
    full_page(&c, 1280, "desktop-iiwa7").await;
    c.set_window_size(1280, 800).await.unwrap();

    // A tool 5 cm out and 5 cm beyond the flange, pitched by 20 deg: the 3D arm still ends at FK's flange.
    js(
        &c,
        "const s = document.querySelector('[data-testid=\"robot-select\"]'); s.value = 'lwa'; s.dispatchEvent(new Event('change')); \
         document.getElementById('tool-x').value = '0.05'; document.getElementById('tool-z').value = '0.05'; document.getElementById('tool-pitch').value = '20';",
    )
    .await;
    plan_and_wait(&c, "the plan with a tool").await;
    let tooled = js(&c, "return window.swivelPlan;").await;
    let drawn = arm_coords(&c).await;
    let tool = json!({"model": "lwa", "tool": {"position": [0.05, 0, 0.05], "rotation": [
        [20f64.to_radians().cos(), 0, 20f64.to_radians().sin()], [0, 1, 0],
        [-(20f64.to_radians().sin()), 0, 20f64.to_radians().cos()]]}});
    let fk = fk_points(&tooled["waypoints"][0]["joints"], tool).await;
    assert!(
        close(&drawn[1..], &fk),
        "3D arm with a tool {drawn:?}, FK {fk:?}"
    );
    js(
        &c,
        "document.getElementById('tool-x').value = '0'; document.getElementById('tool-z').value = '0'; document.getElementById('tool-pitch').value = '0';",
    )
    .await;

    // A URDF imported through POST /v1/robots/urdf, with its gripper as the tool: the plan runs
    // on the description the server answered, and the 3D arm ends at FK's flange.
    let urdf = include_str!("data/iiwa7_gripper.urdf");
    import_urdf(&c, urdf).await;
    js(
        &c,
        "for (const p of ['start', 'goal']) { document.getElementById(p + '-roll').value = '180'; \
           document.getElementById(p + '-position-x').value = '0.5'; document.getElementById(p + '-position-z').value = '0.4'; } \
         document.getElementById('start-position-y').value = '-0.2'; document.getElementById('goal-position-y').value = '0.2';",
    )
    .await;
    plan_and_wait(&c, "the plan of the imported URDF").await;
    let description = urdf_description(&base, urdf).await;
    assert!(description["tool"].is_object(), "{description}");
    let gripper = js(&c, "return window.swivelPlan;").await;
    assert_eq!(gripper["joint_names"][3], "A4");
    let drawn = arm_coords(&c).await;
    let fk = fk_points(&gripper["waypoints"][0]["joints"], description).await;
    assert!(close(&drawn[1..], &fk), "URDF 3D arm {drawn:?}, FK {fk:?}");
    js(
        &c,
        "const s = document.querySelector('[data-testid=\"robot-select\"]'); s.value = 'lwa'; s.dispatchEvent(new Event('change'));",
    )
    .await;
    click(&c, "preset-x-line").await;

    // Start from joints (degrees): the first waypoint is exactly them.
    let start_deg: [f64; 7] = [-20.0, 30.0, 10.0, 60.0, 20.0, 45.0, 15.0];
    click(&c, "start-from-joints").await;
    for (j, v) in start_deg.iter().enumerate() {
        let field = by_test_id(&c, &format!("start-joint-{}", j + 1)).await;
        field.clear().await.unwrap();
        field.send_keys(&v.to_string()).await.unwrap();
    }
    plan_and_wait(&c, "the plan from start joints").await;
    let from_joints = js(&c, "return window.swivelPlan.waypoints[0].joints;").await;
    for (j, v) in start_deg.iter().enumerate() {
        let q = from_joints[j].as_f64().unwrap();
        assert!((q - v.to_radians()).abs() < 1e-12, "q{}: {q}", j + 1);
    }
    // The unit toggle converts the fields; radians are taken as radians.
    js(
        &c,
        "const u = document.getElementById('start-joint-unit'); u.value = 'rad'; u.dispatchEvent(new Event('change'));",
    )
    .await;
    let q2 = js(
        &c,
        "return +document.getElementById('start-joint-2').value;",
    )
    .await;
    assert!(
        (q2.as_f64().unwrap() - 30f64.to_radians()).abs() < 1e-6,
        "{q2}"
    );
    plan_and_wait(&c, "the plan from start joints in rad").await;
    let q2 = js(&c, "return window.swivelPlan.waypoints[0].joints[1];").await;
    assert!(
        (q2.as_f64().unwrap() - 30f64.to_radians()).abs() < 1e-6,
        "{q2}"
    );
    js(
        &c,
        "const u = document.getElementById('start-joint-unit'); u.value = 'deg'; u.dispatchEvent(new Event('change'));",
    )
    .await;
    click(&c, "start-from-joints").await;

    // An iiwa 7 on a wall (a URDF whose base is 1 m up and turned): from start joints to a pose,
    // the 3D arm starts at the base and is FK's, in the world.
    let urdf = include_str!("data/iiwa7_wall.urdf");
    import_urdf(&c, urdf).await;
    let wall = urdf_description(&base, urdf).await;
    let degrees = |d: [f64; 7]| json!(d.map(f64::to_radians));
    let (_, goal) = common::post(
        &base,
        "/v1/fk",
        &json!({"joints": degrees([15.0, 35.0, 0.0, 55.0, 0.0, 45.0, 0.0]), "robot": wall}),
    )
    .await;
    c.execute(
        "const [p, q] = arguments; const o = document.getElementById('goal-orientation'); o.value = 'quaternion'; \
         o.dispatchEvent(new Event('change')); ['x', 'y', 'z'].forEach((a, i) => { document.getElementById('goal-position-' + a).value = p[i]; }); \
         for (const k of ['w', 'x', 'y', 'z']) document.getElementById(k === 'w' ? 'goal-qw' : 'goal-q' + k).value = q[k]; \
         const box = document.getElementById('start-from-joints'); box.checked = true; box.dispatchEvent(new Event('change')); \
         [10, 30, 20, 60, 10, 45, 5].forEach((v, j) => { document.getElementById('start-joint-' + (j + 1)).value = v; });",
        vec![goal["pose"]["position"].clone(), goal["pose"]["quaternion"].clone()],
    )
    .await
    .unwrap();
    plan_and_wait(&c, "the plan on the wall").await;
    let on_wall = js(&c, "return window.swivelPlan;").await;
    let drawn = arm_coords(&c).await;
    let origin: Vec<f64> = serde_json::from_value(wall["base"]["position"].clone()).unwrap();
    assert!(close(&drawn[..1], &[origin]), "the base {drawn:?}");
    let fk = fk_points(&on_wall["waypoints"][0]["joints"], wall.clone()).await;
    assert!(
        close(&drawn[1..], &fk),
        "3D arm on the wall {drawn:?}, FK {fk:?}"
    );
    element_shot(&c, "arm-3d", "desktop-wall-arm-3d").await;
    c.execute(
        "const box = document.getElementById('start-from-joints'); box.checked = false; box.dispatchEvent(new Event('change')); \
         const s = document.querySelector('[data-testid=\"robot-select\"]'); s.value = 'lwa'; s.dispatchEvent(new Event('change'));",
        vec![],
    )
    .await
    .unwrap();
    click(&c, "preset-x-line").await;

    // An unreachable goal shows the planner's message where the person is looking, and nothing of
    // the last plan stays: the plots are empty and say so, the slider and header say "no plan".
    let x = by_test_id(&c, "goal-position-x").await;
    x.clear().await.unwrap();
    x.send_keys("1.5").await.unwrap();
    click(&c, "plan").await;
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
    for plot in [
        "joint-plot",
        "velocity-plot",
        "acceleration-plot",
        "band-plot",
        "path-plot",
        "arm-3d",
    ] {
        assert_eq!(series(&c, plot).await, vec![], "{plot} still shows a plan");
        let says = js(
            &c,
            &format!(
                "return [...document.querySelectorAll('[data-testid=\"{plot}\"] svg')].map(s => s.getAttribute('data-empty'));"
            ),
        )
        .await;
        for s in says.as_array().unwrap() {
            assert!(
                s.as_str()
                    .unwrap_or("")
                    .starts_with("No plan: out of reach"),
                "{plot}: {says}"
            );
        }
    }
    let stale = js(
        &c,
        "return [document.getElementById('slider').disabled, document.getElementById('slider').value, \
         document.getElementById('time-readout').textContent, document.getElementById('status').textContent, \
         window.swivelPlan, document.querySelector('[data-testid=\"export-json\"]').disabled];",
    )
    .await;
    assert_eq!(
        stale,
        json!([true, "0", "no plan", "no plan (out_of_reach)", null, true])
    );
    let titles = js(
        &c,
        "return [...document.querySelectorAll('[data-testid=\"velocity-plot\"] svg text[font-weight=\"600\"]')].map(t => t.textContent);",
    )
    .await;
    assert_eq!(
        titles,
        json!(["q1", "q2", "q3", "q4", "q5", "q6", "q7"]),
        "titles of an older plan"
    );
    screenshot(&c, "unreachable").await;
    element_shot(&c, "velocity-plot", "desktop-unreachable-velocity-plot").await;

    // Self-motion of the start pose: seven curves and the feasible band, a wrapping joint drawn
    // with a gap, and the header's status that of this tab.
    click(&c, "preset-x-line").await;
    click(&c, "self-motion-tab").await;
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
    // [joint, pieces, largest drawn step in y / plot height] of each curve.
    let steps = js(
        &c,
        "return [...document.querySelectorAll('[data-testid=\"self-motion-plot\"] path[data-series^=\"q\"]')] \
           .filter(p => /^q[1-7]$/.test(p.getAttribute('data-series'))).map(p => { \
             const h = +p.ownerSVGElement.querySelector('rect.frame').getAttribute('height'); \
             const cmds = p.getAttribute('d').match(/[ML][^ML]+/g); let worst = 0, last = null; \
             for (const c of cmds) { const [x, y] = c.slice(1).split(',').map(Number); \
               if (c[0] === 'L') worst = Math.max(worst, Math.abs(y - last)); last = y; } \
             return [p.getAttribute('data-series'), cmds.filter(c => c[0] === 'M').length, worst / h]; });",
    )
    .await;
    for s in steps.as_array().unwrap() {
        assert!(s[2].as_f64().unwrap() < 0.5, "a jump across the plot: {s}");
    }
    // q5 wraps through +-180 deg at psi = 0 on this pose (+++): drawn in two pieces.
    assert!(steps[4][1].as_u64().unwrap() >= 2, "{steps}");
    let status = js(&c, "return document.getElementById('status').textContent;").await;
    assert!(
        status
            .as_str()
            .unwrap()
            .starts_with("self-motion of the start pose"),
        "{status}"
    );
    assert_eq!(overlapping_labels(&c, "self-motion-plot").await, json!([]));
    screenshot(&c, "self-motion").await;
    element_shot(&c, "self-motion-plot", "desktop-self-motion-plot").await;
    full_page(&c, 1280, "desktop-self-motion").await;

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
    assert_eq!(overlapping_labels(&c, "self-motion-plot").await, json!([]));
    // Back to the plan tab: its own status; a plan at phone width.
    c.find(Locator::Id("plan-tab"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let status = js(&c, "return document.getElementById('status').textContent;").await;
    assert_eq!(status, json!("no plan (out_of_reach)"));
    plan_and_wait(&c, "the plan at phone width").await;
    for id in [
        "joint-plot",
        "velocity-plot",
        "band-plot",
        "path-plot",
        "arm-3d",
    ] {
        assert_eq!(
            overlapping_labels(&c, id).await,
            json!([]),
            "{id} at phone width"
        );
    }
    let fits = js(
        &c,
        "return document.documentElement.scrollWidth <= window.innerWidth + 1;",
    )
    .await;
    assert_eq!(
        fits,
        json!(true),
        "the plan scrolls sideways at phone width"
    );
    for (id, name) in [
        ("arm-3d", "phone-arm-3d"),
        ("summary", "phone-summary"),
        ("joint-plot", "phone-joint-plot"),
        ("path-plot", "phone-path-plot"),
    ] {
        scrolled_shot(&c, id, name).await;
    }
    c.execute("window.scrollTo(0, 0);", vec![]).await.unwrap();
    screenshot(&c, "phone-top").await;

    // A connection lost while planning: no plan, and on its own a new connection that keeps the
    // inputs. (The socket is made to close by the page's own next send.)
    js(
        &c,
        "document.getElementById('goal-position-x').value = '-0.15'; \
         window.realSend = WebSocket.prototype.send; WebSocket.prototype.send = function () { this.close(); };",
    )
    .await;
    click(&c, "plan").await;
    wait_until(
        &c,
        "return document.getElementById('status').textContent === 'no plan (connection lost)';",
        "the lost connection",
    )
    .await;
    js(&c, "WebSocket.prototype.send = window.realSend;").await;
    wait_until(
        &c,
        "return document.getElementById('connection').dataset.state === 'connected' && document.querySelector('[data-testid=error]').hidden;",
        "the reconnection",
    )
    .await;
    let kept = js(
        &c,
        "return document.getElementById('goal-position-x').value;",
    )
    .await;
    assert_eq!(kept, json!("-0.15"));
    plan_and_wait(&c, "a plan after the reconnection").await;
    let last = js(
        &c,
        "return window.swivelPlan.waypoints.at(-1).pose.position[0];",
    )
    .await;
    assert!((last.as_f64().unwrap() + 0.15).abs() < 1e-9, "{last}");

    // Nothing came from another host, and the page met no error.
    let foreign = js(
        &c,
        "return performance.getEntriesByType('resource').map(e => e.name).filter(n => !n.startsWith(location.origin + '/'));",
    )
    .await;
    assert_eq!(foreign, json!([]), "loaded from another host");
    let errors = c
        .execute("return window.swivelErrors;", vec![])
        .await
        .unwrap();
    assert_eq!(errors, json!([]), "the page met errors");
    c.close().await.unwrap();
}

/// Type into the field with this test id (its old text cleared first).
async fn type_into(c: &Client, id: &str, text: &str) {
    let e = by_test_id(c, id).await;
    c.execute(
        "arguments[0].scrollIntoView({block: 'center'});",
        vec![serde_json::to_value(&e).unwrap()],
    )
    .await
    .unwrap();
    e.clear().await.unwrap();
    e.send_keys(text).await.unwrap();
}

/// Choose this option of the `<select>` with this test id.
async fn choose(c: &Client, id: &str, value: &str) {
    let e = by_test_id(c, id).await;
    c.execute(
        "arguments[0].scrollIntoView({block: 'center'});",
        vec![serde_json::to_value(&e).unwrap()],
    )
    .await
    .unwrap();
    e.select_by_value(value).await.unwrap();
}

/// The pick and place the sequence test builds: where each segment goes.
const PICK_AND_PLACE: [(&str, [f64; 3]); 5] = [
    ("ptp", [0.5, 0.1, 0.4]),
    ("lin", [0.5, 0.1, 0.3]),
    ("lin", [0.5, 0.1, 0.4]),
    ("ptp", [0.3, -0.4, 0.4]),
    ("lin", [0.3, -0.4, 0.3]),
];

/// The request the sequence test's inputs stand for, written out independently of the page:
/// the start pose with the tool pointing down (a half turn about x), every goal with the start's
/// orientation, limits of 90 deg/s and 180 deg/s^2 for every joint.
fn pick_and_place_request(segments: &[(&str, [f64; 3])]) -> Value {
    let down = json!({"w": 0, "x": 1, "y": 0, "z": 0});
    let per_degree = 180.0 / std::f64::consts::PI;
    let (velocity, acceleration) = ([90.0 / per_degree; 7], [180.0 / per_degree; 7]);
    json!({
        "robot": {"model": "lwa"},
        "start": {"position": [0.4, -0.3, 0.4], "quaternion": down},
        "segments": segments.iter().map(|(kind, p)| json!({"type": kind, "goal": {"position": p, "quaternion": down}})).collect::<Vec<_>>(),
        "limits": {"joint_velocity": velocity, "joint_acceleration": acceleration},
        "sample_time": 0.004,
    })
}

/// x of each segment-boundary line in each plot under this test id, as a fraction of the plot's
/// frame (0 at its left edge, 1 at its right).
async fn boundaries(c: &Client, id: &str) -> Vec<Vec<f64>> {
    let v = js(
        c,
        &format!(
            "return [...document.querySelectorAll('[data-testid=\"{id}\"] svg')].map(svg => {{ \
               const f = svg.querySelector('rect.frame'); const b = svg.querySelector('[data-series=\"segment-boundaries\"]'); \
               if (!b) return []; \
               return b.getAttribute('d').match(/M[^MV]+/g).map(m => (parseFloat(m.slice(1)) - +f.getAttribute('x')) / +f.getAttribute('width')); }});"
        ),
    )
    .await;
    serde_json::from_value(v).unwrap()
}

/// Plan the sequence on the page (six segments: the pick and place, segment 1 blended into 2 at
/// 0.02 m, and a CIRC about (0.35, -0.35, 0.3) from the last goal to (0.3, -0.3, 0.3)) and check
/// it: the endpoint's plan of the request sent; segment 5 a CIRC whose TCP keeps the circle's
/// radius about its center; a line at each of the six segments' starts and the blend shaded on
/// every time plot; the blend (its radius and start) in the segment table. The request sent.
async fn plan_circ(c: &Client, base: &str, name: &str) -> Value {
    js(c, "window.sentBodies = [];").await;
    click(c, "sequence-plan").await;
    wait_until(
        c,
        "return window.sentBodies.some(([u]) => u === '/v1/trajectories/sequence') \
           && !document.querySelector('[data-testid=\"sequence-plan\"]').disabled \
           && document.getElementById('status').textContent.startsWith('planned');",
        "the CIRC's plan",
    )
    .await;
    let sent = js(
        c,
        "return JSON.parse(window.sentBodies.find(([u]) => u === '/v1/trajectories/sequence')[1]);",
    )
    .await;
    let plan = js(c, "return window.swivelPlan;").await;
    let (status, rest) = common::post(base, "/v1/trajectories/sequence", &sent).await;
    assert_eq!(status, 200, "{rest}");
    assert_eq!(
        difference(&plan, &rest, ""),
        None,
        "{name}: not the API's plan"
    );
    let segs = plan["segments"].as_array().unwrap();
    let kinds: Vec<_> = segs.iter().map(|s| s["type"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["ptp", "lin", "lin", "ptp", "lin", "circ"], "{name}");

    // Segment 5's TCP on the circle: every waypoint at the start's distance from the center
    // (the start: segment 4's goal, as typed), in the circle's plane.
    let center = [0.35, -0.35, 0.3];
    let radius = (0.05f64 * 0.05 * 2.0).sqrt();
    let wps = plan["waypoints"].as_array().unwrap();
    let (first, last) = (
        segs[5]["first_waypoint"].as_u64().unwrap() as usize,
        segs[5]["last_waypoint"].as_u64().unwrap() as usize,
    );
    assert!(last > first + 20, "{name}: {first}..{last}");
    let mut worst: f64 = 0.0;
    for w in &wps[first..=last] {
        let p: Vec<f64> = serde_json::from_value(w["pose"]["position"].clone()).unwrap();
        let r = ((p[0] - center[0]).powi(2) + (p[1] - center[1]).powi(2)).sqrt();
        worst = worst.max((r - radius).abs()).max((p[2] - center[2]).abs());
    }
    assert!(
        worst < 1e-6,
        "{name}: the arc strays {worst:e} m from the circle"
    );
    let end: Vec<f64> = serde_json::from_value(wps[last]["pose"]["position"].clone()).unwrap();
    assert!(
        (end[0] - 0.3).abs() < 1e-6 && (end[1] + 0.3).abs() < 1e-6,
        "{name}: ends at {end:?}"
    );

    // Segment 1's blend: a radius and a start inside the segment, the rest stop.
    let blend_start = segs[1]["blend_start_time"].as_f64().unwrap();
    assert_eq!(segs[1]["blend"], json!(0.02), "{name}");
    assert!(
        segs[1]["start_time"].as_f64().unwrap() < blend_start
            && blend_start < segs[1]["end_time"].as_f64().unwrap(),
        "{name}: {}",
        segs[1]
    );
    let table = js(
        c,
        "return [...document.querySelectorAll('[data-testid=\"segment-summary\"] tbody tr')].map(r => r.cells[5].textContent);",
    )
    .await;
    let mut expected = vec!["stop".to_string(); 6];
    expected[1] = format!("0.02 m, from {blend_start:.3} s");
    assert_eq!(table, json!(expected), "{name}");

    // Every time plot: six boundaries at the segments' starts, the blend shaded from its start
    // to where it joins segment 2.
    let duration = plan["duration"].as_f64().unwrap();
    let starts: Vec<f64> = segs
        .iter()
        .map(|s| s["start_time"].as_f64().unwrap() / duration)
        .collect();
    let span = [
        blend_start / duration,
        segs[1]["end_time"].as_f64().unwrap() / duration,
    ];
    for plot in [
        "joint-plot",
        "velocity-plot",
        "acceleration-plot",
        "band-plot",
    ] {
        let all = boundaries(c, plot).await;
        assert_eq!(all.len(), if plot == "band-plot" { 1 } else { 7 }, "{plot}");
        for xs in all {
            assert_eq!(xs.len(), 6, "{name}, {plot}: {xs:?}");
            for (x, s) in xs.iter().zip(&starts) {
                assert!(
                    (x - s).abs() < 0.004,
                    "{plot}: a boundary at {x}, the start at {s}"
                );
            }
        }
        let spans: Vec<Vec<f64>> = serde_json::from_value(
            js(
                c,
                &format!(
                    "return [...document.querySelectorAll('[data-testid=\"{plot}\"] svg')].map(svg => {{ \
                       const f = svg.querySelector('rect.frame'); const b = svg.querySelector('[data-series=\"segment-blends\"]'); \
                       if (!b) return []; const m = /^M([-\\d.]+),[-\\d.]+H([-\\d.]+)V/.exec(b.getAttribute('d')); \
                       return [+b.getAttribute('data-points'), ...[m[1], m[2]].map(x => (parseFloat(x) - +f.getAttribute('x')) / +f.getAttribute('width'))]; }});"
                ),
            )
            .await,
        )
        .unwrap();
        for s in spans {
            assert_eq!(s.len(), 3, "{plot}: no blend shaded");
            assert_eq!(s[0], 1.0, "{plot}: {s:?}");
            assert!(
                (s[1] - span[0]).abs() < 0.004 && (s[2] - span[1]).abs() < 0.004,
                "{plot}: the blend shaded over {s:?}, it runs over {span:?}"
            );
        }
    }
    // The goals on the way in the 3D view where they were asked for: segment 1's too, the corner
    // its blend cuts (the TCP leaves the line before it), not where the blend joins segment 2.
    let vias = js(
        c,
        "const g = document.querySelector('[data-testid=\"arm-3d\"] [data-series=\"segment-goals\"]'); \
         return [[...g.querySelectorAll('text')].map(t => t.textContent), JSON.parse(g.getAttribute('data-coords'))];",
    )
    .await;
    assert_eq!(vias[0], json!(["0, 2", "1", "3", "4"]), "{name}");
    let goals = [
        [0.5, 0.1, 0.4],
        [0.5, 0.1, 0.3],
        [0.3, -0.4, 0.4],
        [0.3, -0.4, 0.3],
    ];
    let drawn: Vec<[f64; 3]> = serde_json::from_value(vias[1].clone()).unwrap();
    assert_eq!(drawn.len(), goals.len(), "{name}: {drawn:?}");
    for (d, g) in drawn.iter().zip(&goals) {
        assert!(
            (0..3).all(|k| (d[k] - g[k]).abs() < 1e-6),
            "{name}: a goal drawn at {d:?}, asked at {g:?}"
        );
    }

    // The read-out at a waypoint inside the blend says it blends into segment 2.
    let k = segs[1]["last_waypoint"].as_u64().unwrap() - 3;
    c.execute(
        "const s = document.getElementById('slider'); s.value = arguments[0]; s.dispatchEvent(new Event('input'));",
        vec![json!(k)],
    )
    .await
    .unwrap();
    let readout = js(
        c,
        "return document.getElementById('time-readout').textContent;",
    )
    .await;
    assert!(
        readout
            .as_str()
            .unwrap()
            .contains("segment 1 (LIN, blending into 2)"),
        "{readout}"
    );
    screenshot(c, &format!("circ-{name}")).await;
    element_shot(c, "segment-summary", &format!("circ-{name}-table")).await;
    element_shot(c, "joint-plot", &format!("circ-{name}-joints")).await;
    element_shot(c, "band-plot", &format!("circ-{name}-band")).await;
    element_shot(c, "path-plot", &format!("circ-{name}-paths")).await;
    element_shot(c, "arm-3d", &format!("circ-{name}-3d")).await;
    sent
}

/// Plan the sequence on the page, which the endpoint refuses with this code in this segment:
/// the error box names it, its row alone is marked, the status says so.
async fn sequence_refused(c: &Client, segment: usize, code: &str, named: &str, fields: &[&str]) {
    js(c, "window.sentBodies = [];").await;
    click(c, "sequence-plan").await;
    wait_until(
        c,
        "return window.sentBodies.some(([u]) => u === '/v1/trajectories/sequence') \
           && !document.querySelector('[data-testid=\"sequence-plan\"]').disabled \
           && document.getElementById('status').textContent.startsWith('no sequence');",
        code,
    )
    .await;
    let error = by_test_id(c, "error").await.text().await.unwrap();
    assert!(error.contains(named), "{error}");
    let state = js(
        c,
        "return [window.swivelPlan, document.getElementById('status').textContent, \
         [...document.querySelectorAll('#segment-list > li')].map(l => l.classList.contains('bad')), \
         [...document.querySelectorAll('#segment-list input.bad')].map(e => e.dataset.testid)];",
    )
    .await;
    let marked: Vec<bool> = (0..6).map(|i| i == segment).collect();
    assert_eq!(
        state,
        json!([
            null,
            format!("no sequence ({code}, segment {segment})"),
            marked,
            fields
        ])
    );
}

#[tokio::test]
#[ignore = "needs chromium and chromedriver; bash .ci/run installs them and runs this test"]
async fn dashboard_edits_plans_and_exports_a_sequence() {
    let base = start_server().await;
    let (driver, c) = browser().await;
    let downloads = driver.2.clone();
    c.goto(&format!("{base}/")).await.unwrap();
    wait_until(
        &c,
        "return document.getElementById('connection').dataset.state === 'connected' && document.querySelector('#robot-facts').textContent !== '';",
        "the WebSocket and the robots",
    )
    .await;
    click(&c, "sequence-tab").await;
    // The tab's own controls: the segment editor and its Plan button instead of the line's.
    let shown = js(
        &c,
        "const on = (id) => document.querySelector(`[data-testid=\"${id}\"]`).offsetParent !== null; \
         return [on('sequence-plan'), on('segment-add'), on('plan'), on('goal-position-x'), on('preset-x-line'), on('start-position-x')];",
    )
    .await;
    assert_eq!(shown, json!([true, true, false, false, false, true]));
    let empty = js(
        &c,
        "return document.querySelector('[data-testid=\"joint-plot\"] svg').getAttribute('data-empty');",
    )
    .await;
    assert!(
        empty.as_str().unwrap_or("").starts_with("No sequence yet"),
        "{empty}"
    );

    // The start and the limits, typed in.
    for (axis, v) in ["x", "y", "z"].iter().zip(["0.4", "-0.3", "0.4"]) {
        type_into(&c, &format!("start-position-{axis}"), v).await;
    }
    js(
        &c,
        "const o = document.getElementById('start-orientation'); o.value = 'quaternion'; o.dispatchEvent(new Event('change'));",
    )
    .await;
    for (id, v) in [
        ("start-qw", "0"),
        ("start-qx", "1"),
        ("start-qy", "0"),
        ("start-qz", "0"),
    ] {
        let e = c.find(Locator::Id(id)).await.unwrap();
        e.clear().await.unwrap();
        e.send_keys(v).await.unwrap();
    }
    type_into(&c, "velocity-limits", "90").await;
    type_into(&c, "acceleration-limits", "180").await;

    // The pick and place built through the editor: the place's PTP typed in last, then moved up
    // above its LIN; one segment too many added and removed.
    let order = [0, 1, 2, 4, 3];
    for (n, &k) in order.iter().enumerate() {
        click(&c, "segment-add").await;
        let (kind, p) = PICK_AND_PLACE[k];
        choose(&c, &format!("segment-type-{n}"), kind).await;
        for (axis, v) in ["x", "y", "z"].iter().zip(p) {
            type_into(&c, &format!("segment-goal-{axis}-{n}"), &v.to_string()).await;
        }
    }
    click(&c, "segment-up-4").await;
    click(&c, "segment-add").await;
    let added = js(
        &c,
        "return [...document.querySelectorAll('[data-testid^=\"segment-type-\"]')].map(s => s.value);",
    )
    .await;
    assert_eq!(added, json!(["ptp", "lin", "lin", "ptp", "lin", "lin"]));
    // A new segment starts at the last goal.
    let at = js(
        &c,
        "return ['x', 'y', 'z'].map(a => +document.querySelector(`[data-testid=\"segment-goal-${a}-5\"]`).value);",
    )
    .await;
    assert_eq!(at, json!([0.3, -0.4, 0.3]));
    click(&c, "segment-remove-5").await;
    let blend_fields = js(
        &c,
        "return [...document.querySelectorAll('[data-testid^=\"segment-blend-\"]')].map(e => e.dataset.testid);",
    )
    .await;
    assert_eq!(
        blend_fields,
        json!(["segment-blend-1", "segment-blend-2", "segment-blend-4"]),
        "a blend radius on the LINs only"
    );

    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return document.getElementById('status').textContent.startsWith('planned');",
        "the sequence plan",
    )
    .await;
    let plan = js(&c, "return window.swivelPlan;").await;
    let (status, rest) = common::post(
        &base,
        "/v1/trajectories/sequence",
        &pick_and_place_request(&PICK_AND_PLACE),
    )
    .await;
    assert_eq!(status, 200, "{rest}");
    assert_eq!(
        difference(&plan, &rest, ""),
        None,
        "window.swivelPlan is not the API's plan of the same sequence"
    );
    let wps = plan["waypoints"].as_array().unwrap();
    let segs = plan["segments"].as_array().unwrap();
    let kinds: Vec<_> = segs.iter().map(|s| s["type"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["ptp", "lin", "lin", "ptp", "lin"]);
    assert!(wps.len() > 100, "{} waypoints", wps.len());

    // Every time plot: each joint's curve with every waypoint, and a line at each segment's start,
    // where the segment's start time is on the plot's time axis.
    let duration = plan["duration"].as_f64().unwrap();
    let starts: Vec<f64> = segs
        .iter()
        .map(|s| s["start_time"].as_f64().unwrap() / duration)
        .collect();
    for plot in [
        "joint-plot",
        "velocity-plot",
        "acceleration-plot",
        "band-plot",
    ] {
        let drawn = series(&c, plot).await;
        let bounds: Vec<_> = drawn
            .iter()
            .filter(|s| s.0 == "segment-boundaries")
            .collect();
        let plots = if plot == "band-plot" { 1 } else { 7 };
        assert_eq!(bounds.len(), plots, "{plot}: {drawn:?}");
        assert!(bounds.iter().all(|s| s.1 == 5), "{plot}: {drawn:?}");
        for xs in boundaries(&c, plot).await {
            assert_eq!(xs.len(), 5, "{plot}");
            for (x, s) in xs.iter().zip(&starts) {
                assert!(
                    (x - s).abs() < 0.004,
                    "{plot}: a boundary at {x}, the start at {s}"
                );
            }
        }
        if plot != "band-plot" {
            for j in 1..=7 {
                assert_eq!(points(&drawn, &format!("q{j}")), Some(wps.len()), "{plot}");
            }
        }
    }
    let arm3d = series(&c, "arm-3d").await;
    assert_eq!(points(&arm3d, "arm"), Some(5), "{arm3d:?}");
    assert_eq!(points(&arm3d, "tool-path"), Some(wps.len()), "{arm3d:?}");
    let paths = series(&c, "path-plot").await;
    assert_eq!(points(&paths, "tool-xz"), Some(wps.len()), "{paths:?}");

    // The slider in the middle of segment 2 (the LIN up): the read-out names it, and the 3D arm is
    // FK of that waypoint's joints.
    let k = (segs[2]["first_waypoint"].as_u64().unwrap()
        + segs[2]["last_waypoint"].as_u64().unwrap())
        / 2;
    c.execute(
        "const s = document.getElementById('slider'); s.value = arguments[0]; s.dispatchEvent(new Event('input'));",
        vec![json!(k)],
    )
    .await
    .unwrap();
    let readout = js(
        &c,
        "return document.getElementById('time-readout').textContent;",
    )
    .await;
    assert!(
        readout.as_str().unwrap().contains("segment 2 (LIN)"),
        "{readout}"
    );
    let drawn: Vec<Vec<f64>> = serde_json::from_value(
        js(
            &c,
            "return JSON.parse(document.querySelector('[data-testid=\"arm-3d\"] [data-series=\"arm\"]').getAttribute('data-coords'));",
        )
        .await,
    )
    .unwrap();
    let (_, fk) = common::post(
        &base,
        "/v1/fk",
        &json!({"joints": wps[k as usize]["joints"], "robot": {"model": "lwa"}}),
    )
    .await;
    for (i, name) in ["shoulder", "elbow", "wrist", "flange"].iter().enumerate() {
        let f: Vec<f64> = serde_json::from_value(fk["points"][name].clone()).unwrap();
        assert!(
            drawn[i + 1]
                .iter()
                .zip(&f)
                .all(|(a, b)| (a - b).abs() < 1e-5),
            "{name}: drawn {:?}, FK {f:?}",
            drawn[i + 1]
        );
    }
    // The summary's table of segments.
    let table = js(
        &c,
        "return [...document.querySelectorAll('[data-testid=\"segment-summary\"] tbody tr')].map(r => [...r.cells].map(c => c.textContent));",
    )
    .await;
    let rows = table.as_array().unwrap();
    assert_eq!(rows.len(), 5, "{table}");
    for (i, (row, s)) in rows.iter().zip(segs).enumerate() {
        assert_eq!(row[0], json!(i.to_string()));
        assert_eq!(row[1], json!(s["type"].as_str().unwrap().to_uppercase()));
        let end: f64 = row[3].as_str().unwrap().parse().unwrap();
        assert!(
            (end - s["end_time"].as_f64().unwrap()).abs() < 5e-4,
            "{row}"
        );
    }
    // The goals on the way, in 3D and on the path plots: segment 2 comes back to segment 0's.
    let vias = js(
        &c,
        "return [...document.querySelectorAll('[data-testid=\"arm-3d\"] [data-series=\"segment-goals\"] text')].map(t => t.textContent);",
    )
    .await;
    assert_eq!(vias, json!(["0, 2", "1", "3"]));
    assert_eq!(points(&arm3d, "segment-goals"), Some(3), "{arm3d:?}");
    assert_eq!(points(&paths, "segment-goals-xz"), Some(3), "{paths:?}");
    for id in [
        "joint-plot",
        "velocity-plot",
        "band-plot",
        "path-plot",
        "arm-3d",
    ] {
        assert_eq!(overlapping_labels(&c, id).await, json!([]), "{id}");
    }
    screenshot(&c, "seq-desktop").await;
    for id in [
        "segment-list",
        "joint-plot",
        "velocity-plot",
        "acceleration-plot",
        "band-plot",
        "summary",
        "arm-3d",
        "path-plot",
    ] {
        element_shot(&c, id, &format!("seq-desktop-{id}")).await;
    }
    full_page(&c, 1280, "seq-desktop-full").await;
    c.set_window_size(1280, 800).await.unwrap();

    // The exports: the JSON is the plan; CSV and JointTrajectory are the endpoint's, of the same
    // waypoints.
    click(&c, "export-json").await;
    let exported: Value =
        serde_json::from_str(&downloaded(&downloads, "swivel-sequence.json").await).unwrap();
    assert_eq!(difference(&exported, &plan, ""), None, "the JSON export");
    click(&c, "export-csv").await;
    let csv = downloaded(&downloads, "swivel-sequence.csv").await;
    let lines: Vec<_> = csv.lines().collect();
    assert!(
        lines[0].starts_with("t,s,q1,") && lines[0].ends_with(",segment"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.len(), wps.len() + 1, "a header and every waypoint");
    for (l, w) in lines[1..].iter().zip(wps) {
        let values: Vec<&str> = l.split(',').collect();
        assert_eq!(
            values.last().unwrap().parse::<u64>().unwrap(),
            w["segment"].as_u64().unwrap()
        );
        let t: f64 = values[0].parse().unwrap();
        assert_eq!(t, w["t"].as_f64().unwrap());
        let q1: f64 = values[2].parse().unwrap();
        assert_eq!(q1, w["joints"][0].as_f64().unwrap());
    }
    click(&c, "export-joint-trajectory").await;
    let jt: Value = serde_json::from_str(
        &downloaded(&downloads, "swivel-sequence-joint-trajectory.json").await,
    )
    .unwrap();
    assert_eq!(jt["joint_names"], plan["joint_names"]);
    let points_jt = jt["points"].as_array().unwrap();
    assert_eq!(points_jt.len(), wps.len());
    for (p, w) in points_jt.iter().zip(wps) {
        assert_eq!(difference(&p["positions"], &w["joints"], ""), None);
    }

    // Readable at phone width: nothing wider than the window, no label on another.
    c.set_window_size(390, 844).await.unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    let fits = js(
        &c,
        "return document.documentElement.scrollWidth <= window.innerWidth + 1;",
    )
    .await;
    assert_eq!(
        fits,
        json!(true),
        "the sequence scrolls sideways at phone width"
    );
    for id in [
        "joint-plot",
        "velocity-plot",
        "band-plot",
        "path-plot",
        "arm-3d",
    ] {
        assert_eq!(
            overlapping_labels(&c, id).await,
            json!([]),
            "{id} at phone width"
        );
    }
    for (id, name) in [
        ("segment-list", "seq-phone-editor"),
        ("joint-plot", "seq-phone-joint-plot"),
        ("summary", "seq-phone-summary"),
    ] {
        scrolled_shot(&c, id, name).await;
    }
    c.set_window_size(1280, 800).await.unwrap();

    // From the robot's joints (the first waypoint's, by "the slider's joints"): the plan starts
    // at them exactly, and the goals "as the start" take FK's orientation of them.
    js(
        &c,
        "const s = document.getElementById('slider'); s.value = 0; s.dispatchEvent(new Event('input'));",
    )
    .await;
    click(&c, "joints-from-slider").await;
    js(
        &c,
        "window.sentBodies = []; const f = window.fetch; window.fetch = (u, o) => { window.sentBodies.push([u, o && o.body]); return f(u, o); };",
    )
    .await;
    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return window.sentBodies.some(([u]) => u === '/v1/trajectories/sequence') && document.getElementById('status').textContent.startsWith('planned');",
        "the sequence from joints",
    )
    .await;
    let sent = js(
        &c,
        "return JSON.parse(window.sentBodies.find(([u]) => u === '/v1/trajectories/sequence')[1]);",
    )
    .await;
    let from_joints = js(&c, "return window.swivelPlan.waypoints[0].joints;").await;
    assert_eq!(sent["start"]["joints"], from_joints, "{sent}");
    for (q, w) in from_joints
        .as_array()
        .unwrap()
        .iter()
        .zip(wps[0]["joints"].as_array().unwrap())
    {
        assert!(
            (q.as_f64().unwrap() - w.as_f64().unwrap()).abs() < 1e-7,
            "{q} against {w}"
        );
    }
    let (_, fk) = common::post(
        &base,
        "/v1/fk",
        &json!({"joints": sent["start"]["joints"], "robot": {"model": "lwa"}}),
    )
    .await;
    for g in sent["segments"].as_array().unwrap() {
        assert_eq!(
            difference(&g["goal"]["rotation"], &fk["pose"]["rotation"], ""),
            None,
            "{g}"
        );
    }
    js(
        &c,
        "const box = document.getElementById('start-from-joints'); box.checked = false; box.dispatchEvent(new Event('change'));",
    )
    .await;
    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return window.sentBodies.filter(([u]) => u === '/v1/trajectories/sequence').length === 2 \
           && !document.querySelector('[data-testid=\"sequence-plan\"]').disabled;",
        "the sequence from the pose again",
    )
    .await;
    let again = js(&c, "return window.swivelPlan;").await;
    assert_eq!(
        difference(&again, &plan, ""),
        None,
        "the sequence from the pose again"
    );

    // The line's tab keeps its own (no) plan and status; back on the sequence tab, its plan.
    c.find(Locator::Id("plan-tab"))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
    let line = js(
        &c,
        "return [window.swivelPlan, document.getElementById('status').textContent, \
         document.querySelector('[data-testid=\"joint-plot\"] svg').getAttribute('data-empty')];",
    )
    .await;
    assert_eq!(line[0], Value::Null);
    assert_eq!(line[1], json!("no plan yet"));
    assert!(
        line[2].as_str().unwrap_or("").starts_with("No plan yet"),
        "{line}"
    );
    click(&c, "sequence-tab").await;
    let back = js(&c, "return window.swivelPlan;").await;
    assert_eq!(
        difference(&back, &plan, ""),
        None,
        "the sequence's plan on its tab again"
    );

    // A place out of reach (segment 3, the PTP): the error box names the segment, as the REST
    // answer does, its row is marked and nothing of the last plan stays.
    type_into(&c, "segment-goal-x-3", "1.5").await;
    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return !document.querySelector('[data-testid=error]').hidden;",
        "the sequence's error",
    )
    .await;
    let mut unreachable = PICK_AND_PLACE;
    unreachable[3].1[0] = 1.5;
    let (status, problem) = common::post(
        &base,
        "/v1/trajectories/sequence",
        &pick_and_place_request(&unreachable),
    )
    .await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["segment"], 3, "{problem}");
    let error = by_test_id(&c, "error").await.text().await.unwrap();
    assert!(
        error.contains("In segment 3 (PTP)") && error.contains(problem["detail"].as_str().unwrap()),
        "{error}, against {problem}"
    );
    let state = js(
        &c,
        "return [window.swivelPlan, document.getElementById('status').textContent, document.getElementById('slider').disabled, \
         [...document.querySelectorAll('#segment-list > li')].map(l => l.classList.contains('bad'))];",
    )
    .await;
    assert_eq!(
        state,
        json!([
            null,
            format!(
                "no sequence ({}, segment 3)",
                problem["code"].as_str().unwrap()
            ),
            true,
            [false, false, false, true, false]
        ])
    );
    for plot in ["joint-plot", "velocity-plot", "band-plot", "arm-3d"] {
        assert_eq!(series(&c, plot).await, vec![], "{plot} still shows a plan");
    }
    screenshot(&c, "seq-desktop-unreachable").await;
    element_shot(&c, "segment-list", "seq-desktop-unreachable-editor").await;

    // A LIN out of reach (segment 4): named with its type and where on it.
    type_into(&c, "segment-goal-x-3", "0.3").await;
    type_into(&c, "segment-goal-z-4", "-0.6").await;
    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return document.querySelector('[data-testid=error]').textContent.includes('In segment 4');",
        "the LIN's error",
    )
    .await;
    let error = by_test_id(&c, "error").await.text().await.unwrap();
    assert!(error.contains("In segment 4 (LIN)"), "{error}");
    type_into(&c, "segment-goal-z-4", "0.3").await;

    // Without acceleration limits (the LWA has none): the error names the page's field.
    type_into(&c, "acceleration-limits", "").await;
    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return document.querySelector('[data-testid=error]').textContent.includes('/limits/joint_acceleration');",
        "the missing limits",
    )
    .await;
    let error = by_test_id(&c, "error").await.text().await.unwrap();
    assert!(
        error.contains("/limits/joint_acceleration")
            && error.contains("acceleration limits (deg/s²)"),
        "{error}"
    );
    type_into(&c, "acceleration-limits", "180").await;

    // A blend radius on a LIN and a CIRC about its center, planned: sent as the contract has
    // them, shown as the endpoint plans them.
    type_into(&c, "segment-blend-1", "0.02").await;
    click(&c, "segment-add").await;
    choose(&c, "segment-type-5", "circ").await;
    type_into(&c, "segment-circ-x-5", "0.35").await;
    type_into(&c, "segment-circ-y-5", "-0.35").await;
    type_into(&c, "segment-goal-y-5", "-0.3").await;
    choose(&c, "segment-circ-kind-5", "center").await;
    let sent = plan_circ(&c, &base, "center").await;
    assert_eq!(sent["segments"][1]["blend_radius"], json!(0.02), "{sent}");
    assert_eq!(
        sent["segments"][5],
        json!({"type": "circ", "goal": {"position": [0.3, -0.3, 0.3], "quaternion": {"w": 0, "x": 1, "y": 0, "z": 0}},
               "center": [0.35, -0.35, 0.3]}),
        "{sent}"
    );

    // The same arc through a point on it: the one halfway round, 0.05 sqrt 2 m from the center.
    choose(&c, "segment-circ-kind-5", "interim").await;
    let halfway = 0.35 - 0.05 * std::f64::consts::SQRT_2;
    type_into(&c, "segment-circ-x-5", &halfway.to_string()).await;
    let sent = plan_circ(&c, &base, "interim").await;
    assert_eq!(
        sent["segments"][5]["interim"],
        json!([halfway, -0.35, 0.3]),
        "{sent}"
    );
    assert_eq!(sent["segments"][5].get("center"), None, "{sent}");

    // An interim point on the chord: no circle, named in segment 5 and its row marked.
    type_into(&c, "segment-circ-x-5", "0.3").await;
    sequence_refused(
        &c,
        5,
        "circle_undefined",
        "In segment 5 (CIRC)",
        &["segment-circ-x-5", "segment-circ-y-5", "segment-circ-z-5"],
    )
    .await;
    let error = by_test_id(&c, "error").await.text().await.unwrap();
    assert!(
        error.contains("/segments/5/interim") && error.contains("via x, y, z (m)"),
        "{error}"
    );
    screenshot(&c, "circ-undefined").await;
    type_into(&c, "segment-circ-x-5", &halfway.to_string()).await;

    // A blend larger than half its LIN (0.1 m long): segment 1's blend overlaps.
    type_into(&c, "segment-blend-1", "0.08").await;
    sequence_refused(
        &c,
        1,
        "blend_overlap",
        "In segment 1 (LIN)",
        &["segment-blend-1"],
    )
    .await;
    let error = by_test_id(&c, "error").await.text().await.unwrap();
    assert!(
        error.contains("/segments/1/blend_radius")
            && error.contains("0.08")
            && error.contains("segment 1: blend radius (m)"),
        "{error}"
    );
    screenshot(&c, "circ-blend-overlap").await;
    element_shot(&c, "segment-list", "circ-blend-overlap-editor").await;
    type_into(&c, "segment-blend-1", "0.02").await;

    // Cancel: a sequence whose answer does not come (the page's fetch held back) is cancelled by
    // the button, and the views say so.
    js(
        &c,
        "window.heldFetch = window.fetch; window.fetch = (u, o) => u === '/v1/trajectories/sequence' \
           ? new Promise((_, reject) => o.signal.addEventListener('abort', () => reject(new DOMException('aborted', 'AbortError')))) \
           : window.heldFetch(u, o);",
    )
    .await;
    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return document.getElementById('status').textContent === 'planning the sequence…' && !document.querySelector('[data-testid=cancel]').disabled;",
        "the held sequence",
    )
    .await;
    click(&c, "cancel").await;
    wait_until(
        &c,
        "return document.getElementById('status').textContent === 'no sequence (cancelled)';",
        "the cancel",
    )
    .await;
    let state = js(
        &c,
        "return [window.swivelPlan, document.querySelector('[data-testid=\"joint-plot\"] svg').getAttribute('data-empty'), \
         document.querySelector('[data-testid=\"sequence-plan\"]').disabled, document.querySelector('[data-testid=error]').hidden];",
    )
    .await;
    assert_eq!(state, json!([null, "No sequence: cancelled.", false, true]));
    js(&c, "window.fetch = window.heldFetch;").await;

    // The pick and place example: the five segments from a start above the table, planned as
    // the endpoint plans the request the page sent.
    click(&c, "sequence-example").await;
    js(&c, "window.sentBodies = [];").await;
    click(&c, "sequence-plan").await;
    wait_until(
        &c,
        "return window.sentBodies.length === 1 && !document.querySelector('[data-testid=\"sequence-plan\"]').disabled \
           && document.getElementById('status').textContent.startsWith('planned');",
        "the example's plan",
    )
    .await;
    let sent = js(&c, "return JSON.parse(window.sentBodies[0][1]);").await;
    assert_eq!(sent["start"]["position"], json!([0.4, -0.3, 0.4]), "{sent}");
    let kinds: Vec<_> = sent["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| {
            (
                g["type"].as_str().unwrap().to_string(),
                g["goal"]["position"].clone(),
            )
        })
        .collect();
    let expected: Vec<_> = PICK_AND_PLACE
        .iter()
        .map(|(k, p)| (k.to_string(), json!(p)))
        .collect();
    assert_eq!(kinds, expected);
    let (status, rest) = common::post(&base, "/v1/trajectories/sequence", &sent).await;
    assert_eq!(status, 200, "{rest}");
    let example = js(&c, "return window.swivelPlan;").await;
    assert_eq!(difference(&example, &rest, ""), None, "the example's plan");

    let foreign = js(
        &c,
        "return performance.getEntriesByType('resource').map(e => e.name).filter(n => !n.startsWith(location.origin + '/'));",
    )
    .await;
    assert_eq!(foreign, json!([]), "loaded from another host");
    let errors = js(&c, "return window.swivelErrors;").await;
    assert_eq!(errors, json!([]), "the page met errors");
    c.close().await.unwrap();
}

/// A robot's own joint velocity and acceleration limits (rad/s, rad/s^2), as
/// `GET /v1/robots/{name}` answers them.
async fn own_rates(base: &str, name: &str) -> (Vec<f64>, Vec<f64>) {
    let r: Value = reqwest::get(format!("{base}/v1/robots/{name}"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let rates = |k: &str| -> Vec<f64> {
        serde_json::from_value(r[k].clone()).unwrap_or_else(|_| panic!("{name} has no {k}: {r}"))
    };
    (
        rates("joint_velocity_limits"),
        rates("joint_acceleration_limits"),
    )
}

/// Limits as the page lists them in deg/s or deg/s^2, to 0.1: "573 deg/s² on every joint" when
/// they are all one.
fn listed(limits: &[f64], unit: &str) -> String {
    let deg: Vec<f64> = limits
        .iter()
        .map(|v| (v.to_degrees() * 10.0).round() / 10.0)
        .collect();
    if deg.iter().all(|&d| d == deg[0]) {
        format!("{} {unit} on every joint", deg[0])
    } else {
        let texts: Vec<String> = deg.iter().map(f64::to_string).collect();
        format!("{} {unit}", texts.join(", "))
    }
}

/// A plan as the API sent it (`window.swivelPlan`) within these limits: every waypoint's
/// velocities and accelerations, and every chord |q[k+1] - q[k]| / (t[k+1] - t[k]) (the speed a
/// controller interpolating the waypoints sees), to 1e-9 relative. Returns the largest share of
/// the velocity limits a waypoint uses.
fn assert_within(plan: &Value, velocity: &[f64], acceleration: &[f64], what: &str) -> f64 {
    let wps = plan["waypoints"]
        .as_array()
        .unwrap_or_else(|| panic!("{what}: no waypoints in {plan}"));
    assert!(wps.len() > 2, "{what}: {} waypoints", wps.len());
    let member = |w: &Value, k: &str| -> Vec<f64> { serde_json::from_value(w[k].clone()).unwrap() };
    let mut most = 0.0f64;
    for (k, w) in wps.iter().enumerate() {
        let (v, a) = (member(w, "velocities"), member(w, "accelerations"));
        for j in 0..7 {
            assert!(
                v[j].abs() <= velocity[j] * (1.0 + 1e-9),
                "{what}: waypoint {k}, joint {}: velocity {} above {}",
                j + 1,
                v[j],
                velocity[j]
            );
            assert!(
                a[j].abs() <= acceleration[j] * (1.0 + 1e-9),
                "{what}: waypoint {k}, joint {}: acceleration {} above {}",
                j + 1,
                a[j],
                acceleration[j]
            );
            most = most.max(v[j].abs() / velocity[j]);
        }
    }
    for (k, pair) in wps.windows(2).enumerate() {
        let dt = pair[1]["t"].as_f64().unwrap() - pair[0]["t"].as_f64().unwrap();
        assert!(dt > 0.0, "{what}: waypoints {k} and {} at one time", k + 1);
        let (q0, q1) = (member(&pair[0], "joints"), member(&pair[1], "joints"));
        for j in 0..7 {
            let chord = (q1[j] - q0[j]).abs() / dt;
            assert!(
                chord <= velocity[j] * (1.0 + 1e-9),
                "{what}: chord {k}-{}, joint {}: {chord} above {}",
                k + 1,
                j + 1,
                velocity[j]
            );
        }
    }
    most
}

/// The text of the summary's row with this test id (its two cells), or "" when there is none.
async fn summary_row(c: &Client, id: &str) -> String {
    js(
        c,
        &format!(
            "const r = document.querySelector('[data-testid=\"{id}\"]'); return r ? r.cells[1].textContent : '';"
        ),
    )
    .await
    .as_str()
    .unwrap()
    .to_string()
}

/// The summary's "% of the speed limit", the number.
async fn speed_share(c: &Client) -> f64 {
    let text = summary_row(c, "summary-speed-share").await;
    text.split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no share of the speed limit: {text:?}"))
}

/// Plan the sequence on the page and wait for it; the request the page sent and the plan.
async fn plan_sequence(c: &Client, what: &str) -> (Value, Value) {
    js(c, "window.sentBodies = [];").await;
    click(c, "sequence-plan").await;
    wait_until(
        c,
        "return window.sentBodies.some(([u]) => u === '/v1/trajectories/sequence') \
           && !document.querySelector('[data-testid=\"sequence-plan\"]').disabled \
           && document.getElementById('status').textContent.startsWith('planned');",
        what,
    )
    .await;
    let sent = js(
        c,
        "return JSON.parse(window.sentBodies.find(([u]) => u === '/v1/trajectories/sequence')[1]);",
    )
    .await;
    (sent, js(c, "return window.swivelPlan;").await)
}

/// The warnings of a plan (none: empty).
fn warnings(plan: &Value) -> Vec<String> {
    plan["warnings"]
        .as_array()
        .map(|w| w.iter().map(|x| x.as_str().unwrap().to_string()).collect())
        .unwrap_or_default()
}

#[tokio::test]
#[ignore = "needs chromium and chromedriver; bash .ci/run installs them and runs this test"]
async fn dashboard_keeps_the_iiwa14_within_its_own_limits() {
    let base = start_server().await;
    let (_driver, c) = browser().await;
    c.goto(&format!("{base}/")).await.unwrap();
    wait_until(
        &c,
        "return document.getElementById('connection').dataset.state === 'connected' && document.querySelector('#robot-facts').textContent !== '';",
        "the WebSocket and the robots",
    )
    .await;
    let (velocity, acceleration) = own_rates(&base, "iiwa14").await;
    let limit_fields = "return ['velocity-limits', 'acceleration-limits'].map(id => document.getElementById(id).value);";
    // On the LWA, which has no limits of its own, the example fills in stand-ins; choosing the
    // iiwa14 then empties them, as it has its own.
    click(&c, "sequence-tab").await;
    click(&c, "sequence-example").await;
    assert_eq!(js(&c, limit_fields).await, json!(["90", "180"]));
    js(
        &c,
        "window.sentBodies = []; const f = window.fetch; window.fetch = (u, o) => { window.sentBodies.push([u, o && o.body]); return f(u, o); }; \
         window.sentMessages = []; const send = WebSocket.prototype.send; \
         WebSocket.prototype.send = function (d) { window.sentMessages.push(JSON.parse(d)); return send.call(this, d); }; \
         const s = document.querySelector('[data-testid=\"robot-select\"]'); s.value = 'iiwa14'; s.dispatchEvent(new Event('change'));",
    )
    .await;
    assert_eq!(js(&c, limit_fields).await, json!(["", ""]));
    // The limits box lists the model's own limits, in deg/s and deg/s^2.
    let defaults = by_test_id(&c, "limits-defaults")
        .await
        .text()
        .await
        .unwrap();
    let (speeds, accelerations) = (listed(&velocity, "deg/s"), listed(&acceleration, "deg/s²"));
    assert!(
        defaults.contains(&speeds) && defaults.contains(&accelerations),
        "{defaults} (the iiwa14's own: {speeds}; {accelerations})"
    );

    // A "one for all" 200 deg/s and 1000 deg/s^2 left in the fields: the example empties them,
    // it plans on the robot's own limits.
    type_into(&c, "velocity-limits", "200").await;
    type_into(&c, "acceleration-limits", "1000").await;
    click(&c, "sequence-example").await;
    assert_eq!(
        js(&c, limit_fields).await,
        json!(["", ""]),
        "the example keeps the robot's own"
    );
    let (sent, plan) = plan_sequence(&c, "the example on the iiwa14").await;
    assert_eq!(sent["robot"], json!({"model": "iiwa14"}), "{sent}");
    assert!(sent.get("limits").is_none(), "{sent}");
    let most = assert_within(&plan, &velocity, &acceleration, "the example");
    assert!(
        warnings(&plan).iter().all(|w| !w.contains("limit")),
        "{plan:?}"
    );
    let source = summary_row(&c, "summary-velocity-limits").await;
    assert_eq!(source, format!("the model's defaults: {speeds}"));
    let source = summary_row(&c, "summary-acceleration-limits").await;
    assert_eq!(source, format!("the model's defaults: {accelerations}"));
    let share = speed_share(&c).await;
    assert_eq!(
        share,
        (most * 100.0).round(),
        "the summary's share of the limit"
    );
    assert!(share <= 100.0);
    let drawn = series(&c, "velocity-plot").await;
    for j in 1..=7 {
        assert_eq!(points(&drawn, &format!("q{j}-upper-limit")), Some(2));
        assert_eq!(
            points(&drawn, &format!("q{j}-upper-own")),
            None,
            "{drawn:?}"
        );
    }
    let default_duration = plan["duration"].as_f64().unwrap();
    element_shot(&c, "limits", "iiwa14-example-limits").await;
    element_shot(&c, "summary", "iiwa14-example-summary").await;

    // "One for all" 200 deg/s, above every joint's own: held to the robot's, the server's
    // warning shown, the plan the one on the robot's own limits.
    type_into(&c, "velocity-limits", "200").await;
    let (sent, plan) = plan_sequence(&c, "200 deg/s on the iiwa14").await;
    let asked: Vec<f64> = serde_json::from_value(sent["limits"]["joint_velocity"].clone()).unwrap();
    assert!(
        asked.len() == 7
            && asked
                .iter()
                .all(|v| (v - 200f64.to_radians()).abs() < 1e-12),
        "{sent}"
    );
    assert!(
        sent["robot"].get("joint_velocity_limits").is_none(),
        "{sent}"
    );
    assert_within(&plan, &velocity, &acceleration, "200 deg/s");
    assert_eq!(plan["duration"].as_f64().unwrap(), default_duration);
    let held: Vec<String> = warnings(&plan)
        .into_iter()
        .filter(|w| w.contains("limit"))
        .collect();
    assert_eq!(held.len(), 1, "{plan:?}");
    let shown = js(
        &c,
        "return [...document.querySelectorAll('[data-testid=\"summary-warning\"]')].map(r => r.cells[1].textContent);",
    )
    .await;
    assert!(
        shown
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w == &json!(held[0])),
        "the page shows {shown}, the server warned {held:?}"
    );
    let source = summary_row(&c, "summary-velocity-limits").await;
    assert!(
        source.starts_with("your limits: 200 deg/s on every joint, held to the model's")
            && source.contains(&speeds),
        "{source}"
    );
    assert!(speed_share(&c).await <= 100.0);
    element_shot(&c, "summary", "iiwa14-held-summary").await;
    full_page(&c, 1280, "iiwa14-held-desktop").await;
    c.set_window_size(390, 844).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    element_shot(&c, "limits", "iiwa14-held-phone-limits").await;
    element_shot(&c, "summary", "iiwa14-held-phone-summary").await;
    element_shot(&c, "velocity-plot", "iiwa14-held-phone-velocity-plot").await;
    c.set_window_size(1280, 800).await.unwrap();

    // A speed scaling of 50 %: half the robot's own, which the summary's share is against; the
    // plots draw the half as the limit and the robot's own beside it.
    type_into(&c, "velocity-limits", "").await;
    type_into(&c, "velocity-scaling", "50").await;
    let (sent, plan) = plan_sequence(&c, "50 % of the iiwa14's speed").await;
    assert_eq!(sent["limits"], json!({"velocity_scaling": 0.5}), "{sent}");
    let half: Vec<f64> = velocity.iter().map(|v| v * 0.5).collect();
    let most = assert_within(&plan, &half, &acceleration, "50 %");
    assert_eq!(speed_share(&c).await, (most * 100.0).round());
    let source = summary_row(&c, "summary-velocity-limits").await;
    assert!(
        source.starts_with("the model's defaults")
            && source.contains("50 %")
            && source.ends_with(&format!("in force: {}", listed(&half, "deg/s"))),
        "{source}"
    );
    let drawn = series(&c, "velocity-plot").await;
    for j in 1..=7 {
        assert_eq!(
            points(&drawn, &format!("q{j}-upper-own")),
            Some(2),
            "{drawn:?}"
        );
    }
    element_shot(&c, "velocity-plot", "iiwa14-scaled-velocity-plot").await;
    type_into(&c, "velocity-scaling", "").await;

    // A time-optimal line over the WebSocket with 200 deg/s: sent as the request's limits, held.
    js(&c, "document.getElementById('plan-tab').click();").await;
    js(
        &c,
        "for (const [p, z] of [['start', '0.4'], ['goal', '0.3']]) { \
           document.getElementById(p + '-position-x').value = '0.5'; document.getElementById(p + '-position-y').value = '0.1'; \
           document.getElementById(p + '-position-z').value = z; document.getElementById(p + '-roll').value = '180'; }",
    )
    .await;
    choose(&c, "time-law", "time_optimal").await;
    type_into(&c, "velocity-limits", "200").await;
    js(&c, "window.sentMessages = [];").await;
    plan_and_wait(&c, "the time-optimal line").await;
    let sent = js(
        &c,
        "return window.sentMessages.find(m => m.type === 'plan').request;",
    )
    .await;
    assert_eq!(sent["time_scaling"], "time_optimal", "{sent}");
    assert!(
        sent["robot"].get("joint_velocity_limits").is_none(),
        "{sent}"
    );
    assert!(sent["limits"]["joint_velocity"].is_array(), "{sent}");
    let plan = js(&c, "return window.swivelPlan;").await;
    assert_within(&plan, &velocity, &acceleration, "the time-optimal line");
    assert!(
        warnings(&plan).iter().any(|w| w.contains("limit")),
        "{plan:?}"
    );
    assert!(
        summary_row(&c, "summary-velocity-limits")
            .await
            .contains("held to the model's"),
    );
    assert!(
        !summary_row(&c, "summary-warning").await.is_empty(),
        "the warning is shown"
    );
    assert!(speed_share(&c).await <= 100.0);
    full_page(&c, 1280, "iiwa14-line-desktop").await;
    full_page(&c, 390, "iiwa14-line-phone").await;
    c.set_window_size(1280, 800).await.unwrap();

    let errors = js(&c, "return window.swivelErrors;").await;
    assert_eq!(errors, json!([]), "the page met errors");
    c.close().await.unwrap();
}
