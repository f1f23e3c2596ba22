//! The app's window in a test harness: the eframe app at 1280×800, drawn with wgpu (lavapipe
//! where there is no GPU), as every app test opens it.

use egui_kittest::Harness;
use hexacal::app::{AppOptions, HexacalApp};
use hexacal::study::Study;

/// The window on `study` started with `options`, after its first frames.
pub fn window(study: Study, options: AppOptions) -> Harness<'static, HexacalApp> {
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .wgpu()
        .build_eframe(move |cc| HexacalApp::new(cc, study, options));
    h.run_steps(3);
    h
}

/// The window on the built-in study.
pub fn builtin_window() -> Harness<'static, HexacalApp> {
    window(super::builtin_study().clone(), AppOptions::default())
}
