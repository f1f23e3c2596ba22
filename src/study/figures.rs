//! One answer per quantity: a test's jig figures (centre deviation, circularity, radial error)
//! for a study, scheme and iteration come from one set of jig traces and one function, and every
//! view (the test list, the 3D title, the polar plot, the ISO tab, Table III, the report, `plot`,
//! `snapshot`) reads them from here.
//!
//! The jig traces of a simulated study are Section IV's re-measurement: drawn as Table III's
//! evaluation draws them, the evaluation positions first, so that at the last iteration a
//! position's figures are its Table III row. Those of a measured jig study are the measurement
//! itself (the uncalibrated machine) and the measurement less an iteration's prediction (the
//! measured scheme); the other schemes are predicted on the identified model. Every set is
//! zeroed by Table III's rule: the work offset that zeroes the first position's centre, both
//! directions together.

use std::sync::{Arc, Mutex};

use crate::calibration::residual::measured_less_predicted;
use crate::evaluation::jig::{IterationSel, JigError, work_offset_mm};
use crate::evaluation::section4::position_results;
use crate::evaluation::{PositionResult, circle_metrics};
use crate::measurement::scenario::streams;
use crate::measurement::{Scheme, Trace, TraceSet};
use crate::study::Study;

/// The jig sets a study has made, newest last (a view, the test list and the title of one
/// state ask for the same set). A clone starts empty: a study derived from another may differ.
#[derive(Default, Debug)]
pub(crate) struct JigCache(Mutex<Vec<(Scheme, usize, Arc<JigSet>)>>);

impl Clone for JigCache {
    fn clone(&self) -> Self {
        Self::default()
    }
}

/// Sets kept: every iteration of a few schemes.
const CACHED_SETS: usize = 32;

/// Every test's jig traces under one scheme at one iteration.
#[derive(Clone, Debug)]
pub struct JigSet {
    /// The traces (both of the plan's directions).
    pub set: TraceSet,
    /// The work offset applied (zeroing the first position's centre), mm.
    pub work_offset_mm: [f64; 2],
    /// The iteration they are of (0 for the uncalibrated machine).
    pub iteration: usize,
}

impl Study {
    /// The jig traces of every test under `scheme` at `iteration` (see the module), made once
    /// per study, scheme and iteration.
    pub fn jig_set(
        &self,
        scheme: Scheme,
        iteration: IterationSel,
    ) -> Result<Arc<JigSet>, JigError> {
        self.check_computed(scheme)?;
        let id = self.result(scheme).and_then(|r| r.identification.as_ref());
        let index = id.map_or(0, |id| match iteration {
            IterationSel::Last => id.iterations(),
            IterationSel::Index(i) => i.min(id.iterations()),
        });
        let cached = |c: &Vec<(Scheme, usize, Arc<JigSet>)>| {
            c.iter()
                .find(|(s, i, _)| *s == scheme && *i == index)
                .map(|(_, _, j)| j.clone())
        };
        if let Some(j) = self.jig_cache.0.lock().ok().and_then(|c| cached(&c)) {
            return Ok(j);
        }
        let made = Arc::new(self.make_jig_set(scheme, id, index)?);
        if let Ok(mut c) = self.jig_cache.0.lock() {
            if c.len() >= CACHED_SETS {
                c.remove(0);
            }
            c.push((scheme, index, made.clone()));
        }
        Ok(made)
    }

    fn make_jig_set(
        &self,
        scheme: Scheme,
        id: Option<&crate::calibration::Identification>,
        index: usize,
    ) -> Result<JigSet, JigError> {
        if let Some(m) = self.measured.as_ref().filter(|m| m.table_from_measurement) {
            let measured = self.result(m.scheme).and_then(|r| r.traces.as_ref());
            let set = match (scheme, measured) {
                (Scheme::Default, Some(set)) => Some(set.clone()),
                (s, Some(set)) if s == m.scheme => id
                    .and_then(|id| id.history.get(index))
                    .and_then(|record| record.traces.as_ref())
                    .map(|fits| measured_less_predicted(set, fits)),
                _ => None,
            };
            if let Some(mut set) = set {
                let work_offset_mm = self.zero_measured(&mut set);
                return Ok(JigSet {
                    set,
                    work_offset_mm,
                    iteration: if scheme == Scheme::Default { 0 } else { index },
                });
            }
        }
        let params = id
            .and_then(|id| id.history.get(index))
            .map_or(crate::model::KinematicParams::zero(), |r| r.params);
        let stream = streams::EVALUATE + scheme.index() as u64;
        let (set, _, work_offset_mm) = self.experiment().jig_set(&params, stream)?;
        Ok(JigSet {
            set,
            work_offset_mm,
            iteration: index,
        })
    }

    /// Every test's figures under `scheme` at `iteration`, in plan order (`None` for a test
    /// that could not be measured): what the test list, the views and Table III show.
    pub fn test_figures(
        &self,
        scheme: Scheme,
        iteration: IterationSel,
    ) -> Result<Vec<(String, Option<PositionResult>)>, JigError> {
        let jig = self.jig_set(scheme, iteration)?;
        Ok(figures_of(self, &jig))
    }

    /// One test's figures (see [`Study::test_figures`]).
    pub fn test_figure(
        &self,
        scheme: Scheme,
        test: &str,
        iteration: IterationSel,
    ) -> Result<Option<PositionResult>, JigError> {
        Ok(self
            .test_figures(scheme, iteration)?
            .into_iter()
            .find(|(name, _)| name == test)
            .and_then(|(_, f)| f))
    }

    /// Zeroes a measured set's work offset on its first position (both directions together),
    /// as touching off would: each deviation moves by the offset's radial component (the
    /// centre moves by the offset to first order, nanometres off for a millimetre). Returns the
    /// offset, mm.
    fn zero_measured(&self, set: &mut TraceSet) -> [f64; 2] {
        let Some(first) = self.plan.evaluation.positions.first() else {
            return [0.0, 0.0];
        };
        let reference: Vec<&Trace> = set.traces.iter().filter(|t| &t.test == first).collect();
        let Some(offset) = work_offset_mm(&reference, set.radius_mm) else {
            return [0.0, 0.0];
        };
        for t in &mut set.traces {
            for (d, a) in t.deviation_um.iter_mut().zip(&t.angles_deg) {
                let (s, c) = a.to_radians().sin_cos();
                *d += (offset[0] * c + offset[1] * s) * 1e3;
            }
        }
        offset
    }
}

/// The figures of every plan test in `jig`, with each one's centre deviation before the work
/// offset beside it.
fn figures_of(study: &Study, jig: &JigSet) -> Vec<(String, Option<PositionResult>)> {
    let tests = study.plan.resolved_tests();
    let mut figures = position_results(&jig.set, &tests).into_iter();
    let mut next = figures.next();
    tests
        .iter()
        .map(|t| {
            let f = next.take_if(|f| f.test == t.name).map(|mut f| {
                let traces: Vec<&Trace> =
                    jig.set.traces.iter().filter(|u| u.test == t.name).collect();
                if let Some(m) = circle_metrics(&traces, jig.set.radius_mm) {
                    let raw = [
                        m.center_offset_um[0] - jig.work_offset_mm[0] * 1e3,
                        m.center_offset_um[1] - jig.work_offset_mm[1] * 1e3,
                    ];
                    f.center_deviation_raw_um = raw[0].hypot(raw[1]);
                }
                f
            });
            if f.is_some() {
                next = figures.next();
            }
            (t.name.clone(), f)
        })
        .collect()
}
