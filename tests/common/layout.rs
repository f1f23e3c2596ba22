//! Reading a window's layout as a person would: which texts are cut off.

/// Every text egui draws that its clip shows only in part, left or right.
pub fn cut_texts(output: &egui::FullOutput) -> Vec<(String, egui::Rect, egui::Rect)> {
    fn walk(
        shape: &egui::Shape,
        clip: egui::Rect,
        out: &mut Vec<(String, egui::Rect, egui::Rect)>,
    ) {
        match shape {
            egui::Shape::Text(t) => {
                // A rotated text (an axis's label) covers its rectangle turned about its origin.
                let local = t.galley.rect;
                let rot = egui::emath::Rot2::from_angle(t.angle);
                let rect = egui::Rect::from_points(
                    &[
                        local.left_top(),
                        local.right_top(),
                        local.left_bottom(),
                        local.right_bottom(),
                    ]
                    .map(|p| t.pos + rot * p.to_vec2()),
                );
                let shown = clip.intersects(rect);
                let sideways = rect.left() < clip.left() - 1.0 || rect.right() > clip.right() + 1.0;
                let rows = rect.top() >= clip.top() - 1.0 && rect.bottom() <= clip.bottom() + 1.0;
                if shown && sideways && rows && !t.galley.text().trim().is_empty() {
                    out.push((t.galley.text().to_string(), rect, clip));
                }
            }
            egui::Shape::Vec(v) => v.iter().for_each(|s| walk(s, clip, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    for c in &output.shapes {
        walk(&c.shape, c.clip_rect, &mut out);
    }
    out
}
