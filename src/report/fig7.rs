//! Fig. 7 of the study: per scheme, the flatness heights and the parallelity profile, with the
//! max − min of each beside the paper's.

use serde::Serialize;

use crate::evaluation::PaperTable3;
use crate::measurement::Scheme;
use crate::study::Study;

/// One scheme's Fig. 7.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig7Scheme {
    /// The scheme.
    pub scheme: Scheme,
    /// Flatness (max − min), µm.
    pub flatness_um: f64,
    /// The paper's flatness, µm (none where not published).
    pub paper_flatness_um: Option<f64>,
    /// `(x, y, height µm)` of each flatness point, relative to the reference point.
    pub heights_um: Vec<[f64; 3]>,
    /// Parallelity (max − min), µm.
    pub parallelity_um: f64,
    /// The paper's parallelity, µm.
    pub paper_parallelity_um: Option<f64>,
    /// `(x mm, Y deviation µm)` along the move.
    pub profile_um: Vec<[f64; 2]>,
}

/// Fig. 7, one entry per scheme in the study's order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig7 {
    /// Per scheme.
    pub schemes: Vec<Fig7Scheme>,
}

/// Fig. 7 of `study`.
pub fn fig7(study: &Study) -> Fig7 {
    let paper = PaperTable3::published();
    let published = |values: &[f64; 4], s: Scheme| {
        let col = s.index();
        values.get(col).copied().filter(|v| v.is_finite())
    };
    Fig7 {
        schemes: study
            .results
            .iter()
            .map(|r| Fig7Scheme {
                scheme: r.scheme,
                flatness_um: r.evaluation.flatness.flatness_um,
                paper_flatness_um: published(&paper.flatness_um, r.scheme),
                heights_um: r.evaluation.flatness.heights_um.clone(),
                parallelity_um: r.evaluation.parallelity.parallelity_um,
                paper_parallelity_um: published(&paper.parallelity_um, r.scheme),
                profile_um: r.evaluation.parallelity.deviations_um.clone(),
            })
            .collect(),
    }
}
