//! Table III of the study: per evaluation position and scheme, the centre deviation (work
//! offset zeroed at the first position), the mean radial error and the circularity, with the
//! paper's published value beside each, the mean and the maximum, and the best value per row.

use serde::Serialize;

use crate::evaluation::{PaperTable3, PositionResult};
use crate::measurement::Scheme;
use crate::study::Study;

/// One cell: this study's value and the paper's, µm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// This study's value (none where the position was not evaluated).
    pub value_um: Option<f64>,
    /// The paper's value (none where it publishes none).
    pub paper_um: Option<f64>,
    /// Whether it is the best of its row (the smallest magnitude at the shown precision; ties
    /// are all best).
    pub best: bool,
}

/// One row: a position, or the mean or maximum over the positions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table3Row {
    /// Position name, `mean` or `max`.
    pub label: String,
    /// One cell per scheme, in [`Table3::schemes`] order.
    pub cells: Vec<Cell>,
}

/// One of (a), (b), (c).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table3Section {
    /// `a`, `b` or `c`.
    pub key: &'static str,
    /// Its title.
    pub title: &'static str,
    /// One row per evaluation position, in plan order.
    pub rows: Vec<Table3Row>,
    /// The mean (for (a) without the first position, which is zero by definition, as the
    /// paper quotes it).
    pub mean: Table3Row,
    /// The largest magnitude.
    pub max: Table3Row,
}

/// The whole table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table3 {
    /// The columns.
    pub schemes: Vec<Scheme>,
    /// Per column, whether it is predicted rather than measured: in a study of measured data,
    /// the schemes simulated on the identified model (noise-free, so with no instrument noise
    /// floor). A predicted cell is never ranked against a measured one.
    pub predicted: Vec<bool>,
    /// (a), (b), (c).
    pub sections: Vec<Table3Section>,
}

type Metric = fn(&PositionResult) -> f64;

/// One section's key, title, metric, published values and how many leading positions its mean
/// leaves out.
type SectionSpec<'a> = (&'static str, &'static str, Metric, &'a Vec<[f64; 4]>, usize);

/// Table III of `study`.
pub fn table3(study: &Study) -> Table3 {
    let paper = PaperTable3::published();
    let schemes: Vec<Scheme> = study.results.iter().map(|r| r.scheme).collect();
    let predicted: Vec<bool> = schemes
        .iter()
        .map(|s| {
            study.measured.as_ref().is_some_and(|m| {
                !(m.table_from_measurement && (*s == Scheme::Default || *s == m.scheme))
            })
        })
        .collect();
    let marked = |row: Table3Row| marked(row, &predicted);
    let specs: [SectionSpec<'_>; 3] = [
        (
            "a",
            "(a) Centre deviation (work offset zeroed at the first position)",
            |p| p.center_deviation_um,
            &paper.center_deviation_um,
            1,
        ),
        (
            "b",
            "(b) Mean radial error",
            |p| p.mean_radial_um,
            &paper.mean_radial_um,
            0,
        ),
        (
            "c",
            "(c) Circularity (about the least-squares centre)",
            |p| p.circularity_um,
            &paper.circularity_um,
            0,
        ),
    ];
    let sections = specs
        .into_iter()
        .map(|(key, title, get, published, skip)| {
            let paper_at = |name: &str, col: usize| -> Option<f64> {
                let i = paper.positions.iter().position(|p| p == name)?;
                let v = published.get(i)?.get(scheme_column(schemes[col])?)?;
                v.is_finite().then_some(*v)
            };
            let rows: Vec<Table3Row> = study
                .plan
                .evaluation
                .positions
                .iter()
                .map(|name| {
                    let cells = study
                        .results
                        .iter()
                        .enumerate()
                        .map(|(col, r)| Cell {
                            value_um: r
                                .evaluation
                                .positions
                                .iter()
                                .find(|p| &p.test == name)
                                .map(get),
                            paper_um: paper_at(name, col),
                            best: false,
                        })
                        .collect();
                    marked(Table3Row {
                        label: name.clone(),
                        cells,
                    })
                })
                .collect();
            let summary = |label: &str, f: fn(&[f64]) -> Option<f64>| {
                let column = |col: usize, paper: bool| -> Option<f64> {
                    let v: Vec<f64> = rows
                        .iter()
                        .skip(if label == "mean" { skip } else { 0 })
                        .filter_map(|row| {
                            let c = row.cells.get(col)?;
                            if paper { c.paper_um } else { c.value_um }
                        })
                        .collect();
                    f(&v)
                };
                marked(Table3Row {
                    label: label.into(),
                    cells: (0..schemes.len())
                        .map(|col| Cell {
                            value_um: column(col, false),
                            paper_um: column(col, true),
                            best: false,
                        })
                        .collect(),
                })
            };
            let mean = summary("mean", |v| {
                (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
            });
            let max = summary("max", |v| {
                v.iter().copied().max_by(|a, b| a.abs().total_cmp(&b.abs()))
            });
            Table3Section {
                key,
                title,
                rows,
                mean,
                max,
            }
        })
        .collect();
    Table3 {
        schemes,
        predicted,
        sections,
    }
}

impl Table3 {
    /// Column `col`'s heading: the scheme, marked where it is predicted.
    pub fn heading(&self, col: usize) -> String {
        let label = self.schemes.get(col).map_or("?", |s| s.label());
        match self.predicted.get(col).copied().unwrap_or(false) {
            true => format!("{label} (predicted)"),
            false => label.to_string(),
        }
    }

    /// What the table is, in a sentence: which iteration, and which columns are predictions.
    pub fn note(&self) -> String {
        let mut s = String::from(
            "Each scheme's jig tests after its last iteration (Section IV's re-measurement): a \
             position's row is its figures in the test list at the last iteration.",
        );
        if self.predicted.iter().any(|p| *p) {
            s.push_str(
                " Columns marked (predicted) are simulated on the identified model with no \
                 instrument noise (no noise floor): they are not ranked against the measured ones.",
            );
        }
        s
    }
}

/// The paper's column of a scheme.
fn scheme_column(s: Scheme) -> Option<usize> {
    Some(s.index())
}

/// `row` with its best cells marked: the smallest magnitude at the shown precision (0.1 µm),
/// among the measured columns where `predicted` marks some as predictions.
fn marked(mut row: Table3Row, predicted: &[bool]) -> Table3Row {
    let shown = |v: f64| (v.abs() * 10.0).round();
    let ranked = |col: usize| !predicted.get(col).copied().unwrap_or(false);
    let best = row
        .cells
        .iter()
        .enumerate()
        .filter(|(col, _)| ranked(*col))
        .filter_map(|(_, c)| c.value_um)
        .filter(|v| v.is_finite())
        .map(shown)
        .fold(f64::INFINITY, f64::min);
    for (col, c) in row.cells.iter_mut().enumerate() {
        c.best = ranked(col) && c.value_um.is_some_and(|v| shown(v) == best);
    }
    row
}
