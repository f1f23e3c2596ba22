//! The report as a calibration certificate: who had which machine calibrated, by whom, with
//! which instrument (`report --meta FILE`, TOML, so that scripts can write it), and the
//! tolerances its tests are judged against, PASS or FAIL per test and overall.
//!
//! The file has two optional tables, `[certificate]` and `[tolerance]`; every key in them is
//! optional and an unknown key is refused with its name. A date is a TOML date
//! (`measured_on = 2026-12-20`) or the same as a string.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::evaluation::IterationSel;
use crate::input::InputError;
use crate::measurement::Scheme;
use crate::report::VerifyReport;
use crate::study::Study;

/// The file as written: dates still TOML values.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMeta {
    #[serde(default)]
    certificate: RawCertificate,
    #[serde(default)]
    tolerance: Tolerances,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCertificate {
    customer: Option<String>,
    site: Option<String>,
    machine_serial: Option<String>,
    controller: Option<String>,
    operator: Option<String>,
    ballbar_model: Option<String>,
    ballbar_serial: Option<String>,
    ballbar_calibrated: Option<toml::Value>,
    ballbar_uncertainty_um: Option<f64>,
    temperature_c: Option<f64>,
    measured_on: Option<toml::Value>,
}

/// Who, what and with which instrument; every field optional.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Certificate {
    /// The customer.
    pub customer: Option<String>,
    /// Where the machine stands.
    pub site: Option<String>,
    /// The machine's serial number.
    pub machine_serial: Option<String>,
    /// The controller.
    pub controller: Option<String>,
    /// Who measured.
    pub operator: Option<String>,
    /// The ball bar's model.
    pub ballbar_model: Option<String>,
    /// The ball bar's serial number.
    pub ballbar_serial: Option<String>,
    /// When the ball bar was last calibrated, `YYYY-MM-DD`.
    pub ballbar_calibrated: Option<String>,
    /// The ball bar's stated uncertainty, µm.
    pub ballbar_uncertainty_um: Option<f64>,
    /// The temperature during the measurement, °C.
    pub temperature_c: Option<f64>,
    /// When the machine was measured, `YYYY-MM-DD`.
    pub measured_on: Option<String>,
}

/// The limits the report judges against, µm; each optional.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// Circularity G of every test, the larger of its directions.
    pub circularity_um: Option<f64>,
    /// Centre deviation of every test, the work offset zeroed at the first position.
    pub centre_deviation_um: Option<f64>,
    /// Flatness (Fig. 7 a).
    pub flatness_um: Option<f64>,
    /// Parallelity (Fig. 7 b).
    pub parallelity_um: Option<f64>,
}

impl Tolerances {
    /// Whether any limit is given.
    pub fn any(&self) -> bool {
        self.circularity_um.is_some()
            || self.centre_deviation_um.is_some()
            || self.flatness_um.is_some()
            || self.parallelity_um.is_some()
    }
}

/// What `report --meta` reads.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ReportMeta {
    /// The certificate's fields.
    pub certificate: Certificate,
    /// The tolerances.
    pub tolerance: Tolerances,
}

/// The longest text a field takes, characters: a name or a serial, not a document.
const MAX_TEXT_CHARS: usize = 200;

impl ReportMeta {
    /// Reads and checks a meta file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let text = crate::input::read_text(path)?;
        Self::parse(path, &text)
    }

    /// Parses and checks meta TOML (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Self, InputError> {
        let raw: RawMeta = crate::input::parse_toml(path, text)?;
        let c = raw.certificate;
        let text_field = |key: &str, v: Option<String>| -> Result<Option<String>, InputError> {
            let Some(v) = v.map(|s| s.trim().to_string()).filter(|s| !s.is_empty()) else {
                return Ok(None);
            };
            if v.chars().count() > MAX_TEXT_CHARS || v.chars().any(char::is_control) {
                return Err(InputError::new(
                    path,
                    format!(
                        "[certificate] {key}: expected one line of at most {MAX_TEXT_CHARS} characters"
                    ),
                ));
            }
            Ok(Some(v))
        };
        let certificate = Certificate {
            customer: text_field("customer", c.customer)?,
            site: text_field("site", c.site)?,
            machine_serial: text_field("machine_serial", c.machine_serial)?,
            controller: text_field("controller", c.controller)?,
            operator: text_field("operator", c.operator)?,
            ballbar_model: text_field("ballbar_model", c.ballbar_model)?,
            ballbar_serial: text_field("ballbar_serial", c.ballbar_serial)?,
            ballbar_calibrated: date_field(path, "ballbar_calibrated", c.ballbar_calibrated)?,
            ballbar_uncertainty_um: ranged(
                path,
                "[certificate] ballbar_uncertainty_um",
                c.ballbar_uncertainty_um,
                (0.01, 100.0),
                "a ball bar's uncertainty in µm (0.01 to 100; a value in mm?)",
            )?,
            // A workshop's temperature in °C; 68 would be °F.
            temperature_c: ranged(
                path,
                "[certificate] temperature_c",
                c.temperature_c,
                (-20.0, 50.0),
                "a temperature in °C (−20 to 50; a value in °F?)",
            )?,
            measured_on: date_field(path, "measured_on", c.measured_on)?,
        };
        let t = &raw.tolerance;
        for (key, v) in [
            ("circularity_um", t.circularity_um),
            ("centre_deviation_um", t.centre_deviation_um),
            ("flatness_um", t.flatness_um),
            ("parallelity_um", t.parallelity_um),
        ] {
            ranged(
                path,
                &format!("[tolerance] {key}"),
                v,
                (0.1, 10_000.0),
                "a limit in µm (0.1 to 10000; a value in mm?)",
            )?;
        }
        Ok(Self {
            certificate,
            tolerance: raw.tolerance,
        })
    }
}

