//! What the views derive from the study (the scene, the selected test's trajectories, the
//! polar plot's one scale, every scheme's jig test, the ranked diagnostics), each kept until
//! the study or the part of the view it depends on changes.

use std::sync::Arc;

use super::{DIRECTIONS, DirectionTraces, HexacalApp, TestSummary};
use crate::evaluation::workspace::WorkspaceMap;
use crate::measurement::Scheme;
use crate::measurement::plan::Direction;
use crate::scene::{self, IterationSel, ViewState};

/// What is derived from the study, kept until the study or the view it depends on changes.
#[derive(Default)]
pub(super) struct Caches {
    /// Per-test summary for one (study, scheme, iteration).
    pub(super) summary: (
        Option<(usize, Scheme, crate::evaluation::IterationSel)>,
        Vec<TestSummary>,
    ),
    /// The scene of the last (study, view).
    pub(super) scene: Option<(usize, ViewState, Arc<scene::Scene>)>,
    /// Both directions' trajectories of the last (study, test, scheme, iteration).
    pub(super) traces: Option<(usize, ViewState, Arc<DirectionTraces>)>,
    /// The largest |deviation| of a (study, test)'s uncalibrated jig test, µm: the polar
    /// plot's one scale for every iteration and scheme.
    pub(super) polar_peak: Option<(usize, String, f64)>,
    /// Every scheme's CCW jig test of a (study, test) at its last iteration (Fig. 6).
    pub(super) scheme_traces: Option<(usize, String, Arc<SchemeTraces>)>,
    /// Each scheme's workspace accuracy map of a study.
    pub(super) workspace: Option<(usize, WorkspaceMaps)>,
    /// The ranked diagnostics of a (study, test, scheme).
    pub(super) diagnostics: Option<(usize, String, Scheme, DiagnosticsResult)>,
}

/// Each scheme's workspace accuracy map.
type WorkspaceMaps = Vec<(Scheme, Arc<WorkspaceMap>)>;

/// Each scheme's jig test of one test.
type SchemeTraces = Vec<(Scheme, scene::TraceView)>;

/// Ranked diagnostics, or why there are none.
type DiagnosticsResult = Result<Arc<crate::report::Diagnostics>, String>;

impl Caches {
    /// Keeps for the study at `to` what was derived for the one at `from`: the same study
    /// with its `pending` schemes computed since. What a computed scheme's views derived
    /// stays as it was; what a pending scheme's views got (refused) and what compares every
    /// scheme are derived again.
    pub(super) fn carry_over(&mut self, from: usize, to: usize, pending: &[Scheme]) {
        // The uncalibrated machine's jig views need no result (see `Study::trace_views`).
        let kept = |k: &mut usize, scheme: Scheme| {
            let keep = *k == from && (scheme == Scheme::Default || !pending.contains(&scheme));
            if keep {
                *k = to;
            }
            keep
        };
        if let (Some((k, s, _)), _) = &mut self.summary
            && !kept(k, *s)
        {
            self.summary = (None, Vec::new());
        }
        if let Some((k, v, _)) = &mut self.scene
            && !kept(k, v.scheme)
        {
            self.scene = None;
        }
        if let Some((k, v, _)) = &mut self.traces
            && !kept(k, v.scheme)
        {
            self.traces = None;
        }
        // The uncalibrated machine's.
        if let Some((k, _, _)) = &mut self.polar_peak
            && !kept(k, Scheme::Default)
        {
            self.polar_peak = None;
        }
        if let Some((k, _, s, _)) = &mut self.diagnostics
            && !kept(k, *s)
        {
            self.diagnostics = None;
        }
        self.scheme_traces = None;
        self.workspace = None;
    }
}

impl HexacalApp {
    /// The study shown, as the caches know it.
    pub(super) fn study_key(&self) -> usize {
        Arc::as_ptr(&self.study) as usize
    }

    /// The scene of the current state (cached).
    pub fn scene(&mut self) -> Result<Arc<scene::Scene>, String> {
        let key = self.study_key();
        if let Some((k, v, s)) = &self.cache.scene
            && *k == key
            && *v == self.view
        {
            return Ok(s.clone());
        }
        // The jig test the plots show is the one the scene draws: run once for both.
        let traces = self.traces();
        let built = match traces.iter().find(|(d, _)| *d == self.view.direction) {
            Some((_, t)) => scene::build_with(&self.study, &self.view, t),
            None => scene::build(&self.study, &self.view),
        };
        let s = Arc::new(built.map_err(|e| e.to_string())?);
        self.cache.scene = Some((key, self.view.clone(), s.clone()));
        Ok(s)
    }

