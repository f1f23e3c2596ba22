//! Speed of the machine history on a machine with years of records: one calibration added (24
//! parameters, their correlation, 31 source files) into a file of 500, the 500 listed (what
//! `hexacal history`, the report's section and the app's History tab read), and their trend.

use criterion::{Criterion, criterion_group, criterion_main};
use hexacal::history::sqlite::SqliteStore;
use hexacal::history::{Kind, NewRecord, Parameter, Store, trend};
use hexacal::input::InputFile;
use hexacal::model::params::{PARAM_COUNT, param_name};

/// A calibration as `calibrate --record` makes one, its data named by `n`.
fn calibration(n: usize) -> NewRecord {
    NewRecord {
        machine: "pm600-like".into(),
        serial: "SN-1".into(),
        date: format!("2026-{:02}-{:02}", n / 28 % 12 + 1, n % 28 + 1),
        kind: Kind::Calibration,
        scheme: "proposed".into(),
        plan: "table2".into(),
        sources: (0..31)
            .map(|i| InputFile {
                file: format!("/data/cal-{n}/t{i}.csv"),
                sha256: format!("{n:032x}{i:032x}"),
            })
            .collect(),
        parameters: (0..PARAM_COUNT)
            .map(|i| Parameter {
                name: param_name(i),
                value_um: (n * 31 + i) as f64 * 0.1,
                std_um: 2.0,
            })
            .collect(),
        correlation: (0..PARAM_COUNT)
            .map(|i| {
                (0..PARAM_COUNT)
                    .map(|j| f64::from(u8::from(i == j)))
                    .collect()
            })
            .collect(),
        figures: vec![
            ("residual_sigma_um".into(), 2.1),
            ("rms_um".into(), 2.0),
            ("held_out_rms_um".into(), 2.4),
        ],
        compensation_sha256: None,
        hexacal: "bench".into(),
        note: String::new(),
    }
}

fn history(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tmp");
    let mut store = SqliteStore::open(&dir.path().join("h.sqlite")).expect("open");
    for n in 0..500 {
        store.add(&calibration(n)).expect("add");
    }
    let mut g = c.benchmark_group("history");
    g.sample_size(20);
    let mut next = 500;
    g.bench_function("add one calibration to 500", |b| {
        b.iter(|| {
            next += 1;
            store.add(&calibration(next)).expect("add")
        })
    });
    // Back to 500 records for the reads.
    let mut store = SqliteStore::open(&dir.path().join("h500.sqlite")).expect("open");
    for n in 0..500 {
        store.add(&calibration(n)).expect("add");
    }
    g.bench_function("list 500 records", |b| {
        b.iter(|| store.list(Some("pm600-like")).expect("list"))
    });
    let records = store.list(None).expect("list");
    g.bench_function("trend of 500 records", |b| b.iter(|| trend(&records)));
    g.finish();
}

criterion_group!(benches, history);
criterion_main!(benches);
