//! How the window looks: fonts, and a style chosen so that a software rasteriser draws as few
//! pixels as it can.

use std::sync::Arc;

/// Square corners on buttons, sliders and selections: a rounded rectangle is tessellated as a
/// fan of long thin triangles, each of which a software rasteriser walks block by block, so a
/// rounded button costs several times its area every frame; a square one about its area.
pub(crate) fn square_widgets(ctx: &egui::Context) {
    ctx.global_style_mut(|style| {
        let w = &mut style.visuals.widgets;
        for v in [
            &mut w.noninteractive,
            &mut w.inactive,
            &mut w.hovered,
            &mut w.active,
            &mut w.open,
        ] {
            v.corner_radius = egui::CornerRadius::ZERO;
        }
        // Solid scroll bars: a floating one fades in and out under the pointer, and every
        // frame of that fade is a full repaint, which takes the cores from a study being
        // recomputed.
        style.spacing.scroll = egui::style::ScrollStyle::solid();
    });
}

/// DejaVu Sans after egui's own fonts: it has the µ, arrows, sub- and superscripts the
/// labels use, and the snapshots use it too.
pub(crate) fn install_fonts(ctx: &egui::Context) {
    let mut fonts = egui::FontDefinitions::default();
    fonts.font_data.insert(
        "dejavu".into(),
        Arc::new(egui::FontData::from_static(crate::render::FONT)),
    );
    for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
        fonts
            .families
            .entry(family)
            .or_default()
            .push("dejavu".into());
    }
    ctx.set_fonts(fonts);
}

/// A side or top panel without a fill: the window is cleared with the panel colour instead
/// (see `clear_color`), which a software rasteriser does almost for free, while a fill is
/// shaded pixel by pixel.
pub(crate) fn panel_frame(style: &egui::Style) -> egui::Frame {
    egui::Frame::side_top_panel(style).fill(egui::Color32::TRANSPARENT)
}
