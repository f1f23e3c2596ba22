//! The Plan designer tab's design (a fraction of a second, so made in the pass), its saving and
//! what the 3D view draws of it.

use std::sync::Arc;

use super::HexacalApp;

impl HexacalApp {
    /// Designs a plan of `design_tests` tests for the selected scheme (Proposed when Default is
    /// selected) on the study's machine and jig: a fraction of a second, so in the pass.
    pub(super) fn run_design(&mut self) {
        match crate::study::design::design_for_study(
            &self.study,
            self.design_tests,
            self.view.scheme,
            self.design_criterion,
        ) {
            Ok(d) => {
                self.status = format!("designed {} tests for {}", d.chosen.len(), d.scheme.label());
                self.set_design(Arc::new(d));
            }
            Err(e) => self.error = Some(format!("plan design: {e}")),
        }
    }

    /// Writes the designed plan to `path` (never over a file).
    pub(super) fn save_design(&mut self, path: &std::path::Path) {
        let Some(d) = &self.design else { return };
        if path.exists() {
            self.error = Some(format!("{}: file exists; not overwritten", path.display()));
            return;
        }
        match crate::study::design::design_toml(d)
            .and_then(|t| std::fs::write(path, t).map_err(|e| format!("{}: {e}", path.display())))
        {
            Ok(()) => self.status = format!("saved the designed plan to {}", path.display()),
            Err(e) => self.error = Some(format!("plan: {e}")),
        }
    }

    /// Shows this design in the Plan tab (as `hexacal plot plan` does).
    pub fn set_design(&mut self, d: Arc<crate::study::design::Design>) {
        self.design_overlay = Some(Arc::new(crate::scene::overlay_of(&d.plan, &d.candidates)));
        self.design = Some(d);
    }
}
