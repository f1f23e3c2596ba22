//! The customer demo: a layout of its own (the 3D view and the polar plot large; no panel,
//! editor or telemetry) playing [`crate::report::demo::story`]: each step a still picture drawn
//! in full, its caption with the study's own figures, looping. Any key or click gives back the
//! user's own view, camera and layout.

use std::sync::Arc;
use std::time::Duration;

// The browser has no `std::time::Instant`; `web_time` is it on the desktop.
use web_time::Instant;

use super::{HexacalApp, PlotTab, viewport};
use crate::report::demo::{step_at, story};

impl HexacalApp {
    /// Starts the demo, keeping the user's view and camera to give back.
    pub(super) fn start_demo(&mut self) {
        self.play.demo = true;
        self.play.demo_started = Instant::now();
        self.play.demo_saved = Some((self.view.clone(), self.camera));
    }

    /// Stops the demo and gives back the test, scheme, iteration and camera from before it.
    pub(super) fn stop_demo(&mut self) {
        self.play.demo = false;
        self.play.demo_step = None;
        self.play.demo_story = None;
        self.view.caption = None;
        if let Some((view, camera)) = self.play.demo_saved.take() {
            self.view = view;
            self.camera = camera;
        }
    }

    /// Puts the view on the story's step for now; returns how long it holds from now.
    pub(super) fn demo_tick(&mut self) -> Option<Duration> {
        if !self.play.demo {
            return None;
        }
        if self.play.demo_saved.is_none() {
            // Started from the command line: the user's view is the one the window opened on.
            self.play.demo_saved = Some((self.view.clone(), self.camera));
        }
        // The story's figures are every scheme's: it starts once they are computed.
        if self.play.demo_story.is_none() && self.study.is_complete() {
            self.play.demo_story = Some(Arc::new(story(&self.study)));
            self.play.demo_started = Instant::now();
        }
        let Some(steps) = self.play.demo_story.clone() else {
            self.view.caption = Some(vec!["computing the four schemes…".into()]);
            return Some(Duration::from_millis(250));
        };
        let t = self.play.demo_started.elapsed().as_secs_f32();
        let (k, step, left) = step_at(&steps, t)?;
        if step.test != self.view.test {
            self.view.test = step.test.clone();
            self.camera
                .set_target(viewport::focus_of(&self.study, &step.test));
        }
        self.view.scheme = step.scheme;
        self.view.iteration = step.iteration;
        self.view.caption = Some(step.caption.clone());
        self.view.blind = None;
        self.view.plan = None;
        self.play.demo_step = Some(k);
        Some(Duration::from_secs_f32(left.max(0.02)))
    }

    /// Any key or click (but the one that started it) stops the demo.
    pub(super) fn demo_stops_on_input(&mut self, ctx: &egui::Context) {
        if !self.play.demo {
            return;
        }
        let asked = ctx.input(|i| {
            i.events.iter().any(|e| {
                matches!(
                    e,
                    egui::Event::Key { pressed: true, .. }
                        | egui::Event::PointerButton { pressed: true, .. }
                )
            })
        });
        if asked {
            self.stop_demo();
        }
    }

    /// The demo's layout: a line at the top, the polar plot large at the right (at the test's
    /// one scale, so that it shrinks step by step), the 3D view.
    pub(super) fn demo_layout(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("demo top")
            .frame(super::style::panel_frame(ui.style()))
            .show_separator_line(false)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.heading("hexacal");
                    ui.label(format!(
                        "{} · kinematic calibration by circular tests",
                        self.study.machine.name
                    ));
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        if ui.button("Stop demo").clicked() {
                            self.stop_demo();
                        }
                        ui.weak("any key or click returns to your view");
                    });
                });
            });
        let width = (ui.ctx().content_rect().width() * 0.4).clamp(380.0, 900.0);
        egui::Panel::right("demo plot")
            .frame(super::style::panel_frame(ui.style()))
            .show_separator_line(false)
            .resizable(false)
            .exact_size(width)
            .show(ui, |ui| self.demo_plot(ui));
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE.inner_margin(4.0))
            .show(ui, |ui| viewport::show(self, ui));
    }

    /// The polar plot as the demo shows it: no control, at one scale, the jig test alone. The
    /// user's own settings are kept and given back.
    fn demo_plot(&mut self, ui: &mut egui::Ui) {
        let kept = (
            self.interactive,
            self.polar_schemes,
            self.polar_calibration,
            self.polar_one_scale,
            self.polar_division_um,
        );
        self.interactive = false;
        self.polar_schemes = false;
        self.polar_calibration = false;
        self.polar_one_scale = true;
        self.polar_division_um = None;
        super::tabs::show_tab(self, ui, PlotTab::Polar);
        (
            self.interactive,
            self.polar_schemes,
            self.polar_calibration,
            self.polar_one_scale,
            self.polar_division_um,
        ) = kept;
    }
}
