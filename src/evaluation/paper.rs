//! The paper's published Table III and Fig. 7 values, kept as data beside the program's own.

use serde::{Deserialize, Serialize};

/// Table III and the Fig. 7 figures quoted in the text; columns Default, Conv-A, Conv-B, Proposed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperTable3 {
    /// Evaluation positions.
    pub positions: Vec<String>,
    /// (a) Centre deviation, µm.
    pub center_deviation_um: Vec<[f64; 4]>,
    /// (b) Mean radial error, µm.
    pub mean_radial_um: Vec<[f64; 4]>,
    /// (c) Circularity, µm.
    pub circularity_um: Vec<[f64; 4]>,
    /// Fig. 7(a), µm (NaN where not published).
    pub flatness_um: [f64; 4],
    /// Fig. 7(b), µm (NaN where not published).
    pub parallelity_um: [f64; 4],
}

const TABLE3_TOML: &str = include_str!("../../assets/paper/table3.toml");

impl PaperTable3 {
    /// The published values.
    pub fn published() -> Self {
        match toml::from_str(TABLE3_TOML) {
            Ok(t) => t,
            // Compiled in and covered by a test.
            Err(e) => unreachable!("assets/paper/table3.toml is invalid: {e}"),
        }
    }
}
