//! The app in a browser: `web/build.sh`'s site (`target/web`, which `.ci/run` builds before
//! the tests) served on 127.0.0.1 and opened in headless Chromium over the DevTools protocol,
//! once drawing with WebGPU (SwiftShader's adapter) and once with WebGL2 only. The page's
//! title names the study once its first frame is drawn; the picture shows the machine; → steps
//! the iteration; `?demo` runs the demo; a capture folder dropped on it opens; and the folder
//! `hexacal report --web` writes opens on its study. No console error at any point.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::browser::Browser;
use common::serve::Server;

/// Chromium's flags for each way of drawing, with the name the page gives it.
const WEBGPU: (&str, &[&str]) = (
    "WebGPU",
    &[
        "--window-size=1280,800",
        "--enable-unsafe-webgpu",
        "--use-webgpu-adapter=swiftshader",
        "--enable-features=Vulkan",
        "--use-vulkan=swiftshader",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
    ],
);
const WEBGL2: (&str, &[&str]) = (
    "WebGL2",
    &[
        "--window-size=1280,800",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--disable-features=WebGPU",
    ],
);

/// The built site; it must be newer than every source file it was built from.
fn site() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let site = root.join("target/web");
    let wasm = site.join("hexacal-web_bg.wasm");
    let built = std::fs::metadata(&wasm)
        .and_then(|m| m.modified())
        .unwrap_or_else(|_| {
            panic!(
                "{} is missing: build the site with web/build.sh",
                wasm.display()
            )
        });
    let mut newest = (std::time::SystemTime::UNIX_EPOCH, PathBuf::new());
    let mut stack = vec![root.join("src"), root.join("shaders"), root.join("web")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir)
            .expect("read dir")
            .map(|e| e.expect("entry"))
        {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(t) = e.metadata().and_then(|m| m.modified())
                && t > newest.0
            {
                newest = (t, p);
            }
        }
    }
    assert!(
        built >= newest.0,
        "{} is older than {}: rebuild the site with web/build.sh",
        wasm.display(),
        newest.1.display()
    );
    site
}

/// Waits until the page's title satisfies `ok`; the time it took.
fn wait_for_title(b: &mut Browser, ok: impl Fn(&str) -> bool, limit: Duration) -> Duration {
    let started = Instant::now();
    loop {
        let title = b.evaluate("document.title");
        let title = title.as_str().unwrap_or("");
        if ok(title) {
            return started.elapsed();
        }
        assert!(b.problems().is_empty(), "page problems: {:?}", b.problems());
        assert!(
            started.elapsed() < limit,
            "the title was still {title:?} after {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Saves `img` as `name`.png in `$HEXACAL_WEB_SHOTS` when it is set (to look at what the
/// browser drew).
fn keep(img: &image::RgbaImage, name: &str) {
    if let Some(dir) = std::env::var_os("HEXACAL_WEB_SHOTS") {
        let _ = std::fs::create_dir_all(&dir);
        let _ = img.save(Path::new(&dir).join(format!("{name}.png")));
    }
}

/// Pixels where two pictures differ.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 24))
        .count()
}

/// Pixels of the struts' yellow (the machine is drawn, not an empty canvas).
fn strut_yellow(img: &image::RgbaImage) -> usize {
    img.pixels()
        .filter(|p| {
            let [r, g, b, _] = p.0;
            r > 170 && g > 140 && b < 120 && r as i32 - b as i32 > 90
        })
        .count()
}

/// Takes screenshots until one differs from `before` in over `pixels` pixels; that one, a
/// moment later (the frames after a change settle).
fn wait_for_change(
    b: &mut Browser,
    before: &image::RgbaImage,
    pixels: usize,
    what: &str,
) -> image::RgbaImage {
    let started = Instant::now();
    loop {
        let now = b.screenshot();
        let d = differing(before, &now);
        if d > pixels {
            std::thread::sleep(Duration::from_millis(500));
            return b.screenshot();
        }
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "{what}: only {d} pixels changed in 20 s"
        );
        std::thread::sleep(Duration::from_millis(250));
    }
}

/// Opens the built-in study with `(api, flags)` and checks what every way of drawing must do.
fn the_page_works_with((api, flags): (&str, &[&str])) {
    let dir = tempfile::tempdir().expect("tmp");
    let server = Server::start(&site());
    let mut b = Browser::start_with(&dir.path().join("profile"), flags);
    b.call(
        "Target.setDiscoverTargets",
        serde_json::json!({"discover": false}),
    );
    b.open(&server.url(""));
    // The first frame: the title names the study.
    wait_for_title(
        &mut b,
        |t| t == "hexacal · pm600-like · table2 · default",
        Duration::from_secs(30),
    );
    // From the page's navigation, within the 0.1 s the title is polled at.
    let first = b.evaluate("performance.now()").as_f64().unwrap_or(f64::NAN) / 1e3;
    let drawn = b.console("info");
    println!("{api}: first frame {first:.1} s after the page was asked for; {drawn:?}");
    assert!(
        drawn
            .iter()
            .any(|m| m == &format!("hexacal: drawn with {api}")),
        "{api}: the page says {drawn:?}"
    );
    // A frame or two more, then the picture: the machine is there.
    std::thread::sleep(Duration::from_millis(500));
    let start = b.screenshot();
    keep(&start, &format!("{api}-start"));
    let yellow = strut_yellow(&start);
    assert!(yellow > 5_000, "{api}: {yellow} strut pixels");
    // 4 shows Proposed at its last iteration (the app opens on the uncalibrated machine,
    // which has none); ← and → step it: the 3D view's trace and the plots change each time.
    b.evaluate("document.getElementById('hexacal').focus(); true");
    b.press_key("4", "Digit4", 52);
    let proposed = wait_for_change(&mut b, &start, 2_000, "4");
    keep(&proposed, &format!("{api}-proposed"));
    b.press_key("ArrowLeft", "ArrowLeft", 37);
    let back = wait_for_change(&mut b, &proposed, 2_000, "←");
    b.press_key("ArrowRight", "ArrowRight", 39);
    let stepped = wait_for_change(&mut b, &back, 2_000, "→");
    keep(&stepped, &format!("{api}-stepped"));
    assert!(b.problems().is_empty(), "{api}: {:?}", b.problems());

    // `?demo`: the demo's own layout, and it moves.
    b.open(&server.url("?demo"));
    wait_for_title(
        &mut b,
        |t| t.starts_with("hexacal · "),
        Duration::from_secs(30),
    );
    std::thread::sleep(Duration::from_millis(500));
    let demo = b.screenshot();
    keep(&demo, &format!("{api}-demo"));
    assert!(
        differing(&start, &demo) > 50_000,
        "{api}: ?demo looks like the app"
    );
    wait_for_change(&mut b, &demo, 2_000, "the demo");
    assert!(b.problems().is_empty(), "{api}: {:?}", b.problems());
}

#[test]
fn the_page_draws_with_webgpu() {
    the_page_works_with(WEBGPU);
}

#[test]
fn the_page_draws_with_webgl2_only() {
    the_page_works_with(WEBGL2);
}

/// Drops every file of `folder` (served under `drop/`) on the page's canvas, as a person
/// dragging them from a file manager does.
fn drop_files(b: &mut Browser, folder: &Path) {
    let mut names: Vec<String> = std::fs::read_dir(folder)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let script = format!(
        "(async () => {{
            const dt = new DataTransfer();
            for (const n of {names:?}) {{
                const r = await fetch('drop/' + n);
                dt.items.add(new File([await r.blob()], n));
            }}
            const c = document.getElementById('hexacal');
            c.dispatchEvent(new DragEvent('dragover', {{dataTransfer: dt, bubbles: true, cancelable: true}}));
            c.dispatchEvent(new DragEvent('drop', {{dataTransfer: dt, bubbles: true, cancelable: true}}));
            return dt.files.length;
        }})()"
    );
    let n = b.evaluate(&script);
    assert_eq!(n, serde_json::json!(names.len()));
}

