//! The calibration schemes compared in the paper.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// How the kinematic parameters were (or were not) calibrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// No calibration: the design values.
    Default,
    /// Fixed ball set under the spindle, set-up errors unknown, centre compensation (eq. 6).
    ConvA,
    /// As Conv-A, with the set-up errors measured and removed; no centre compensation.
    ConvB,
    /// Fixed ball in a jig bore at its CMM position; raw traces.
    Proposed,
}

impl Scheme {
    /// All four, in the order of Table III.
    pub const ALL: [Scheme; 4] = [
        Scheme::Default,
        Scheme::ConvA,
        Scheme::ConvB,
        Scheme::Proposed,
    ];

    /// Its place in [`Self::ALL`]: Table III's column, and the number of its random streams.
    pub fn index(self) -> usize {
        match self {
            Scheme::Default => 0,
            Scheme::ConvA => 1,
            Scheme::ConvB => 2,
            Scheme::Proposed => 3,
        }
    }
    /// The three that measure and identify.
    pub const CALIBRATED: [Scheme; 3] = [Scheme::ConvA, Scheme::ConvB, Scheme::Proposed];

    /// The label used in the paper.
    pub fn label(self) -> &'static str {
        match self {
            Scheme::Default => "Default",
            Scheme::ConvA => "Conv-A",
            Scheme::ConvB => "Conv-B",
            Scheme::Proposed => "Proposed",
        }
    }

    /// The name used in files and on the command line.
    pub fn key(self) -> &'static str {
        match self {
            Scheme::Default => "default",
            Scheme::ConvA => "conv-a",
            Scheme::ConvB => "conv-b",
            Scheme::Proposed => "proposed",
        }
    }

    /// Whether the fixed ball sits at a globally known position (the jig).
    pub fn uses_jig(self) -> bool {
        matches!(self, Scheme::Proposed)
    }

    /// Whether the trace is referred to the machine's own actual centre (ball set under the spindle).
    pub fn ball_under_spindle(self) -> bool {
        matches!(self, Scheme::ConvA | Scheme::ConvB)
    }

    /// Whether the centre shift is removed from each trace before fitting (eq. 6).
    pub fn center_compensated(self) -> bool {
        matches!(self, Scheme::ConvA)
    }
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

impl FromStr for Scheme {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let k = s.trim().to_ascii_lowercase().replace('_', "-");
        Scheme::ALL
            .into_iter()
            .find(|sc| {
                sc.key() == k
                    || sc.label().to_ascii_lowercase() == k
                    || sc.key().replace('-', "") == k
            })
            .ok_or_else(|| {
                format!("unknown scheme `{s}`: expected one of default, conv-a, conv-b, proposed")
            })
    }
}
