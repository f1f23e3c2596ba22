//! `hexacal program`: the part program of each test's capture, one `<test>.ngc` a test.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexacal::measurement::ballbar::check_test_reachable;
use hexacal::measurement::gcode::capture_program;

#[derive(Args)]
pub struct ProgramArgs {
    /// Test plan file (default: the built-in Table II plan).
    #[arg(long, value_name = "FILE")]
    plan: Option<PathBuf>,
    /// Machine file (default: built-in); the programs are checked against its workspace.
    #[arg(long, value_name = "FILE")]
    machine: Option<PathBuf>,
    /// Only this test (default: every test of the plan).
    #[arg(long, value_name = "NAME")]
    test: Option<String>,
    /// Folder to write `<test>.ngc` into (no existing program is overwritten).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

pub fn run(a: ProgramArgs) -> Result<()> {
    let machine = super::machine_or_builtin(&a.machine)?;
    let plan = super::plan_or_builtin(&a.plan)?;
    let tests = match &a.test {
        Some(name) => vec![plan.resolve(name).with_context(|| {
            format!(
                "--test: unknown test `{name}`: the plan has {}",
                plan.test_names().join(", ")
            )
        })?],
        None => plan.resolved_tests(),
    };
    let files: Vec<(PathBuf, String)> = tests
        .iter()
        .map(|t| {
            // The circle and the start pose, which sits the feed-in beyond it.
            check_test_reachable(&machine, t, plan.radius_mm, 720)?;
            check_test_reachable(&machine, t, plan.radius_mm + plan.capture.feed_in_mm, 8)?;
            let text = capture_program(&machine, &plan, t, env!("CARGO_PKG_VERSION"));
            Ok((a.out.join(format!("{}.ngc", t.name)), text))
        })
        .collect::<Result<_>>()?;
    // Nothing is written if any program would overwrite a file.
    if let Some((p, _)) = files.iter().find(|(p, _)| p.exists()) {
        bail!("{}: file exists; choose another --out folder", p.display());
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create folder", a.out.display()))?;
    for (p, text) in &files {
        std::fs::write(p, text).with_context(|| format!("{}: cannot write", p.display()))?;
    }
    println!(
        "wrote {} capture programs to {} (plan {}, machine {})",
        files.len(),
        a.out.display(),
        plan.name,
        machine.name
    );
    Ok(())
}
