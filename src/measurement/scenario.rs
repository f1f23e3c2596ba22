//! The error scenario: what the real machine and the measurement are like (file format in
//! docs/file-formats.md). Random parts are drawn once, from the seed, when the file is read.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::input::{InputError, check_finite, load_toml, parse_toml};
use crate::measurement::rng::Rng;
use crate::model::{KinematicParams, PlatformErrors, STRUTS};

/// Set-up errors of the conventional procedure (Fig. 4), and how well they can be measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SetupErrors {
    /// σ of the XY shift of a fixed ball placed under the spindle (Fig. 4a), µm.
    pub fixed_ball_shift_sigma_um: f64,
    /// σ of the XY offset of the moving ball from the spindle axis (Fig. 4b), µm.
    pub moving_ball_offset_sigma_um: f64,
    /// σ of what remains after the set-up errors are measured with a micrometer and removed
    /// (Conv-B, and the moving ball in the jig procedure), µm.
    pub measurement_uncertainty_um: f64,
}

/// The ball bar's own errors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallBarErrors {
    /// σ of white measurement noise, µm.
    pub noise_sigma_um: f64,
    /// Reading resolution, µm (0 for none).
    pub resolution_um: f64,
    /// Error of the bar's calibrated length, µm (adds to every reading).
    pub length_error_um: f64,
}

impl BallBarErrors {
    /// What the bar reads for a true ball distance of `length_mm` against its nominal length
    /// `nominal_mm`, µm: plus its length error and `standard_normal` of its noise, to its
    /// resolution.
    pub fn reading_um(&self, length_mm: f64, nominal_mm: f64, standard_normal: f64) -> f64 {
        let dev = (length_mm - nominal_mm) * 1e3
            + self.length_error_um
            + standard_normal * self.noise_sigma_um;
        if self.resolution_um > 0.0 {
            (dev / self.resolution_um).round() * self.resolution_um
        } else {
            dev
        }
    }
}

/// A resolved scenario: every number concrete.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// What the scenario represents.
    pub description: String,
    /// Seed of every random draw (errors, set-up, repeatability, noise).
    pub seed: u64,
    /// True ΔL and ΔQ of the machine.
    pub truth: KinematicParams,
    /// True ΔP: unmodelled by the calibration.
    pub platform_errors: PlatformErrors,
    /// Conventional set-up errors.
    pub setup: SetupErrors,
    /// Mean repeatability of the fixed-ball location per holder (`short`, `long`), µm.
    pub jig_repeatability_um: BTreeMap<String, f64>,
    /// Ball-bar errors.
    pub ballbar: BallBarErrors,
    /// σ of the random truths a Monte Carlo draws (`[truth.random]`; explicit truths in the
    /// file take precedence for the scenario's own truth), µm.
    #[serde(default)]
    pub random_sigma_um: RandomSigmas,
}

