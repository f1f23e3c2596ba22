//! The machine history of the study's machine: one parameter's trend over its calibrations with
//! ±σ bars, the records as a table (a record's measurement opens with one click), and *Record*
//! for the measured study on screen. The history is a file the desktop keeps (`--history`,
//! else the platform's data folder); a page has none.

use crate::app::HexacalApp;
use crate::history::Record;

/// What the tab shows: the machine's records as last read, and the parameter plotted.
// A page has no history file: the tab only says so there.
#[cfg_attr(target_arch = "wasm32", allow(dead_code))]
#[derive(Default)]
pub(in crate::app) struct HistoryView {
    /// The records of a machine (its name), oldest first (`None`: to be read).
    records: Option<(String, Result<Vec<Record>, String>)>,
    /// The parameter whose trend is plotted.
    parameter: String,
    /// The serial and note a new record is made with.
    serial: String,
    note: String,
}

impl HistoryView {
    /// Reads the records again at the next frame the tab is shown.
    pub(in crate::app) fn stale(&mut self) {
        self.records = None;
    }
}

pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
    #[cfg(target_arch = "wasm32")]
    {
        ui.label("The machine history is a file the desktop app keeps; a page has none.");
        let _ = app;
    }
    #[cfg(not(target_arch = "wasm32"))]
    desktop::show(app, ui);
}

#[cfg(not(target_arch = "wasm32"))]
mod desktop {
    use egui_plot::{Line, Points};

