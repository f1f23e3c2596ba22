//! Files dropped on a page: a browser hands over names and bytes, not paths. A capture
//! folder's files, a zip of the folder, and a report that carries its study open as the same
//! study their files on disk give; what cannot be opened says why, naming the file.

mod common;

use std::path::Path;
use std::sync::Arc;

use egui_kittest::Harness;
use hexacal::app::HexacalApp;
use hexacal::measurement::Scheme;
use hexacal::study::{StudyInputs, compute_study};

/// The files of `dir` as a page has them: name and bytes.
fn files_of(dir: &Path) -> Vec<(String, Arc<[u8]>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").path())
        .map(|p| {
            let name = p.file_name().expect("name").to_string_lossy().into_owned();
            (name, Arc::<[u8]>::from(std::fs::read(&p).expect("read")))
        })
        .collect();
    files.sort();
    files
}

/// Steps until a study other than the built-in one is shown (the worker answers off the UI
/// thread); fails on an error.
fn wait_for_new_study(h: &mut Harness<'static, HexacalApp>) {
    let before = h.state().study() as *const _;
    for _ in 0..3000 {
        h.run_steps(1);
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        if !std::ptr::eq(h.state().study() as *const _, before) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("the dropped files never opened");
}

fn identified(study: &hexacal::study::Study, scheme: Scheme) -> Vec<f64> {
    study
        .result(scheme)
        .and_then(|r| r.identification.as_ref())
        .expect("identified")
        .params
        .to_vector()
        .iter()
        .copied()
        .collect()
}

/// A raw-capture folder on disk and the study its path gives.
fn capture_folder(dir: &Path) -> (std::path::PathBuf, hexacal::study::Study) {
    common::hexacal_ok(&["simulate", "--raw-capture", "--out", "raw"], dir);
    let folder = dir.join("raw");
    let study = compute_study(&StudyInputs {
        traces: Some(folder.clone()),
        ..Default::default()
    })
    .expect("the folder's study");
    (folder, study)
}

#[test]
fn a_capture_folders_files_and_its_zip_open_as_the_folder_does() {
    let dir = tempfile::tempdir().expect("tmp");
    let (folder, on_disk) = capture_folder(dir.path());
    let scheme = on_disk.measured.as_ref().expect("measured").scheme;
    let want = identified(&on_disk, scheme);

    // Drops `files` on a new app: the measured study they open is named after `source` and
    // identifies what the folder on disk does.
    let opens_as_on_disk = |files: Vec<(String, Arc<[u8]>)>, source: &str| {
        let mut h = common::app::builtin_window();
        h.state_mut().open_dropped_bytes(files);
        wait_for_new_study(&mut h);
        let m = h
            .state()
            .study()
            .measured
            .clone()
            .expect("a measured study");
        assert!(m.source.contains(source), "{}", m.source);
        assert_eq!(identified(h.state().study(), scheme), want);
    };

    // Every file of the folder dropped at once.
    opens_as_on_disk(files_of(&folder), "dropped");

    // The folder zipped (with its folder inside, as archivers do).
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in files_of(&folder) {
        use std::io::Write as _;
        zip.start_file(format!("raw/{name}"), opts).expect("start");
        zip.write_all(&bytes).expect("write");
    }
    let zipped = zip.finish().expect("finish").into_inner();
    opens_as_on_disk(vec![("run 3.zip".into(), Arc::from(zipped))], "run 3");
}

#[test]
fn a_report_that_carries_its_study_opens_on_it_and_one_that_does_not_says_why() {
    let dir = tempfile::tempdir().expect("tmp");
    // A simulated study on a scenario of its own: its name tells it from the built-in.
    let scenario = dir.path().join("s.toml");
    let text = hexacal::measurement::scenario::BUILTIN_SCENARIO_TOML
        .replace("name = \"default\"", "name = \"dropped-report\"");
    assert!(text.contains("dropped-report"));
    std::fs::write(&scenario, text).expect("write");
    let inputs = StudyInputs {
        scenario: Some(scenario),
        ..Default::default()
    };
    let bundle = hexacal::study::bundle::Bundle::of(&inputs).expect("bundle");
    // The report's data block as the HTML report embeds it.
    let json = serde_json::json!({ "study_bundle": bundle.embedded_json() }).to_string();
    let html = format!(
        "<html><body><script type=\"application/json\" id=\"hexacal-data\">{}</script></body></html>",
        json.replace("</", "<\\/")
    );
    let mut h = common::app::builtin_window();
    h.state_mut()
        .open_dropped_bytes(vec![("report.html".into(), Arc::from(html.into_bytes()))]);
    wait_for_new_study(&mut h);
    assert_eq!(h.state().study().scenario.name, "dropped-report");

    // A measured study's report without its captures cannot be remade: refused, named.
    let (folder, _) = capture_folder(dir.path());
    let measured = hexacal::study::bundle::Bundle::of(&StudyInputs {
        traces: Some(folder),
        ..Default::default()
    })
    .expect("bundle");
    let json = serde_json::json!({ "study_bundle": measured.embedded_json() }).to_string();
    let mut h = common::app::builtin_window();
    h.state_mut()
        .open_dropped_bytes(vec![("big.json".into(), Arc::from(json.into_bytes()))]);
    h.run_steps(2);
    let e = h.state().error().expect("an error").to_string();
    assert!(e.contains("/big.json: "), "{e}");
    assert!(
        e.contains("bytes of measurement are not in the report"),
        "{e}"
    );
}

#[test]
fn dropped_bytes_that_are_no_study_are_refused_naming_the_file() {
    let mut h = common::app::builtin_window();
    h.state_mut().open_dropped_bytes(vec![(
        "broken.zip".into(),
        Arc::from(&b"PK not really"[..]),
    )]);
    h.run_steps(2);
    let e = h.state().error().expect("an error").to_string();
    assert!(e.starts_with("broken.zip: not a readable zip"), "{e}");
    // A capture folder's manifest with a CSV missing: the error names the missing file.
    let dir = tempfile::tempdir().expect("tmp");
    let (folder, _) = capture_folder(dir.path());
    let files: Vec<_> = files_of(&folder)
        .into_iter()
        .filter(|(n, _)| n != "b.csv")
        .collect();
    let mut h = common::app::builtin_window();
    h.state_mut().open_dropped_bytes(files);
    for _ in 0..500 {
        h.run_steps(1);
        if h.state().error().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let e = h.state().error().expect("an error").to_string();
    assert!(e.contains("b.csv"), "{e}");
    assert!(
        h.state().study().measured.is_none(),
        "the study shown stays"
    );
}
