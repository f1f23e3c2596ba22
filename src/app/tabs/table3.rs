//! Table III: every position, the mean and the maximum, per scheme, beside the paper's values,
//! the best of each row marked (ties all marked), from [`crate::report::table3`].

use egui::{Color32, RichText};

use crate::app::HexacalApp;
use crate::report::fmt_1m;

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    let table = crate::report::table3(&app.study);
    ui.label("Table III after each scheme's calibration: this study | the paper (µm); ★ best of the row.");
    ui.label(RichText::new(table.note()).small());
    super::long_table(app.interactive, ui, "table3", |ui| {
        for section in &table.sections {
            ui.strong(section.title);
            egui::Grid::new(section.key).show(ui, |ui| {
                ui.label("pos");
                for (col, s) in table.schemes.iter().enumerate() {
                    let text = RichText::new(table.heading(col));
                    ui.label(if *s == app.view.scheme {
                        text.strong().underline()
                    } else {
                        text
                    });
                }
                ui.end_row();
                for row in section.rows.iter().chain([&section.mean, &section.max]) {
                    ui.label(&row.label);
                    for (s, c) in table.schemes.iter().zip(&row.cells) {
                        let ours = c.value_um.map_or("—".into(), fmt_1m);
                        let theirs = c.paper_um.map_or("—".into(), fmt_1m);
                        let mut text = if c.best {
                            RichText::new(format!("★ {ours} | {theirs}"))
                                .color(Color32::from_rgb(40, 160, 60))
                                .strong()
                        } else {
                            RichText::new(format!("{ours} | {theirs}"))
                        };
                        if *s == app.view.scheme {
                            text = text.underline();
                        }
                        ui.label(text);
                    }
                    ui.end_row();
                }
            });
        }
    });
}
