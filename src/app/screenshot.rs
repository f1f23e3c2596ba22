//! `--screenshot FILE --frames N`: render N frames, log the frame times, save the window and
//! close it (what the window test and the frame-time figures use).

use super::HexacalApp;

impl HexacalApp {
    pub(super) fn screenshot_flow(&mut self, ctx: &egui::Context) {
        let Some(path) = self.options.screenshot.clone() else {
            return;
        };
        if !self.screenshot_requested && self.frames >= self.options.screenshot_after {
            self.screenshot_requested = true;
            let q = |p| self.frame_times.quantile(p).unwrap_or(f32::NAN);
            eprintln!(
                "hexacal: {} frames; frame time over the last {}: median {:.1} ms, 90th \
                 percentile {:.1} ms; 3D view recorded in {:.1} ms",
                self.frames,
                self.frame_times.len(),
                q(0.5),
                q(0.9),
                self.viewport.draw_ms
            );
            let closer = ctx.clone();
            let callback = egui::ScreenshotCallback::new(move |image| {
                let [w, h] = image.size;
                let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
                let result = image::RgbaImage::from_raw(w as u32, h as u32, bytes)
                    .ok_or_else(|| "screenshot size mismatch".to_string())
                    .and_then(|img| {
                        crate::snapshot::write_png(&img, &path).map_err(|e| e.to_string())
                    });
                match result {
                    Ok(()) => eprintln!(
                        "hexacal: saved a screenshot of the window to {}",
                        path.display()
                    ),
                    Err(e) => eprintln!("hexacal: screenshot failed: {e}"),
                }
                closer.send_viewport_cmd(egui::ViewportCommand::Close);
            });
            ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(callback));
        }
        ctx.request_repaint();
    }
}