fn ranged(
    path: &Path,
    key: &str,
    v: Option<f64>,
    (lo, hi): (f64, f64),
    expected: &str,
) -> Result<Option<f64>, InputError> {
    match v {
        Some(x) if !(x.is_finite() && (lo..=hi).contains(&x)) => Err(InputError::new(
            path,
            format!("{key}: expected {expected}, found {x}"),
        )),
        _ => Ok(v),
    }
}

/// A date key: a TOML local date or a `YYYY-MM-DD` string, a real day of the calendar.
fn date_field(
    path: &Path,
    key: &str,
    v: Option<toml::Value>,
) -> Result<Option<String>, InputError> {
    let Some(v) = v else {
        return Ok(None);
    };
    let text = match &v {
        toml::Value::Datetime(d) if d.time.is_none() && d.offset.is_none() => d.to_string(),
        toml::Value::String(s) => s.trim().to_string(),
        other => other.to_string(),
    };
    let parts: Vec<&str> = text.split('-').collect();
    let valid = match parts.as_slice() {
        [y, m, d] if y.len() == 4 && m.len() == 2 && d.len() == 2 => {
            match (y.parse::<i32>(), m.parse::<u32>(), d.parse::<u32>()) {
                (Ok(y), Ok(m), Ok(d)) => (1..=12).contains(&m) && d >= 1 && d <= days_in(y, m),
                _ => false,
            }
        }
        _ => false,
    };
    if !valid {
        return Err(InputError::new(
            path,
            format!("[certificate] {key}: expected a date YYYY-MM-DD, found {text}"),
        ));
    }
    Ok(Some(text))
}

fn days_in(y: i32, m: u32) -> u32 {
    match m {
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    }
}

/// One figure against its limit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Judged {
    /// The test, or `None` for a figure of the whole machine (flatness, parallelity).
    pub test: Option<String>,
    /// Which figure: `circularity`, `centre deviation`, `flatness`, `parallelity`.
    pub figure: &'static str,
    /// Its value, µm.
    pub value_um: f64,
    /// Its limit, µm.
    pub limit_um: f64,
    /// Whether the value is within the limit.
    pub pass: bool,
    /// Whether the value lies within the ball bar's uncertainty of the limit (the verdict
    /// then rests on the instrument's own error).
    pub marginal: bool,
}

/// Every given tolerance judged.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Judgement {
    /// The figures judged, tests in plan order.
    pub rows: Vec<Judged>,
    /// What the values are, in words (measured after the compensation, predicted, simulated).
    pub basis: String,
    /// Tolerances that could not be judged, and why.
    pub not_judged: Vec<String>,
}

impl Judgement {
    /// `Some(true)` when every judged figure passes, `Some(false)` when one fails, `None` when
    /// nothing was judged.
    pub fn overall(&self) -> Option<bool> {
        (!self.rows.is_empty()).then(|| self.rows.iter().all(|r| r.pass))
    }

    /// How many judged figures fail.
    pub fn failures(&self) -> usize {
        self.rows.iter().filter(|r| !r.pass).count()
    }
}

