//! `shearband lecture` as a lecturer and a room use it: the built binary serving the tiny
//! scene on free ports, driven over plain HTTP (its refusals) and from headless Chromium
//! through selenium (the page steers the session). Without Chromium, chromedriver or
//! selenium the browser test says so and skips, unless `SHEARBAND_REQUIRE_PY=1` (CI,
//! `.ci/run`), where it fails.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use crate::common::bin::StderrLines;
use crate::common::http::{free_port, http_call};
use crate::common::rrd::read_rrd;
use crate::common::scene;
use shearband::session::Control;

/// A lecture started by a test, its stderr read line by line.
struct Lecture {
    child: Child,
    lines: StderrLines,
    port: u16,
    recording: PathBuf,
}

impl Lecture {
    /// `shearband lecture` on the tiny scene in `dir`, bound to `bind`, recording to
    /// `dir/lecture.rrd`; returns once the page is served.
    fn start(dir: &Path, bind: &str) -> Self {
        let params = scene::tiny_params();
        let preset = scene::write_preset(&params, dir);
        let port = free_port();
        let recording = dir.join("lecture.rrd");
        let mut child = Command::new(env!("CARGO_BIN_EXE_shearband"))
            .args(["lecture", "--preset", preset.to_str().unwrap()])
            .args(["--bind", bind, "--port", &port.to_string()])
            .args(["--web-port", &free_port().to_string()])
            .args(["--grpc-port", &free_port().to_string()])
            .args(["--out", recording.to_str().unwrap()])
            .current_dir(dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let lines = StderrLines::of(&mut child);
        let mut lecture = Self {
            child,
            lines,
            port,
            recording,
        };
        lecture.wait_for("lecture: open");
        lecture
    }

    /// Waits for a line of stderr that contains `what` and returns it.
    fn wait_for(&mut self, what: &str) -> String {
        self.lines.wait_for(what)
    }

    /// The page's URL as printed.
    fn url(&self) -> &str {
        let line = self.lines.log.last().expect("the line of `lecture: open`");
        line.split_whitespace().last().unwrap()
    }

    fn state(&self, query: &str) -> Value {
        let (code, body) = http_call(self.port, "GET", &format!("/state{query}"), "", &[]);
        assert_eq!(code, 200, "{body}");
        serde_json::from_str(&body).unwrap()
    }

    fn control(&self, query: &str, line: &str) -> (u16, String) {
        http_call(self.port, "POST", &format!("/control{query}"), line, &[])
    }

    /// Ctrl-C: the lecture ends normally and writes its recording.
    fn end(mut self) -> PathBuf {
        let status = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        self.wait_for("final state:");
        let status = self.child.wait().unwrap();
        assert!(status.success(), "{status}\n{}", self.lines.log.join("\n"));
        self.recording.clone()
    }
}

impl Drop for Lecture {
    /// A test that fails midway does not leave its lecture serving.
    fn drop(&mut self) {
        if self.child.try_wait().is_ok_and(|s| s.is_none()) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Waits until the session's state satisfies `done` (the lecture answers within the
/// test's patience, or the test fails saying what it saw).
fn wait_state(lecture: &Lecture, query: &str, done: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let state = lecture.state(query);
        if done(&state) {
            return state;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "state never came: {state}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Bound to 0.0.0.0 with its token: without the token a request watches, not steers
/// (403); malformed and out-of-range lines get 4xx with `interactive`'s messages and
/// change nothing; a second run while one runs is refused (409), and pause ends the first.
#[test]
fn refusals_over_plain_http() {
    let dir = scene::scratch("lecture-refusals");
    let lecture = Lecture::start(&dir, "0.0.0.0");
    let url = lecture.url().to_string();
    let token = url
        .split_once("?token=")
        .map(|(_, t)| t.to_string())
        .unwrap_or_else(|| panic!("a non-loopback lecture prints a token: {url}"));
    assert_eq!(token.len(), 32, "128 bits as hex: {token}");
    let with = format!("?token={token}");
    let kc0 = scene::tiny_params().material.kc;

    // Without the token (or with another), the page watches: state yes, steering no.
    let watcher = lecture.state("");
    assert_eq!(watcher["steers"], false);
    assert_eq!(lecture.state(&with)["steers"], true);
    for query in ["", "?token=0123456789abcdef0123456789abcdef"] {
        let (code, body) = lecture.control(query, "set kc 200");
        assert_eq!(code, 403, "{body}");
        assert!(
            body.starts_with("error: steering needs the token"),
            "{body}"
        );
    }
    // A browser page of another site does not steer either, token or not.
    let (code, body) = http_call(
        lecture.port,
        "POST",
        &format!("/control{with}"),
        "set kc 200",
        &["Origin: http://elsewhere.example"],
    );
    assert_eq!(code, 403, "{body}");

    // Malformed lines: 400 and the message `interactive` prints for them.
    for line in [
        "set kc abc",
        "set kc -1",
        "set omega inf",
        "run 0",
        "run",
        "fly away",
        "",
    ] {
        let (code, body) = lecture.control(&with, line);
        assert_eq!(code, 400, "{line:?}: {body}");
        let want = format!("error: {}", Control::parse(line).unwrap_err());
        assert_eq!(body, want, "{line:?}");
    }
    // A command the session refuses: 422 with its message, and the file stays as it was.
    let preset = std::fs::read(dir.join("tiny.toml")).unwrap();
    let (code, body) = lecture.control(&with, "save tiny.toml");
    assert_eq!(
        (code, body.as_str()),
        (
            422,
            "error: save tiny.toml: the file exists; a state is never written over another, \
             choose a new name"
        )
    );
    assert_eq!(std::fs::read(dir.join("tiny.toml")).unwrap(), preset);
    let (code, body) = lecture.control(&with, "quit");
    assert_eq!(code, 403, "{body}");
    let (code, _) = http_call(lecture.port, "GET", &format!("/control{with}"), "", &[]);
    assert_eq!(code, 405);
    // None of it changed the session.
    let state = lecture.state(&with);
    assert_eq!(state["readout"]["kc"].as_f64(), Some(kc0), "{state}");
    assert_eq!(state["readout"]["time"].as_f64(), Some(0.0), "{state}");

    // One run at a time: a long run, then a second run and a `set` while it runs.
    let port = lecture.port;
    let long = {
        let with = with.clone();
        std::thread::spawn(move || {
            http_call(port, "POST", &format!("/control{with}"), "run 1000", &[])
        })
    };
    wait_state(&lecture, &with, |s| {
        s["running"] == true && s["readout"]["time"].as_f64().unwrap() > 0.0
    });
    for line in ["run 1", "set kc 5", "reset"] {
        let (code, body) = lecture.control(&with, line);
        assert_eq!(code, 409, "{line}: {body}");
        assert!(body.contains("a run is in progress"), "{body}");
    }
    let (code, body) = lecture.control("", "pause");
    assert_eq!(code, 403, "watchers do not pause: {body}");
    let (code, body) = lecture.control(&with, "pause");
    assert_eq!(
        (code, body.as_str()),
        (200, "pausing: the run stops after its current step")
    );
    let (code, body) = long.join().unwrap();
    assert_eq!(code, 200, "{body}");
    assert!(body.starts_with("paused: t = "), "{body}");
    let paused_at = lecture.state(&with);
    assert_eq!(paused_at["running"], false);
    let t = paused_at["readout"]["time"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1000.0, "paused at t = {t}");
    // The refused commands changed nothing: kc is the preset's, one segment.
    assert_eq!(paused_at["readout"]["kc"].as_f64(), Some(kc0));
    assert_eq!(
        paused_at["readout"]["segments"].as_array().unwrap().len(),
        1
    );

    // Reset: the settled bed again, the clock running on; the next run is a new segment.
    let (code, body) = lecture.control(&with, "reset");
    assert_eq!(code, 200, "{body}");
    let reset = lecture.state(&with);
    assert_eq!(reset["readout"]["time"].as_f64(), Some(t));
    assert!(reset["readout"]["band_width_mm"].is_null(), "{reset}");
    let (code, body) = lecture.control(&with, "run 0.004");
    assert_eq!(code, 200, "{body}");
    let segments = lecture.state(&with)["readout"]["segments"].clone();
    let starts: Vec<f64> = segments
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["start_time"].as_f64().unwrap())
        .collect();
    assert_eq!(starts, vec![0.0, t], "{segments}");

    let rrd = read_rrd(&lecture.end()).unwrap();
    assert!(rrd.complete(), "{:?}", rrd.error);
    let docs = rrd
        .entity("run/parameters")
        .temporal()
        .filter(|r| r.text.is_some())
        .count();
    assert_eq!(docs, 2, "a document per segment");
}

/// What both selenium scripts begin with: headless Chromium at a projector's 1280×720,
/// rendering in software (`driver`).
const DRIVER: &str = r#"
import json, shutil, sys
from selenium import webdriver
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

options = webdriver.ChromeOptions()
for a in ["--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1280,720",
          "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]:
    options.add_argument(a)
options.binary_location = shutil.which("chromium")
service = webdriver.ChromeService(executable_path=shutil.which("chromedriver"))
driver = webdriver.Chrome(options=options, service=service)
"#;

/// The selenium script: loads the page, presses kc = 200, runs 0.02 s, and prints the
/// read-out before and after and the segment line as JSON; saves a screenshot.
const BROWSER: &str = r#"
url, shot = sys.argv[1], sys.argv[2]
try:
    # The page itself at a projector's 1280x720 (the headless window has no chrome).
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                           {"width": 1280, "height": 720, "deviceScaleFactor": 1, "mobile": False})
    wait = WebDriverWait(driver, 300, poll_frequency=0.2)
    driver.get(url)
    text = lambda i: driver.find_element(By.ID, i).text
    wait.until(lambda d: d.find_elements(By.ID, "kc-200") and text("ro-time") != "–")
    ids = ["time", "kc", "bo", "band", "width", "state"]
    before = {k: text("ro-" + k) for k in ids}
    steering = text("mode")
    driver.find_element(By.ID, "kc-200").click()
    wait.until(lambda d: text("ro-kc") == "200 N/m")
    seconds = driver.find_element(By.ID, "run-seconds")
    seconds.clear()
    seconds.send_keys("0.02")
    driver.find_element(By.ID, "run").click()
    wait.until(lambda d: text("reply").startswith("t = ") and text("ro-state") == "idle")
    after = {k: text("ro-" + k) for k in ids}
    driver.save_screenshot(shot)
    print(json.dumps({"before": before, "after": after, "mode": steering,
                      "segment": text("segment"), "reply": text("reply")}))
finally:
    driver.quit()
"#;

/// Whether python3 with selenium, chromium and chromedriver are here; if not, says so
/// (and fails under `SHEARBAND_REQUIRE_PY=1`).
fn browser_available() -> bool {
    let python = Command::new("python3")
        .args(["-c", "import selenium"])
        .output()
        .is_ok_and(|o| o.status.success());
    let on_path = |p: &str| {
        Command::new("sh")
            .args(["-c", &format!("command -v {p}")])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let missing: Vec<&str> = [
        ("python3 with selenium", python),
        ("chromium", on_path("chromium")),
        ("chromedriver", on_path("chromedriver")),
    ]
    .into_iter()
    .filter(|(_, here)| !here)
    .map(|(what, _)| what)
    .collect();
    if missing.is_empty() {
        return true;
    }
    assert!(
        std::env::var("SHEARBAND_REQUIRE_PY").as_deref() != Ok("1"),
        "SHEARBAND_REQUIRE_PY=1, but {} missing",
        missing.join(", ")
    );
    eprintln!("skipped: {} not installed here", missing.join(", "));
    false
}

/// The page in headless Chromium steers the session: kc = 200 pressed and a short run
/// reach it (the recording's segment document says kc = 200), the read-out moves, and the
/// page at 1280×720 screenshots to a PNG that is not blank.
#[test]
fn the_page_steers_the_session_from_headless_chromium() {
    if !browser_available() {
        return;
    }
    let dir = scene::scratch("lecture-browser");
    let lecture = Lecture::start(&dir, "127.0.0.1");
    let url = lecture.url().to_string();
    assert!(!url.contains("token"), "no token on loopback: {url}");
    let shot = dir.join("page.png");
    let out = Command::new("python3")
        .args([
            "-c",
            &format!("{DRIVER}{BROWSER}"),
            &url,
            shot.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stderr),
        lecture.lines.log.join("\n")
    );
    let seen: Value = serde_json::from_slice(&out.stdout).unwrap();
    let number = |v: &Value| -> f64 {
        v.as_str()
            .unwrap()
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (before, after) = (&seen["before"], &seen["after"]);
    assert_eq!(seen["mode"], "steering", "{seen}");
    assert_eq!(before["time"], "0.000 s", "{seen}");
    assert_eq!(before["bo"], "0.00", "{seen}");
    assert_eq!(after["kc"], "200 N/m", "{seen}");
    assert_eq!(after["state"], "idle", "{seen}");
    let dt = scene::tiny_params().derived().dt;
    assert!(
        (number(&after["time"]) - 0.02).abs() <= 0.0005 + dt,
        "ran 0.02 s: {seen}"
    );
    // kc = 200 on the tiny bed: the Bond number of the first frames is well above 1.
    assert!(number(&after["bo"]) > 1.0, "{seen}");
    assert!(
        seen["segment"]
            .as_str()
            .unwrap()
            .starts_with("segment 1: kc=200 N/m"),
        "{seen}"
    );

    let png = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = png.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!((info.width, info.height), (1280, 720), "a projector's size");
    let pixels = &pixels[..info.buffer_size()];
    let first = &pixels[..3];
    let differing = pixels
        .chunks(info.line_size / info.width as usize)
        .filter(|p| &p[..3] != first)
        .count();
    assert!(
        differing > pixels.len() / 100,
        "the screenshot is nearly one colour ({differing} pixels differ)"
    );

    let rrd = read_rrd(&lecture.end()).unwrap();
    assert!(rrd.complete(), "{:?}", rrd.error);
    let docs: Vec<String> = rrd
        .entity("run/parameters")
        .temporal()
        .filter_map(|r| r.text.clone())
        .collect();
    assert_eq!(docs.len(), 1, "{docs:?}");
    assert!(
        docs[0].starts_with("# Run segment: kc=200 N/m")
            && docs[0].contains("| kc (paper units) | 200 N/m |"),
        "{}",
        docs[0]
    );
}

/// `reset` and `pause` as `interactive` applies them: pause between runs changes nothing;
/// reset brings back the settled bed with the clock running on and begins a new segment;
/// the readout follows; a session that kept no state refuses reset.
#[test]
fn reset_brings_back_the_settled_bed_and_pause_between_runs_changes_nothing() {
    use shearband::session::{ReadoutFeed, Session};
    let params = scene::tiny_params();
    let (bed, _) = shearband::prepare::prepare_bed(&params);
    let settled = bed.particles.clone();
    let mut plain = Session::new(params.clone(), bed.clone(), None, None);
    assert_eq!(
        plain.apply(Control::Reset),
        Err("reset: this session keeps no state to go back to".into())
    );
    let feed = ReadoutFeed::default();
    let mut session = Session::new(params, bed, None, None)
        .with_reset_point()
        .with_readout(feed.clone());
    assert_eq!(
        session.apply(Control::Pause),
        Ok("nothing to pause: no run in progress".into())
    );
    assert_eq!(session.sim.time, 0.0);
    session.apply(Control::SetKc(200.0)).unwrap();
    session.apply(Control::Run(0.01)).unwrap();
    let (t, steps) = (session.sim.time, session.sim.steps);
    assert!(
        session.sim.particles.pos != settled.pos,
        "the run moved the bed"
    );
    let ran = feed.lock().unwrap().clone();
    assert_eq!(ran.time, t);
    assert!(ran.bond_number > 1.0, "kc = 200: Bo = {}", ran.bond_number);

    let reply = session.apply(Control::Reset).unwrap();
    assert!(reply.starts_with("reset to the settled bed"), "{reply}");
    assert_eq!((session.sim.time, session.sim.steps), (t, steps));
    assert_eq!(session.sim.particles.pos, settled.pos);
    assert_eq!(session.sim.particles.vel, settled.vel);
    let reset = feed.lock().unwrap().clone();
    assert_eq!((reset.time, reset.bond_number), (t, 0.0));
    assert_eq!((reset.band_position_mm, reset.band_width_mm), (None, None));
    assert_eq!(reset.kc, 200.0, "parameters stay");

    session.apply(Control::Run(0.01)).unwrap();
    let after = feed.lock().unwrap().clone();
    let starts: Vec<(f64, f64)> = after
        .segments
        .iter()
        .map(|s| (s.kc, s.start_time))
        .collect();
    assert_eq!(starts, vec![(200.0, 0.0), (200.0, t)]);
    assert!(after.bond_number > 1.0, "Bo = {}", after.bond_number);
}

/// A bind address that is not one is refused before anything runs: exit 2, naming the
/// option and what it takes.
#[test]
fn a_bad_bind_address_exits_2_naming_the_option() {
    let dir = scene::scratch("lecture-bad-bind");
    let out = crate::common::bin::shearband(&dir, &["lecture", "--bind", "lecture-hall"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("'--bind <ADDR>'") && stderr.contains("invalid IP address"),
        "{stderr}"
    );
    assert!(
        !dir.join("recordings").exists(),
        "nothing prepared or written"
    );
}

/// The selenium script of the token test: opens the lecturer's URL, then the room's in a
/// new window (its own session storage), and prints what each page shows as JSON.
const BROWSER_TOKEN: &str = r#"
steer_url, watch_url = sys.argv[1], sys.argv[2]
seen = {}
try:
    wait = WebDriverWait(driver, 300, poll_frequency=0.2)
    text = lambda i: driver.find_element(By.ID, i).text
    for name, url in [("lecturer", steer_url), ("watcher", watch_url)]:
        if name == "watcher":
            driver.switch_to.new_window("window")
        driver.get(url)
        wait.until(lambda d: d.find_elements(By.ID, "kc-200") and text("ro-time") != "–")
        seen[name] = {"url": driver.current_url, "mode": text("mode"),
                      "run_enabled": driver.find_element(By.ID, "run").is_enabled(),
                      "kc_enabled": driver.find_element(By.ID, "kc-200").is_enabled()}
    print(json.dumps(seen))
finally:
    driver.quit()
"#;

/// The lecturer's page and a watcher's in headless Chromium, on a non-loopback bind: the
/// lecturer's page steers and takes the token out of its address bar; a page without the
/// token says it watches, with its controls disabled.
#[test]
fn a_page_without_the_token_watches_and_the_lecturers_hides_it() {
    if !browser_available() {
        return;
    }
    let dir = scene::scratch("lecture-token-browser");
    let lecture = Lecture::start(&dir, "0.0.0.0");
    let token = lecture.url().split_once("?token=").unwrap().1.to_string();
    let page = format!("http://127.0.0.1:{}/", lecture.port);
    let out = Command::new("python3")
        .args([
            "-c",
            &format!("{DRIVER}{BROWSER_TOKEN}"),
            &format!("{page}?token={token}"),
            &page,
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let seen: Value = serde_json::from_slice(&out.stdout).unwrap();
    let (lecturer, watcher) = (&seen["lecturer"], &seen["watcher"]);
    assert_eq!(
        lecturer["url"],
        page.as_str(),
        "the token left the address bar: {seen}"
    );
    assert_eq!(lecturer["mode"], "steering", "{seen}");
    assert_eq!(lecturer["run_enabled"], true, "{seen}");
    assert!(
        watcher["mode"].as_str().unwrap().starts_with("watching"),
        "{seen}"
    );
    assert_eq!(watcher["run_enabled"], false, "{seen}");
    assert_eq!(watcher["kc_enabled"], false, "{seen}");
    let state = lecture.state(&format!("?token={token}"));
    assert_eq!(
        state["readout"]["time"].as_f64(),
        Some(0.0),
        "nothing ran: {state}"
    );
}
