//! hexacal in a browser: the app started by eframe's web runner on the page's canvas
//! (`<canvas id="hexacal">`). The study is the one the page names (a folder beside it, as
//! `hexacal report --web` writes it), else the built-in one, computed in the page. Built for
//! `wasm32-unknown-unknown` by `web/build.sh`.

#[cfg(target_arch = "wasm32")]
mod page {
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen_futures::JsFuture;

    use hexacal::study::StudyInputs;
    use hexacal::study::bundle::{BUNDLE_NAME, Bundle, parse_manifest};

    /// The bytes at `url` (relative to the page); `None` when there is nothing there.
    async fn fetch(url: &str) -> Result<Option<Vec<u8>>, String> {
        let window = web_sys::window().ok_or("no window")?;
        let response = JsFuture::from(window.fetch_with_str(url))
            .await
            .map_err(|e| format!("{url}: {e:?}"))?;
        let response: web_sys::Response = response
            .dyn_into()
            .map_err(|_| format!("{url}: not a response"))?;
        if response.status() == 404 {
            return Ok(None);
        }
        if !response.ok() {
            return Err(format!("{url}: HTTP {}", response.status()));
        }
        let buffer = response
            .array_buffer()
            .map_err(|e| format!("{url}: {e:?}"))?;
        let buffer = JsFuture::from(buffer)
            .await
            .map_err(|e| format!("{url}: {e:?}"))?;
        Ok(Some(js_sys::Uint8Array::new(&buffer).to_vec()))
    }

    /// The inputs of the study the page names (`<meta name="hexacal-study" content="study/">`),
    /// its files fetched and mounted in memory; the built-in study's when it names none.
    pub async fn carried_study() -> Result<StudyInputs, String> {
        let folder = web_sys::window()
            .and_then(|w| w.document())
            .and_then(|d| d.query_selector("meta[name=hexacal-study]").ok().flatten())
            .and_then(|m| m.get_attribute("content"))
            .unwrap_or_default();
        let folder = folder.trim().trim_end_matches('/');
        if folder.is_empty() {
            return Ok(StudyInputs::default());
        }
        let manifest_url = format!("{folder}/{BUNDLE_NAME}");
        let bytes = fetch(&manifest_url)
            .await?
            .ok_or_else(|| format!("{manifest_url}: the study the page names is not there"))?;
        let text =
            String::from_utf8(bytes).map_err(|_| format!("{manifest_url}: not UTF-8 text"))?;
        let manifest = parse_manifest(std::path::Path::new(&manifest_url), &text)
            .map_err(|e| e.to_string())?;
        let mut files = Vec::new();
        for name in &manifest.files {
            let url = format!("{folder}/{name}");
            let bytes = fetch(&url)
                .await?
                .ok_or_else(|| format!("{url}: named in {manifest_url} but not there"))?;
            files.push((name.clone(), bytes));
        }
        let root = Bundle { manifest, files }
            .mount("study")
            .map_err(|e| e.to_string())?;
        hexacal::study::bundle::inputs_of(&root).map_err(|e| e.to_string())
    }
}

#[cfg(target_arch = "wasm32")]
fn main() {
    use wasm_bindgen::JsCast as _;
    wasm_bindgen_futures::spawn_local(async {
        let Some(document) = web_sys::window().and_then(|w| w.document()) else {
            return;
        };
        let Some(canvas) = document
            .get_element_by_id("hexacal")
            .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            web_sys::console::error_1(&"hexacal: the page has no <canvas id=\"hexacal\">".into());
            return;
        };
        // `?demo` in the address starts the customer demo.
        let demo = web_sys::window()
            .and_then(|w| w.location().search().ok())
            .is_some_and(|q| q.trim_start_matches('?').split('&').any(|p| p == "demo"));
        // A study the folder carries that cannot be read or computed is said on the page, over
        // the built-in study.
        let mut problem = None;
        let mut inputs = page::carried_study().await.unwrap_or_else(|e| {
            problem = Some(e);
            Default::default()
        });
        let computing = web_time::Instant::now();
        let study = match hexacal::study::compute_study(&inputs) {
            Ok(s) => s,
            Err(e) => {
                problem = Some(e.to_string());
                inputs = Default::default();
                match hexacal::study::compute_study(&inputs) {
                    Ok(s) => s,
                    Err(e) => {
                        web_sys::console::error_1(&format!("hexacal: {e}").into());
                        return;
                    }
                }
            }
        };
        web_sys::console::info_1(
            &format!(
                "hexacal: study computed in the page in {:.0} ms",
                computing.elapsed().as_secs_f64() * 1e3
            )
            .into(),
        );
        if let Some(p) = &problem {
            web_sys::console::error_1(&format!("hexacal: {p}").into());
        }
        let started = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(move |cc| {
                    let mut app = hexacal::app::HexacalApp::new(
                        cc,
                        study,
                        hexacal::app::AppOptions {
                            demo,
                            inputs,
                            ..Default::default()
                        },
                    );
                    if let Some(p) = problem {
                        app.show_error(p);
                    }
                    Ok(Box::new(app))
                }),
            )
            .await;
        if let Err(e) = started {
            web_sys::console::error_1(&e);
        }
    });
}

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    eprintln!("hexacal-web runs in a browser: build it with web/build.sh");
    std::process::exit(2);
}
