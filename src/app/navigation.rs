//! Moving through a study: iterations, tests and schemes, the keys, the viewport snapshot, and
//! what animates (playing the iterations, moving round the circle, the demo, the turntable).

use std::time::Duration;

// The browser has no `std::time::Instant`; `web_time` is it on the desktop.
use web_time::Instant;

use egui::Key;

use super::{Command, HexacalApp, viewport};
use crate::measurement::Scheme;
use crate::scene::IterationSel;

impl HexacalApp {
    /// Iterations available for the current scheme.
    pub(super) fn iterations(&self) -> usize {
        self.study
            .results
            .iter()
            .find(|r| r.scheme == self.view.scheme)
            .and_then(|r| r.identification.as_ref())
            .map_or(0, |id| id.iterations())
    }

    /// The iteration shown, as a number.
    /// Whether the shown iteration is the generalised step (weighted by the budget).
    pub(super) fn iteration_is_weighted(&self) -> bool {
        let i = self.iteration();
        self.study
            .results
            .iter()
            .find(|r| r.scheme == self.view.scheme)
            .and_then(|r| r.identification.as_ref())
            .and_then(|id| id.history.get(i))
            .is_some_and(|h| h.weighted)
    }

    pub fn iteration(&self) -> usize {
        match self.view.iteration {
            IterationSel::Last => self.iterations(),
            IterationSel::Index(i) => i.min(self.iterations()),
        }
    }

    pub(super) fn step_iteration(&mut self, delta: i64) {
        let n = self.iterations() as i64;
        let i = (self.iteration() as i64 + delta).clamp(0, n) as usize;
        self.view.iteration = if i as i64 == n {
            IterationSel::Last
        } else {
            IterationSel::Index(i)
        };
    }

    pub(super) fn step_test(&mut self, delta: i64) {
        let tests = self.study.plan.test_names();
        let i = tests.iter().position(|t| *t == self.view.test).unwrap_or(0) as i64;
        let n = tests.len() as i64;
        if n == 0 {
            return;
        }
        let j = (i + delta).rem_euclid(n) as usize;
        self.select_test(&tests[j].clone());
    }

    /// Selects a test and frames it.
    pub fn select_test(&mut self, name: &str) {
        if self.study.plan.resolve(name).is_some() {
            self.view.test = name.to_string();
            self.camera
                .set_target(viewport::focus_of(&self.study, name));
        }
    }

    /// Selects a scheme.
    pub fn select_scheme(&mut self, scheme: Scheme) {
        // Another scheme has other blind directions: the one shown stops.
        if scheme != self.view.scheme {
            self.show_blind(None);
        }
        self.view.scheme = scheme;
    }

    pub(super) fn keyboard(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        // Every press counts: three quick presses within one frame are three steps.
        let pressed = |k: Key| ctx.input(|i| i.num_presses(k));
        let keys = [
            (Key::ArrowLeft, Command::StepIteration(-1)),
            (Key::ArrowRight, Command::StepIteration(1)),
            (Key::ArrowUp, Command::StepTest(-1)),
            (Key::ArrowDown, Command::StepTest(1)),
            (Key::Space, Command::TogglePlay),
            (Key::Num1, Command::SelectScheme(Scheme::Default)),
            (Key::Num2, Command::SelectScheme(Scheme::ConvA)),
            (Key::Num3, Command::SelectScheme(Scheme::ConvB)),
            (Key::Num4, Command::SelectScheme(Scheme::Proposed)),
            (Key::F, Command::Frame),
            (Key::S, Command::SaveSnapshot),
        ];
        for (k, command) in keys {
            for _ in 0..pressed(k) {
                self.push(command.clone());
            }
        }
    }

    pub(super) fn save_viewport_snapshot(&mut self) {
        let name = format!(
            "hexacal-{}-{}-it{}.png",
            self.view.test,
            self.view.scheme.key(),
            self.iteration()
        );
        let path = self.snapshot_dir.join(name);
        match self
            .viewport
            .save_png(&self.study, &self.view, &self.camera.camera(), &path)
        {
            Ok(()) => self.status = format!("saved {}", path.display()),
            Err(e) => self.error = Some(format!("snapshot: {e}")),
        }
    }

    /// Shows the machine moving along direction `direction` of the scheme's
    /// `scene::shown_directions` (`None`: stops).
    pub(super) fn show_blind(&mut self, direction: Option<usize>) {
        self.play.blind = direction.map(|d| (d, Instant::now()));
        if direction.is_none() {
            self.view.blind = None;
        }
    }

    pub(super) fn animate(&mut self, ctx: &egui::Context) {
        let now = Instant::now();
        if self.play.playing && now - self.play.last_step > Duration::from_millis(700) {
            self.play.last_step = now;
            if self.iteration() >= self.iterations() {
                self.play.playing = false;
            } else {
                self.step_iteration(1);
            }
        }
        if self.play.playing_motion {
            let dt = ctx.input(|i| i.stable_dt).min(0.1);
            self.view.angle_deg = (self.view.angle_deg + 60.0 * dt) % 360.0;
        }
        // The demo holds each step still, drawn in full, until the next.
        let still_for = self.demo_tick();
        if let Some((direction, since)) = self.play.blind {
            // Back and forth along the direction once every four seconds, round the circle.
            let t = since.elapsed().as_secs_f32();
            self.view.blind = Some(crate::scene::BlindView {
                direction,
                amount: (t * std::f32::consts::FRAC_PI_2).sin(),
            });
            let dt = ctx.input(|i| i.stable_dt).min(0.1);
            self.view.angle_deg = (self.view.angle_deg + 45.0 * dt) % 360.0;
        }
        if self.play.turntable {
            self.camera.yaw_deg += 12.0 * ctx.input(|i| i.stable_dt).min(0.1);
        }
        // Nothing repaints while a study is computed: a frame on a software rasteriser takes
        // both cores for tens of milliseconds, which the study needs (the worker wakes the
        // window when its answer is ready).
        if self.play.playing
            || self.play.playing_motion
            || self.play.turntable
            || self.play.blind.is_some()
        {
            ctx.request_repaint();
        } else if let Some(wait) = still_for {
            // Still: the full picture once, then nothing until the next move.
            ctx.request_repaint_after(wait);
        }
    }
}
