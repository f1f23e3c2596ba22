//! What the app does only in a browser page: the page's title names the study once its first
//! frame is drawn, so that a script (or a tab bar) can tell which study is on screen, and the
//! top bar names the graphics API (WebGPU or WebGL2).

/// The page's title for `study`: `hexacal · machine · plan · scenario` (or the measurement).
#[cfg(any(target_arch = "wasm32", test))]
pub(super) fn title(study: &crate::study::Study) -> String {
    let what = match &study.measured {
        Some(m) => m.source.clone(),
        None => study.scenario.name.clone(),
    };
    format!(
        "hexacal · {} · {} · {what}",
        study.machine.name, study.plan.name
    )
}

/// The graphics API `render_state` draws with, as a user knows it: in a page WebGPU, else
/// WebGL2 (said on the page's console too, for whoever reads it).
pub(super) fn drawn_with(render_state: Option<&eframe::egui_wgpu::RenderState>) -> String {
    let Some(rs) = render_state else {
        return String::new();
    };
    let name = match rs.adapter.get_info().backend {
        wgpu::Backend::BrowserWebGpu => "WebGPU".to_string(),
        wgpu::Backend::Gl if cfg!(target_arch = "wasm32") => "WebGL2".to_string(),
        other => format!("{other:?}"),
    };
    #[cfg(target_arch = "wasm32")]
    web_sys::console::info_1(&format!("hexacal: drawn with {name}").into());
    name
}

/// Sets the page's title to `text` (no page, nothing).
#[cfg(target_arch = "wasm32")]
pub(super) fn set_title(text: &str) {
    if let Some(document) = web_sys::window().and_then(|w| w.document())
        && document.title() != text
    {
        document.set_title(text);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_title_names_machine_plan_and_scenario() {
        let study = crate::study::compute_study(&Default::default()).expect("the built-in study");
        assert_eq!(
            super::title(&study),
            "hexacal · pm600-like · table2 · default"
        );
    }
}