/// Judges `study` under `scheme` against `meta`'s tolerances: the measurement after the
/// compensation where there is one, else the study's own figures at the last iteration (for
/// measured data, what the compensated machine should read).
pub fn judge(
    study: &Study,
    scheme: Scheme,
    after: Option<&VerifyReport>,
    meta: &ReportMeta,
) -> Judgement {
    let tol = &meta.tolerance;
    let u = meta.certificate.ballbar_uncertainty_um.unwrap_or(0.0);
    let judged = |test: Option<String>, figure, value_um: f64, limit_um: f64| Judged {
        test,
        figure,
        value_um,
        limit_um,
        pass: value_um <= limit_um,
        marginal: (value_um - limit_um).abs() < u,
    };
    let mut rows = Vec::new();
    let mut not_judged = Vec::new();
    let per_test = tol.circularity_um.is_some() || tol.centre_deviation_um.is_some();
    let basis = match (after, &study.measured) {
        (Some(_), _) => "measured after the compensation".to_string(),
        (None, Some(_)) => format!(
            "the measurement less {}'s model: what the compensated machine should read (no \
             measurement after the compensation was given)",
            scheme.label()
        ),
        (None, None) => format!(
            "simulated: the scenario's machine with {}'s compensation",
            scheme.label()
        ),
    };
    if per_test {
        let figures: Vec<(String, Option<(f64, f64)>)> = match after {
            Some(a) => a
                .rows
                .iter()
                .map(|r| {
                    let f = &r.after;
                    (
                        r.test.clone(),
                        Some((f.circularity_um, f.center_deviation_um)),
                    )
                })
                .collect(),
            None => match study.test_figures(scheme, IterationSel::Last) {
                Ok(all) => all
                    .into_iter()
                    .map(|(t, f)| (t, f.map(|f| (f.circularity_um, f.center_deviation_um))))
                    .collect(),
                Err(e) => {
                    not_judged.push(format!("the tests: {e}"));
                    Vec::new()
                }
            },
        };
        for (test, f) in figures {
            let Some((g, c)) = f else {
                not_judged.push(format!("test {test}: not measured"));
                continue;
            };
            if let Some(limit) = tol.centre_deviation_um {
                rows.push(judged(Some(test.clone()), "centre deviation", c, limit));
            }
            if let Some(limit) = tol.circularity_um {
                rows.push(judged(Some(test), "circularity", g, limit));
            }
        }
    }
    // Fig. 7 once, for both of its figures, and only where one is judged.
    let fig = (study.measured.is_none()
        && (tol.flatness_um.is_some() || tol.parallelity_um.is_some()))
    .then(|| crate::report::fig7(study));
    let ours = fig
        .as_ref()
        .and_then(|f| f.schemes.iter().find(|s| s.scheme == scheme));
    type Get = fn(&crate::report::fig7::Fig7Scheme) -> f64;
    let machine_wide: [(&'static str, Option<f64>, Get); 2] = [
        ("flatness", tol.flatness_um, |s| s.flatness_um),
        ("parallelity", tol.parallelity_um, |s| s.parallelity_um),
    ];
    for (figure, limit, get) in machine_wide {
        let Some(limit) = limit else {
            continue;
        };
        if study.measured.is_some() {
            // Fig. 7 of measured data is the model's prediction: nothing measured it.
            not_judged.push(format!(
                "{figure}: not measured (the ball bar measures circles; this study's Fig. 7 is \
                 a prediction)"
            ));
            continue;
        }
        match ours {
            Some(s) => rows.push(judged(None, figure, get(s), limit)),
            None => not_judged.push(format!("{figure}: {} was not evaluated", scheme.label())),
        }
    }
    Judgement {
        rows,
        basis,
        not_judged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ReportMeta, InputError> {
        ReportMeta::parse(Path::new("meta.toml"), text)
    }

    #[test]
    fn dates_are_toml_dates_or_strings_and_real_days() {
        let m =
            parse("[certificate]\nmeasured_on = 2024-02-29\nballbar_calibrated = \"2023-11-30\"\n")
                .expect("valid dates");
        assert_eq!(m.certificate.measured_on.as_deref(), Some("2024-02-29"));
        assert_eq!(
            m.certificate.ballbar_calibrated.as_deref(),
            Some("2023-11-30")
        );
        for bad in [
            "\"2023-02-29\"",
            "\"2023-04-31\"",
            "\"20.12.2026\"",
            "20261220",
            "true",
        ] {
            let e = parse(&format!("[certificate]\nmeasured_on = {bad}\n")).expect_err(bad);
            assert!(e.message.contains("measured_on"), "{bad}: {e}");
        }
    }

    #[test]
    fn an_empty_file_gives_no_field_and_no_tolerance() {
        let m = parse("").expect("empty");
        assert_eq!(m, ReportMeta::default());
        assert!(!m.tolerance.any());
    }
}