/// σ of random true errors, µm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RandomSigmas {
    /// ΔL.
    pub dl: f64,
    /// ΔQ (each component).
    pub dq: f64,
    /// ΔP (each component).
    pub dp: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    truth: TruthFile,
    #[serde(default)]
    setup: SetupErrors,
    #[serde(default)]
    jig: JigFile,
    #[serde(default)]
    ballbar: BallBarErrors,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct TruthFile {
    dL_um: Option<Vec<f64>>,
    dQ_um: Option<Vec<[f64; 3]>>,
    dP_um: Option<Vec<[f64; 3]>>,
    #[serde(default)]
    random: RandomFile,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RandomFile {
    #[serde(default)]
    dL_sigma_um: f64,
    #[serde(default)]
    dQ_sigma_um: f64,
    #[serde(default)]
    dP_sigma_um: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct JigFile {
    #[serde(default)]
    repeatability_um: BTreeMap<String, f64>,
}

/// The built-in default scenario.
pub const BUILTIN_SCENARIO_TOML: &str = include_str!("../../assets/scenarios/default.toml");

/// Random streams of one seed, kept apart so that changing one part leaves the others alone.
pub mod streams {
    /// Injected ΔL.
    pub const DL: u64 = 1;
    /// Injected ΔQ.
    pub const DQ: u64 = 2;
    /// Injected ΔP.
    pub const DP: u64 = 3;
    /// Measurement of the calibration tests (set-up, repeatability, noise), per scheme.
    pub const MEASURE: u64 = 100;
    /// Measurement of the evaluation tests.
    pub const EVALUATE: u64 = 200;
}

impl Scenario {
    /// Loads and resolves a scenario file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let f: ScenarioFile = load_toml(path)?;
        Self::from_file(path, f)
    }

    /// Parses scenario TOML text; `path` names the source in errors.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self, InputError> {
        let f: ScenarioFile = parse_toml(path, text)?;
        Self::from_file(path, f)
    }

    /// The built-in default scenario.
    pub fn builtin() -> Self {
        match Self::from_toml_str(
            Path::new("assets/scenarios/default.toml"),
            BUILTIN_SCENARIO_TOML,
        ) {
            Ok(s) => s,
            // Compiled in and covered by a test.
            Err(e) => unreachable!("built-in scenario is invalid: {e}"),
        }
    }

    /// A scenario with the given true errors and no noise, set-up error, repeatability or ΔP:
    /// identification must then recover the truth exactly.
    pub fn noise_free(name: &str, truth: KinematicParams) -> Self {
        Self {
            name: name.to_string(),
            description: "noise-free".into(),
            seed: 0,
            truth,
            platform_errors: PlatformErrors::default(),
            setup: SetupErrors {
                fixed_ball_shift_sigma_um: 0.0,
                moving_ball_offset_sigma_um: 0.0,
                measurement_uncertainty_um: 0.0,
            },
            jig_repeatability_um: BTreeMap::new(),
            random_sigma_um: RandomSigmas::default(),
            ballbar: BallBarErrors {
                noise_sigma_um: 0.0,
                resolution_um: 0.0,
                length_error_um: 0.0,
            },
        }
    }

    fn from_file(path: &Path, f: ScenarioFile) -> Result<Self, InputError> {
        let r = &f.truth.random;
        for (field, v) in [
            ("truth.random.dL_sigma_um", r.dL_sigma_um),
            ("truth.random.dQ_sigma_um", r.dQ_sigma_um),
            ("truth.random.dP_sigma_um", r.dP_sigma_um),
            (
                "setup.fixed_ball_shift_sigma_um",
                f.setup.fixed_ball_shift_sigma_um,
            ),
            (
                "setup.moving_ball_offset_sigma_um",
                f.setup.moving_ball_offset_sigma_um,
            ),
            (
                "setup.measurement_uncertainty_um",
                f.setup.measurement_uncertainty_um,
            ),
            ("ballbar.noise_sigma_um", f.ballbar.noise_sigma_um),
            ("ballbar.resolution_um", f.ballbar.resolution_um),
        ] {
            non_negative(path, field, v)?;
        }
        check_finite(
            path,
            "ballbar.length_error_um",
            &[f.ballbar.length_error_um],
        )?;
        for (holder, v) in &f.jig.repeatability_um {
            non_negative(path, &format!("jig.repeatability_um.{holder}"), *v)?;
        }
        let mut truth = KinematicParams::zero();
        match &f.truth.dL_um {
            Some(v) => {
                let v = strut_count(path, "truth.dL_um", v)?;
                check_finite(path, "truth.dL_um", v)?;
                for i in 0..STRUTS {
                    truth.dl_mm[i] = v[i] * 1e-3;
                }
            }
            None => {
                let mut rng = Rng::new(f.seed, streams::DL);
                for l in &mut truth.dl_mm {
                    *l = rng.normal() * r.dL_sigma_um * 1e-3;
                }
            }
        }
        truth.dq_mm = vectors_or_random(
            path,
            "truth.dQ_um",
            &f.truth.dQ_um,
            f.seed,
            streams::DQ,
            r.dQ_sigma_um,
        )?;
        let platform_errors = PlatformErrors {
            dp_mm: vectors_or_random(
                path,
                "truth.dP_um",
                &f.truth.dP_um,
                f.seed,
                streams::DP,
                r.dP_sigma_um,
            )?,
        };
        Ok(Self {
            name: f.name,
            description: f.description,
            seed: f.seed,
            truth,
            platform_errors,
            setup: f.setup,
            random_sigma_um: RandomSigmas {
                dl: r.dL_sigma_um,
                dq: r.dQ_sigma_um,
                dp: r.dP_sigma_um,
            },
            jig_repeatability_um: f.jig.repeatability_um,
            ballbar: f.ballbar,
        })
    }

    /// The scenario in its file format (every number explicit, µm), as `Scenario::load` reads
    /// it back: what the app's *Save scenario* writes.
    pub fn to_toml(&self) -> Result<String, String> {
        use std::fmt::Write as _;
        // µm to a picometre, without the binary noise of mm × 1000.
        let um = |mm: f64| {
            let t = format!("{:.6}", mm * 1e3);
            let t = t.trim_end_matches('0').trim_end_matches('.');
            if t == "-0" {
                "0".to_string()
            } else {
                t.to_string()
            }
        };
        let um3 = |v: &[[f64; 3]; STRUTS]| -> String {
            let rows: Vec<String> = v
                .iter()
                .map(|q| format!("[{}, {}, {}]", um(q[0]), um(q[1]), um(q[2])))
                .collect();
            format!("[{}]", rows.join(", "))
        };
        let mut t = String::new();
        let quoted = |s: &str| toml::Value::String(s.to_string()).to_string();
        let _ = writeln!(t, "name = {}", quoted(&self.name));
        let _ = writeln!(t, "description = {}", quoted(&self.description));
        let _ = writeln!(t, "seed = {}", self.seed);
        let dl: Vec<String> = self.truth.dl_mm.iter().map(|v| um(*v)).collect();
        let _ = writeln!(t, "\n[truth]\ndL_um = [{}]", dl.join(", "));
        let _ = writeln!(t, "dQ_um = {}", um3(&self.truth.dq_mm));
        let _ = writeln!(t, "dP_um = {}", um3(&self.platform_errors.dp_mm));
        let r = &self.random_sigma_um;
        if *r != RandomSigmas::default() {
            let _ = writeln!(
                t,
                "\n[truth.random]\ndL_sigma_um = {}\ndQ_sigma_um = {}\ndP_sigma_um = {}",
                r.dl, r.dq, r.dp
            );
        }
        let s = &self.setup;
        let _ = writeln!(
            t,
            "\n[setup]\nfixed_ball_shift_sigma_um = {}\nmoving_ball_offset_sigma_um = {}\nmeasurement_uncertainty_um = {}",
            s.fixed_ball_shift_sigma_um,
            s.moving_ball_offset_sigma_um,
            s.measurement_uncertainty_um
        );
        let rep: Vec<String> = self
            .jig_repeatability_um
            .iter()
            .map(|(k, v)| format!("{} = {v}", quoted(k)))
            .collect();
        let _ = writeln!(t, "\n[jig]\nrepeatability_um = {{ {} }}", rep.join(", "));
        let b = &self.ballbar;
        let _ = writeln!(
            t,
            "\n[ballbar]\nnoise_sigma_um = {}\nresolution_um = {}\nlength_error_um = {}",
            b.noise_sigma_um, b.resolution_um, b.length_error_um
        );
        // What is written must read back as this scenario (to the last bit of its µm values).
        let back = Scenario::from_toml_str(Path::new("scenario"), &t).map_err(|e| e.to_string())?;
        // Written to a picometre.
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9;
        let close = back
            .truth
            .to_vector()
            .iter()
            .zip(self.truth.to_vector().iter())
            .all(|(a, b)| same(*a, *b))
            && back.name == self.name
            && back.seed == self.seed
            && back.setup == self.setup
            && back.ballbar == self.ballbar
            && back.random_sigma_um == self.random_sigma_um
            && back.jig_repeatability_um == self.jig_repeatability_um;
        if close {
            Ok(t)
        } else {
            Err("the scenario does not survive its file format".into())
        }
    }

    /// Mean ball-location repeatability of a holder, µm (0 when the scenario names none).
    pub fn repeatability_um(&self, holder: &str) -> f64 {
        self.jig_repeatability_um
            .get(holder)
            .copied()
            .unwrap_or(0.0)
    }
}

