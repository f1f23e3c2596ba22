//! A headless Chromium driven over the DevTools protocol, for the tests that open hexacal's
//! pages in a real browser. Without Chromium a test using it fails: `.ci/run` installs it.

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use base64::Engine as _;
use serde_json::{Value, json};
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// A headless Chromium, ended (by its own handle) when dropped.
pub struct Browser {
    child: Child,
    ws: WebSocket<MaybeTlsStream<TcpStream>>,
    next_id: u64,
    pub session: Option<String>,
    /// Every event received so far.
    pub events: Vec<Value>,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Browser {
    /// A browser with no GPU at all (documents, print).
    pub fn start(profile: &Path) -> Self {
        Self::start_with(profile, &["--disable-gpu"])
    }

    /// A browser with `flags` besides the headless ones (which graphics it offers a page).
    pub fn start_with(profile: &Path, flags: &[&str]) -> Self {
        let mut child = Command::new("chromium")
            .args([
                "--headless",
                "--no-sandbox",
                "--no-first-run",
                "--remote-debugging-port=0",
                "--remote-allow-origins=*",
            ])
            .args(flags)
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("about:blank")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("chromium must be installed (Debian's `chromium`; .ci/run installs it)");
        let stderr = child.stderr.take().expect("stderr");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(url) = line.split("DevTools listening on ").nth(1) {
                    let _ = tx.send(url.trim().to_string());
                }
            }
        });
        let url = rx
            .recv_timeout(Duration::from_secs(60))
            .expect("chromium printed no DevTools address within 60 s");
        let (ws, _) = tungstenite::connect(url.as_str()).expect("connecting to DevTools");
        if let MaybeTlsStream::Plain(s) = ws.get_ref() {
            s.set_read_timeout(Some(Duration::from_secs(60)))
                .expect("read timeout");
        }
        Self {
            child,
            ws,
            next_id: 1,
            session: None,
            events: Vec::new(),
        }
    }

    /// Sends a command (to the attached page, once there is one) and waits for its answer,
    /// keeping the events that arrive meanwhile.
    pub fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = &self.session {
            msg["sessionId"] = json!(s);
        }
        self.ws
            .send(Message::text(msg.to_string()))
            .expect("sending to DevTools");
        loop {
            let reply: Value = self.read();
            if reply["id"] == json!(id) {
                assert!(
                    reply.get("error").is_none(),
                    "{method} failed: {}",
                    reply["error"]
                );
                return reply["result"].clone();
            }
            self.events.push(reply);
        }
    }

    fn read(&mut self) -> Value {
        loop {
            match self.ws.read().expect("reading from DevTools") {
                Message::Text(t) => return serde_json::from_str(t.as_str()).expect("JSON"),
                Message::Close(_) => panic!("DevTools closed the connection"),
                _ => continue,
            }
        }
    }

    /// Waits for an event named `method`.
    pub fn wait_for(&mut self, method: &str, timeout: Duration) {
        let started = Instant::now();
        if self.events.iter().any(|e| e["method"] == json!(method)) {
            return;
        }
        while started.elapsed() < timeout {
            let e = self.read();
            let found = e["method"] == json!(method);
            self.events.push(e);
            if found {
                return;
            }
        }
        panic!("no {method} within {timeout:?}");
    }

    pub fn evaluate(&mut self, expression: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({"expression": expression, "returnByValue": true, "awaitPromise": true}),
        );
        assert!(
            r.get("exceptionDetails").is_none(),
            "{expression}: {}",
            r["exceptionDetails"]
        );
        r["result"]["value"].clone()
    }

    /// Opens `url` in a new page, attached, with its runtime and log events on, and waits for
    /// its load event.
    pub fn open(&mut self, url: &str) {
        let target = self.call("Target.createTarget", json!({"url": "about:blank"}));
        let attached = self.call(
            "Target.attachToTarget",
            json!({"targetId": target["targetId"], "flatten": true}),
        );
        self.session = attached["sessionId"].as_str().map(str::to_string);
        self.call("Page.enable", json!({}));
        self.call("Runtime.enable", json!({}));
        self.call("Log.enable", json!({}));
        self.call("Page.navigate", json!({"url": url}));
        self.wait_for("Page.loadEventFired", Duration::from_secs(60));
    }

    /// The page printed to PDF at its CSS page size, as a person's Print would.
    pub fn print_pdf(&mut self) -> Vec<u8> {
        let pdf = self.call(
            "Page.printToPDF",
            json!({"preferCSSPageSize": true, "printBackground": true}),
        );
        base64::engine::general_purpose::STANDARD
            .decode(pdf["data"].as_str().expect("data"))
            .expect("base64")
    }

    /// The page as it is on screen, PNG decoded.
    pub fn screenshot(&mut self) -> image::RgbaImage {
        let shot = self.call("Page.captureScreenshot", json!({"format": "png"}));
        let png = base64::engine::general_purpose::STANDARD
            .decode(shot["data"].as_str().expect("data"))
            .expect("base64");
        image::load_from_memory(&png).expect("PNG").to_rgba8()
    }

    /// Presses and releases a key: its DOM `key` and `code` (`"4"`, `"Digit4"`) and key code.
    pub fn press_key(&mut self, key: &str, code: &str, key_code: u32) {
        for kind in ["rawKeyDown", "keyUp"] {
            self.call(
                "Input.dispatchKeyEvent",
                json!({"type": kind, "key": key, "code": code, "windowsVirtualKeyCode": key_code}),
            );
        }
    }

    /// The text of every console message of `level` (`log`, `info`, `error`, …) so far.
    pub fn console(&self, level: &str) -> Vec<String> {
        self.events
            .iter()
            .filter(|e| {
                e["method"] == json!("Runtime.consoleAPICalled")
                    && e["params"]["type"] == json!(level)
            })
            .map(|e| {
                e["params"]["args"]
                    .as_array()
                    .map(|a| {
                        a.iter()
                            .map(|v| v["value"].as_str().unwrap_or("").to_string())
                            .collect::<Vec<_>>()
                            .join(" ")
                    })
                    .unwrap_or_default()
            })
            .collect()
    }

    /// The console errors and exceptions the page raised so far.
    pub fn problems(&self) -> Vec<&Value> {
        self.events
            .iter()
            .filter(|e| {
                let m = e["method"].as_str().unwrap_or("");
                m == "Runtime.exceptionThrown"
                    || (m == "Runtime.consoleAPICalled" && e["params"]["type"] == json!("error"))
                    || (m == "Log.entryAdded" && e["params"]["entry"]["level"] == json!("error"))
            })
            .collect()
    }
}
