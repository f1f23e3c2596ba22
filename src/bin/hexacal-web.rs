//! hexacal in a browser: the app started by eframe's web runner on the page's canvas
//! (`<canvas id="hexacal">`), on the built-in study computed in the page. Built for
//! `wasm32-unknown-unknown` by `web/build.sh`.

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
        let study = match hexacal::study::compute_study(&Default::default()) {
            Ok(s) => s,
            Err(e) => {
                web_sys::console::error_1(&format!("hexacal: {e}").into());
                return;
            }
        };
        let started = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(move |cc| {
                    Ok(Box::new(hexacal::app::HexacalApp::new(
                        cc,
                        study,
                        hexacal::app::AppOptions {
                            demo,
                            ..Default::default()
                        },
                    )))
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
