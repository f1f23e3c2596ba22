//! A real window under Xvfb: the binary starts, renders frames, saves a screenshot on request
//! and exits cleanly. Needs `Xvfb` (CI installs it); without it this test fails.
//!
//! Each test starts its own X server with `-displayfd`: the server picks a free display itself
//! and says which, so tests run side by side never race for one (as `xvfb-run -a` did, which
//! probes for a free number and then starts the server: two calls could pick the same).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// An Xvfb server of this test's own, ended when dropped.
struct XServer {
    child: Child,
    display: String,
}

impl XServer {
    /// A server that accepts connections: one that does not within a few seconds (seen once
    /// in CI, under load: the app then found no X server) is ended and another started.
    fn start() -> Self {
        for _ in 0..3 {
            let server = Self::spawn();
            if server.accepts_connections() {
                return server;
            }
        }
        panic!("no Xvfb server accepted a connection in three tries");
    }

    /// Whether the server's socket takes a connection within 5 s.
    fn accepts_connections(&self) -> bool {
        let socket = format!("/tmp/.X11-unix/X{}", &self.display[1..]);
        let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
        while std::time::Instant::now() < until {
            if std::os::unix::net::UnixStream::connect(&socket).is_ok() {
                return true;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        false
    }

    fn spawn() -> Self {
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1400x900x24",
                "-nolisten",
                "tcp",
                // The probe above is a client that leaves: no server reset after it.
                "-noreset",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb is needed for the window test (apt-get install xvfb)");
        let mut line = String::new();
        let stdout = child.stdout.take().expect("Xvfb's stdout");
        BufReader::new(stdout)
            .read_line(&mut line)
            .expect("Xvfb's display number");
        let number = line.trim();
        assert!(
            !number.is_empty() && number.chars().all(|c| c.is_ascii_digit()),
            "Xvfb gave no display number: {line:?}"
        );
        Self {
            display: format!(":{number}"),
            child,
        }
    }
}

impl Drop for XServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs `hexacal app <args> --screenshot <dir>/<name>` under Xvfb; asserts a clean exit and
/// returns the screenshot's path and what the app wrote on stderr.
fn app_under_xvfb(dir: &Path, name: &str, args: &[&str]) -> (PathBuf, String) {
    app_under_xvfb_logging(dir, name, args, "error")
}

/// [`app_under_xvfb`] with the log filter `log`.
fn app_under_xvfb_logging(dir: &Path, name: &str, args: &[&str], log: &str) -> (PathBuf, String) {
    let server = XServer::start();
    let shot = dir.join(name);
    let run = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .arg("app")
        .args(args)
        .arg("--screenshot")
        .arg(&shot)
        .env("HEXACAL_LOG", log)
        .env("DISPLAY", &server.display)
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(dir)
        .output()
        .expect("run the app");
    drop(server);
    let err = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(run.status.success(), "exit {:?}: {err}", run.status.code());
    (shot, err)
}

#[test]
fn the_app_opens_a_window_renders_and_saves_a_screenshot() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (shot, err) = app_under_xvfb(dir.path(), "window.png", &["--frames", "10"]);
    assert!(err.contains("saved a screenshot"), "{err}");
    let image = image::open(&shot).expect("screenshot png").to_rgba8();
    assert!(
        image.width() >= 1000 && image.height() >= 600,
        "{:?}",
        image.dimensions()
    );
    // Not a blank window: many distinct colours (the 3D view, panels and plots).
    let mut colours: Vec<u32> = image
        .pixels()
        .step_by(97)
        .map(|p| u32::from_le_bytes(p.0))
        .collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 200, "only {} colours", colours.len());
}

#[test]
fn a_broken_file_given_at_start_is_reported_before_any_window() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\nbase_joints_mm = [[1, 2]]\n").expect("write");
    let run = Command::new(env!("CARGO_BIN_EXE_hexacal"))
        .args(["app", "--machine"])
        .arg(&bad)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("bad.toml"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn orbiting_logs_its_frame_times() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (shot, err) = app_under_xvfb(dir.path(), "orbit.png", &["--orbit", "--frames", "20"]);
    // The figure docs/performance.md reports: a median and a 90th percentile of measured frames.
    let median: f64 = err
        .split("median ")
        .nth(1)
        .and_then(|rest| rest.split(" ms").next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no median frame time in: {err}"));
    assert!(median.is_finite() && median > 0.0, "{err}");
    assert!(err.contains("90th percentile"), "{err}");
    assert!(shot.exists());
}

/// Xvfb runs no window manager, so nothing gives the window the keyboard focus: the app takes
/// it (checked with the X server), or the keys a new user presses would go nowhere.
#[test]
fn on_a_bare_x_server_the_window_takes_the_keyboard_focus() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (_, err) = app_under_xvfb_logging(
        dir.path(),
        "focus.png",
        &["--frames", "10"],
        "error,hexacal=info",
    );
    assert!(err.contains("the window took it"), "{err}");
}