    use super::super::axes::{Mark, legend_row};
    use super::super::plot;
    use super::*;
    use crate::history::trend;
    /// The plotted parameter's points: (record order, value, σ, label).
    fn points_of(records: &[Record], parameter: &str) -> Vec<(f64, f64, f64, String)> {
        trend(records)
            .into_iter()
            .find(|s| s.name == parameter)
            .map(|s| {
                s.points
                    .into_iter()
                    .enumerate()
                    .map(|(i, (id, date, v, sd))| (i as f64 + 1.0, v, sd, format!("{id} · {date}")))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Whether `name` is an identified parameter (`dL1` … `dQ6.z`) rather than a figure.
    fn is_parameter(name: &str) -> bool {
        name.starts_with("dL") || name.starts_with("dQ")
    }

    /// The unit written after a value of `name`: µm for a parameter and a `…_um` figure.
    fn unit(name: &str) -> &'static str {
        if is_parameter(name) || name.ends_with("_um") {
            " µm"
        } else {
            ""
        }
    }

    fn trend_plot(ui: &mut egui::Ui, records: &[Record], parameter: &str) {
        let colour = egui::Color32::from_rgb(40, 90, 200);
        let what = if is_parameter(parameter) {
            format!("{parameter}, identified")
        } else {
            parameter.to_string()
        };
        let mut legend = vec![(Mark::Dot, colour, what.clone())];
        // A figure is recorded without a σ.
        if is_parameter(parameter) {
            legend.push((Mark::Line, colour, "± 1σ".into()));
        }
        legend_row(ui, &legend);
        let pts = points_of(records, parameter);
        plot("history")
            .x_axis_label("record, oldest first")
            .x_grid_spacer(super::super::axes::integers_x)
            .y_axis_label(format!(
                "{}{}",
                parameter.trim_end_matches("_um"),
                unit(parameter).replace(' ', ", ")
            ))
            .height(ui.available_height().clamp(160.0, 320.0))
            // Half a calibration of room either side, so that the end points' bars are not cut.
            .include_x(0.5)
            .include_x(pts.len() as f64 + 0.5)
            .show(ui, |plot| {
                for (x, v, sd, _) in &pts {
                    if sd.is_finite() {
                        plot.line(
                            Line::new("± 1σ", vec![[*x, v - sd], [*x, v + sd]])
                                .color(colour)
                                .width(2.0),
                        );
                    }
                }
                plot.line(
                    Line::new(
                        parameter.to_string(),
                        pts.iter().map(|(x, v, _, _)| [*x, *v]).collect::<Vec<_>>(),
                    )
                    .color(colour.gamma_multiply(0.5))
                    .width(1.0),
                );
                plot.points(
                    Points::new(
                        what,
                        pts.iter().map(|(x, v, _, _)| [*x, *v]).collect::<Vec<_>>(),
                    )
                    .radius(4.0)
                    .color(colour),
                );
            });
    }

    use crate::history::sqlite::SqliteStore;
    use crate::history::{Added, NewRecord, Store};

    pub(super) fn show(app: &mut HexacalApp, ui: &mut egui::Ui) {
        let Some(path) = app.history_file() else {
            ui.label("No data folder is known for this user: start the app with --history FILE.");
            return;
        };
        ui.label(format!(
            "The history of {} in {}: every calibration recorded, its parameters with their σ.",
            app.study.machine.name,
            path.display()
        ));
        record_row(app, ui, &path);
        let machine = app.study.machine.name.clone();
        let view = &mut app.history;
        if view.records.as_ref().is_none_or(|(m, _)| *m != machine) {
            view.records = Some((machine.clone(), read(&path, &machine)));
        }
        let records = match &view.records {
            Some((_, Ok(r))) => r.clone(),
            Some((_, Err(e))) => {
                ui.colored_label(egui::Color32::from_rgb(190, 30, 30), e);
                return;
            }
            None => return,
        };
        if records.is_empty() {
            ui.label("No record of this machine yet: open its measurement and press Record, or calibrate --record.");
            return;
        }
        // The parameters first, then every figure (a verification's included).
        let names: Vec<String> = trend(&records).into_iter().map(|s| s.name).collect();
        if !names.contains(&view.parameter) {
            view.parameter = names.first().cloned().unwrap_or_default();
        }
        ui.horizontal(|ui| {
            ui.label("parameter or figure");
            egui::ComboBox::from_id_salt("history parameter")
                .selected_text(&view.parameter)
                .show_ui(ui, |ui| {
                    for n in &names {
                        ui.selectable_value(&mut view.parameter, n.clone(), n);
                    }
                });
        });
        let parameter = view.parameter.clone();
        // The records first (what is clicked), in a box of their own, then the trend.
        egui::ScrollArea::vertical()
            .max_height(180.0)
            .id_salt("history table")
            .show(ui, |ui| table(app, ui, &records, &parameter));
        trend_plot(ui, &records, &parameter);
    }

    fn read(path: &std::path::Path, machine: &str) -> Result<Vec<Record>, String> {
        if !path.exists() {
            return Ok(Vec::new());
        }
        SqliteStore::open_existing(path)
            .and_then(|s| s.list(Some(machine)))
            .map_err(|e| e.to_string())
    }

    /// *Record* for the measured study on screen, with its serial and note.
    fn record_row(app: &mut HexacalApp, ui: &mut egui::Ui, path: &std::path::Path) {
        let record = to_record(app);
        ui.horizontal(|ui| {
            ui.label("serial");
            ui.add(egui::TextEdit::singleline(&mut app.history.serial).desired_width(90.0));
            ui.label("note");
            ui.add(egui::TextEdit::singleline(&mut app.history.note).desired_width(160.0));
            let why = record.as_ref().err().cloned().unwrap_or_default();
            let clicked = ui
                .add_enabled(record.is_ok(), egui::Button::new("Record"))
                .on_disabled_hover_text(why)
                .on_hover_text("keep this calibration in the machine history")
                .clicked();
            if let (true, Ok(mut r)) = (clicked, record) {
                r.serial = app.history.serial.trim().to_string();
                r.note = app.history.note.trim().to_string();
                let added = SqliteStore::open(path).and_then(|mut s| s.add(&r));
                match added {
                    Ok(Added::New(id)) => {
                        app.status = format!("recorded as {id} in {}", path.display())
                    }
                    Ok(Added::AlreadyRecorded(id)) => {
                        app.status = format!("already recorded as {id} (the same data)")
                    }
                    Err(e) => app.error = Some(e.to_string()),
                }
                app.history.stale();
            }
        });
    }

    /// The record of the study on screen: a measured study's identification and its data.
    fn to_record(app: &HexacalApp) -> Result<NewRecord, String> {
        let m = app.study.measured.as_ref().ok_or(
            "a simulated study is no calibration of a machine: open a measurement to record it",
        )?;
        let id = app
            .study
            .result(m.scheme)
            .and_then(|r| r.identification.as_ref())
            .ok_or("the measured scheme has no identification")?;
        let folder = app
            .inputs
            .traces
            .as_ref()
            .ok_or("the measurement's folder is not known")?;
        crate::history::calibration_record(
            &app.study.machine.name,
            &app.study.plan.name,
            m.scheme,
            id,
            Some(m.validation.rms_um),
            folder,
        )
        .map_err(|e| e.to_string())
    }

    /// The records, newest first, each with the plotted parameter and *Open*.
    fn table(app: &mut HexacalApp, ui: &mut egui::Ui, records: &[Record], parameter: &str) {
        let mut open = None;
        // Open first: the row may be wider than the panel, its note cut at the edge.
        egui::Grid::new("history records")
            .striped(true)
            .show(ui, |ui| {
                for h in ["", "id", "date", "kind", parameter, "serial", "note"] {
                    ui.strong(h);
                }
                ui.end_row();
                for r in records.iter().rev() {
                    if ui
                        .small_button("Open")
                        .on_hover_text("open this record's measurement, if its files are unchanged")
                        .clicked()
                    {
                        open = Some(r.clone());
                    }
                    ui.label(r.id.to_string()).on_hover_text(format!(
                        "{} of {}",
                        r.data.kind.as_str(),
                        r.data.scheme
                    ));
                    ui.label(&r.data.date);
                    ui.label(r.data.kind.as_str())
                        .on_hover_text(crate::history::compensation_note(records, r));
                    match r.data.parameters.iter().find(|p| p.name == parameter) {
                        Some(p) if p.std_um.is_finite() => {
                            ui.label(format!("{:.1} ± {:.1} µm", p.value_um, p.std_um))
                        }
                        Some(p) => ui.label(format!("{:.1} µm", p.value_um)),
                        None => match r.data.figures.iter().find(|(n, _)| n == parameter) {
                            Some((n, v)) => ui.label(format!("{v:.2}{}", unit(n))),
                            None => ui.label("—"),
                        },
                    };
                    ui.label(&r.data.serial);
                    ui.label(&r.data.note);
                    ui.end_row();
                }
            });
        if let Some(r) = open {
            match crate::history::measurement_folder(&r) {
                Ok(folder) => app.open_measurement(folder),
                Err(e) => app.error = Some(e),
            }
        }
    }
}