    /// CCW and CW trajectories of the selected test at the selected iteration (cached).
    pub fn traces(&mut self) -> Arc<DirectionTraces> {
        let key = self.study_key();
        // Only what the trajectories depend on.
        let mut v = self.view.clone();
        v.angle_deg = 0.0;
        v.magnification = 1.0;
        v.layers = Default::default();
        v.direction = Direction::Ccw;
        v.colouring = Default::default();
        if let Some((k, cached, t)) = &self.cache.traces
            && *k == key
            && *cached == v
        {
            return t.clone();
        }
        let t: DirectionTraces = self
            .study
            .trace_views(v.scheme, &v.test, &DIRECTIONS, v.iteration)
            .map(|views| DIRECTIONS.into_iter().zip(views).collect())
            .unwrap_or_default();
        let t = Arc::new(t);
        self.cache.traces = Some((key, v, t.clone()));
        t
    }

    /// The largest |deviation| of the selected test's jig test on the uncalibrated machine
    /// (cached), µm: what every iteration and scheme of it is drawn against.
    pub fn uncalibrated_peak_um(&mut self) -> f64 {
        let key = self.study_key();
        if let Some((k, test, peak)) = &self.cache.polar_peak
            && *k == key
            && *test == self.view.test
        {
            return *peak;
        }
        let largest = |views: &mut dyn Iterator<Item = &scene::TraceView>| {
            views
                .flat_map(|v| v.measured_um.iter())
                .fold(0.0f64, |a, x| a.max(x.abs()))
        };
        // The uncalibrated machine has no iterations: its trajectories shown are those.
        let peak = if self.view.scheme == Scheme::Default {
            largest(&mut self.traces().iter().map(|(_, t)| t))
        } else {
            self.study
                .trace_views(
                    Scheme::Default,
                    &self.view.test,
                    &DIRECTIONS,
                    IterationSel::Last,
                )
                .map(|views| largest(&mut views.iter()))
                .unwrap_or(0.0)
        };
        self.cache.polar_peak = Some((key, self.view.test.clone(), peak));
        peak
    }

    /// Every scheme's CCW jig test of the selected test at its last iteration (cached): the
    /// paper's Fig. 6.
    pub fn scheme_traces(&mut self) -> Arc<SchemeTraces> {
        let key = self.study_key();
        if let Some((k, test, t)) = &self.cache.scheme_traces
            && *k == key
            && *test == self.view.test
        {
            return t.clone();
        }
        let t: SchemeTraces = Scheme::ALL
            .into_iter()
            .filter_map(|s| {
                let v = self
                    .study
                    .trace_view(s, &self.view.test, Direction::Ccw, IterationSel::Last)
                    .ok()?;
                Some((s, v))
            })
            .collect();
        let t = Arc::new(t);
        self.cache.scheme_traces = Some((key, self.view.test.clone(), t.clone()));
        t
    }

    /// The ranked diagnostics of the selected test from `scheme`'s identification (cached).
    pub fn diagnostics(&mut self, scheme: Scheme) -> DiagnosticsResult {
        let key = self.study_key();
        if let Some((k, test, s, d)) = &self.cache.diagnostics
            && *k == key
            && *test == self.view.test
            && *s == scheme
        {
            return d.clone();
        }
        let d = crate::report::diagnostics(&self.study, scheme, &self.view.test, Direction::Ccw)
            .map(Arc::new)
            .map_err(|e| e.to_string());
        self.cache.diagnostics = Some((key, self.view.test.clone(), scheme, d.clone()));
        d
    }

    /// `scheme`'s workspace accuracy map (every scheme's computed once per study).
    pub fn workspace(&mut self, scheme: Scheme) -> Option<Arc<WorkspaceMap>> {
        let key = self.study_key();
        if self.cache.workspace.as_ref().is_none_or(|(k, _)| *k != key) {
            let maps = Scheme::ALL
                .into_iter()
                .filter_map(|s| {
                    let m = crate::report::json::workspace_of(&self.study, s)?;
                    Some((s, Arc::new(m)))
                })
                .collect();
            self.cache.workspace = Some((key, maps));
        }
        let (_, maps) = self.cache.workspace.as_ref()?;
        maps.iter()
            .find(|(s, _)| *s == scheme)
            .map(|(_, m)| m.clone())
    }
}