#[test]
fn a_dropped_capture_folder_opens_and_a_report_web_folder_opens_on_its_study() {
    let dir = tempfile::tempdir().expect("tmp");
    common::hexacal_ok(&["simulate", "--raw-capture", "--out", "raw"], dir.path());
    // The site with the capture folder beside it, to fetch as a file manager would hand it.
    let served = dir.path().join("served");
    std::fs::create_dir(&served).expect("mkdir");
    for e in std::fs::read_dir(site()).expect("site") {
        let p = e.expect("entry").path();
        std::fs::copy(&p, served.join(p.file_name().expect("name"))).expect("copy");
    }
    std::fs::rename(dir.path().join("raw"), served.join("drop")).expect("move");
    let server = Server::start(&served);
    let mut b = Browser::start_with(&dir.path().join("profile"), WEBGL2.1);
    b.open(&server.url(""));
    wait_for_title(
        &mut b,
        |t| t.ends_with("· default"),
        Duration::from_secs(30),
    );
    let before = b.screenshot();
    drop_files(&mut b, &served.join("drop"));
    let opened = wait_for_title(
        &mut b,
        |t| t.ends_with("Proposed traces in dropped"),
        Duration::from_secs(180),
    );
    println!(
        "a dropped raw-capture folder opened in {:.1} s",
        opened.as_secs_f64()
    );
    std::thread::sleep(Duration::from_millis(500));
    wait_for_change(&mut b, &before, 2_000, "the dropped folder");
    assert!(b.problems().is_empty(), "{:?}", b.problems());
    drop(server);

    // The folder `report --web` writes: the page opens on the measured study it carries.
    common::hexacal_ok(
        &[
            "report",
            "--traces",
            "served/drop",
            "--web",
            "site",
            "--site",
            &site().display().to_string(),
            "--cpu",
        ],
        dir.path(),
    );
    let report_site = dir.path().join("site");
    assert!(report_site.join("report.html").is_file());
    assert!(report_site.join("study/study.toml").is_file());
    let server = Server::start(&report_site);
    b.open(&server.url(""));
    let opened = wait_for_title(
        &mut b,
        |t| t.ends_with("Proposed traces in study/measurement"),
        Duration::from_secs(180),
    );
    println!(
        "report --web's measured study opened in {:.1} s",
        opened.as_secs_f64()
    );
    assert!(b.problems().is_empty(), "{:?}", b.problems());
}

#[test]
fn report_web_refuses_a_folder_in_use_and_a_missing_site_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::create_dir(dir.path().join("used")).expect("mkdir");
    std::fs::write(dir.path().join("used/keep.txt"), "mine").expect("write");
    common::fails_with(
        &["report", "--web", "used"],
        dir.path(),
        &["--web used", "not empty", "nothing was written"],
    );
    assert_eq!(
        std::fs::read_dir(dir.path().join("used"))
            .expect("dir")
            .count(),
        1
    );
    std::fs::create_dir(dir.path().join("nosite")).expect("mkdir");
    common::fails_with(
        &["report", "--web", "out", "--site", "nosite"],
        dir.path(),
        &["no built web app at nosite", "web/build.sh"],
    );
    assert!(!dir.path().join("out").exists());
}
