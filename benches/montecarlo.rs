//! Monte Carlo of the schemes: 500 random truths of the built-in machine and plan, each
//! through all four schemes (simulation, identification, Section IV evaluation), on all cores.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hexacal::measurement::{Scenario, TestPlan};
use hexacal::model::Machine;
use hexacal::study::montecarlo::monte_carlo;

fn montecarlo(c: &mut Criterion) {
    let (machine, plan, scenario) = (Machine::builtin(), TestPlan::builtin(), Scenario::builtin());
    let mut group = c.benchmark_group("montecarlo");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(120));
    group.bench_function("500_runs_four_schemes", |b| {
        b.iter(|| monte_carlo(&machine, &plan, &scenario, 500, 1, &|_| {}).expect("runs"))
    });
    group.finish();
}

criterion_group!(benches, montecarlo);
criterion_main!(benches);