fn non_negative(path: &Path, field: &str, v: f64) -> Result<(), InputError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(InputError::new(
            path,
            format!("{field}: expected a finite value ≥ 0, found {v}"),
        ))
    }
}

fn strut_count<'a, T>(path: &Path, field: &str, v: &'a [T]) -> Result<&'a [T], InputError> {
    if v.len() == STRUTS {
        Ok(v)
    } else {
        Err(InputError::new(
            path,
            format!(
                "{field}: expected {STRUTS} values (one per strut), found {}",
                v.len()
            ),
        ))
    }
}

fn vectors_or_random(
    path: &Path,
    field: &str,
    explicit: &Option<Vec<[f64; 3]>>,
    seed: u64,
    stream: u64,
    sigma_um: f64,
) -> Result<[[f64; 3]; STRUTS], InputError> {
    let mut out = [[0.0; 3]; STRUTS];
    match explicit {
        Some(v) => {
            let v = strut_count(path, field, v)?;
            for i in 0..STRUTS {
                check_finite(path, &format!("{field}[{i}]"), &v[i])?;
                out[i] = v[i].map(|x| x * 1e-3);
            }
        }
        None => {
            let mut rng = Rng::new(seed, stream);
            for o in &mut out {
                *o = rng.normal3(sigma_um * 1e-3);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_scenario_reads_back_as_itself() {
        let s = Scenario::builtin();
        let text = s.to_toml().expect("to_toml");
        let back = Scenario::from_toml_str(Path::new("saved.toml"), &text).expect("reads back");
        assert_eq!(back.name, s.name);
        assert!((back.truth.to_vector() - s.truth.to_vector()).amax() < 1e-12);
        assert_eq!(back.to_toml().expect("again"), text);
        assert!(!text.contains("jig_repeatability_um"), "{text}");
    }
}
