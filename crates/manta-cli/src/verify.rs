//! `manta verify`: the verification problems of `manta_verify` (problems 1-11, their published
//! references in its crate doc) as a table (or JSON), and mesh convergence tables.

use anyhow::{bail, Result};
use manta_verify::{Fidelity, VerifyRecord, PROBLEMS};
use serde::Serialize;

#[derive(clap::Args)]
pub struct VerifyArgs {
    /// Problems to run (default: all, 1-11).
    #[arg(long = "problem", short = 'p')]
    problems: Vec<u32>,
    /// Use the coarser meshes of the test suite.
    #[arg(long)]
    fast: bool,
    /// Print mesh convergence tables (Scordelis-Lo roof, pinched hemisphere) instead.
    #[arg(long)]
    convergence: bool,
    /// Print a JSON array on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long, short = 'q')]
    quiet: bool,
}

#[derive(Serialize)]
struct JsonRecord<'a> {
    problem: &'a str,
    quantity: &'a str,
    reference: f64,
    computed: f64,
    rel_error: f64,
    tolerance: f64,
    passed: bool,
    mesh: &'a str,
    wall_s: f64,
}

fn progress(quiet: bool, len: u64) -> indicatif::ProgressBar {
    crate::progress::counter(quiet, len, "{bar:30} {pos}/{len} {msg} [{elapsed}]")
}

pub fn run(args: &VerifyArgs) -> Result<i32> {
    if args.convergence {
        return convergence(args);
    }
    let problems: Vec<u32> = if args.problems.is_empty() {
        PROBLEMS.to_vec()
    } else {
        args.problems.clone()
    };
    if let Some(bad) = problems.iter().find(|p| !PROBLEMS.contains(p)) {
        bail!("invalid --problem {bad}: expected one of 1..=11");
    }
    let fidelity = if args.fast {
        Fidelity::Test
    } else {
        Fidelity::Converged
    };
    let bar = progress(args.quiet, problems.len() as u64);
    let mut records: Vec<VerifyRecord> = Vec::new();
    let mut errors = Vec::new();
    for p in &problems {
        bar.set_message(format!("problem {p}"));
        match manta_verify::run(*p, fidelity) {
            Ok(r) => records.extend(r),
            Err(e) => errors.push(e.to_string()),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if args.json {
        let out: Vec<JsonRecord> = records
            .iter()
            .map(|r| JsonRecord {
                problem: &r.problem,
                quantity: &r.quantity,
                reference: r.reference,
                computed: r.computed,
                rel_error: r.rel_error,
                tolerance: r.tolerance,
                passed: r.passed,
                mesh: &r.mesh,
                wall_s: r.wall_s,
            })
            .collect();
        println!("{}", manta_output::to_json_pretty(&out));
    } else {
        print_table(&records);
    }
    for e in &errors {
        eprintln!("error: {e}");
    }
    let failed = records.iter().filter(|r| !r.passed).count();
    if !args.json {
        println!(
            "\n{} passed, {} failed",
            records.len() - failed,
            failed + errors.len()
        );
    }
    Ok(if failed == 0 && errors.is_empty() {
        0
    } else {
        1
    })
}

/// Five decimals, or five significant digits in scientific notation for small magnitudes.
fn number(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-2 {
        format!("{v:.4e}")
    } else {
        format!("{v:.5}")
    }
}

fn print_table(records: &[VerifyRecord]) {
    println!(
        "{:<34} {:<78} {:>11} {:>11} {:>9} {:>6} {:>8} {:>5}  mesh",
        "problem", "quantity", "reference", "computed", "rel.err", "tol", "wall_s", "pass"
    );
    for r in records {
        println!(
            "{:<34} {:<78} {:>11} {:>11} {:>9.2e} {:>6.3} {:>8.2} {:>5}  {}",
            r.problem,
            r.quantity,
            number(r.reference),
            number(r.computed),
            r.rel_error,
            r.tolerance,
            r.wall_s,
            if r.passed { "yes" } else { "NO" },
            r.mesh
        );
    }
}

fn convergence(args: &VerifyArgs) -> Result<i32> {
    use manta_verify::problems::{hemisphere, scordelis_lo};
    let sizes_roof = [2.0, 1.4, 1.0, 0.7, 0.5, 0.35];
    let sizes_hemi = [1.0, 0.7, 0.5, 0.35, 0.25, 0.18];
    let bar = progress(args.quiet, (sizes_roof.len() + sizes_hemi.len()) as u64);
    let mut rows = Vec::new();
    for &h in &sizes_roof {
        let t = std::time::Instant::now();
        let (w, mesh) = scordelis_lo::deflection(h)?;
        rows.push((
            "Scordelis-Lo roof",
            h,
            w,
            scordelis_lo::REFERENCE,
            mesh,
            t.elapsed().as_secs_f64(),
        ));
        bar.inc(1);
    }
    for &h in &sizes_hemi {
        let t = std::time::Instant::now();
        let (w, mesh) = hemisphere::deflection(h)?;
        rows.push((
            "pinched hemisphere",
            h,
            w,
            hemisphere::REFERENCE,
            mesh,
            t.elapsed().as_secs_f64(),
        ));
        bar.inc(1);
    }
    bar.finish_and_clear();
    if args.json {
        #[derive(Serialize)]
        struct Row<'a> {
            problem: &'a str,
            element_size: f64,
            computed: f64,
            reference: f64,
            rel_error: f64,
            mesh: &'a str,
            wall_s: f64,
        }
        let out: Vec<Row> = rows
            .iter()
            .map(|r| Row {
                problem: r.0,
                element_size: r.1,
                computed: r.2,
                reference: r.3,
                rel_error: (r.2 - r.3).abs() / r.3,
                mesh: &r.4,
                wall_s: r.5,
            })
            .collect();
        println!("{}", manta_output::to_json_pretty(&out));
    } else {
        println!(
            "{:<20} {:>8} {:>12} {:>11} {:>9}  mesh",
            "problem", "h", "computed", "reference", "rel.err"
        );
        for r in &rows {
            println!(
                "{:<20} {:>8.3} {:>12.6} {:>11.5} {:>9.2e}  {}",
                r.0,
                r.1,
                r.2,
                r.3,
                (r.2 - r.3).abs() / r.3,
                r.4
            );
        }
    }
    Ok(0)
}
