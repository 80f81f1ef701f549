//! `manta bench dome`: where the time of the indentation study goes, mesh by mesh.
//!
//! For every dome element size the full indentation study (`manta dome`: the stable path with
//! jumps, release and certificate, and writing its files into a temporary directory) is run
//! and timed, and the wall time is split by phase ([`manta_linalg::phases`]): residual and
//! tangent assembly, factorisation (numeric and symbolic), solves, eigen estimates,
//! certificates and output (each exclusive of the phases nested in it), with the rest as
//! "other"; the numeric factorisations are counted. On the same model the phases of one full
//! Newton iteration are also timed separately (median of `--repeats`, at the first
//! displacement step `h / 40` from the flat state): residual, tangent, factorisation, solve.
//!
//! Wall times are those of whatever else the machine is doing; compare ratios from one run.

use std::time::Instant;

use anyhow::{bail, Result};
use manta_linalg::{phases, LdltSolver, Phase, PhaseTotals};
use manta_solvers::Problem;
use manta_studies::dome::indentation::{self, IndentationOptions};
use manta_studies::dome::report::{self, DomeSummary};
use manta_studies::dome::DomeCell;
use serde::Serialize;

use crate::bench::{median, tangent};
use crate::dome::DomeFlags;

/// Flags of `manta bench dome`.
#[derive(clap::Args, Clone, Debug)]
pub struct BenchDomeArgs {
    #[command(flatten)]
    cell: DomeFlags,
    /// Dome element sizes (mm), comma separated.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', value_name = "LIST", default_values_t = vec![DomeCell::default().mesh_size])]
    meshes: Vec<f64>,
    /// Repeats of each phase timing (the median is reported).
    #[arg(long, default_value_t = crate::bench::DEFAULT_REPEATS)]
    repeats: usize,
    /// Print JSON rows instead of the table.
    #[arg(long)]
    json: bool,
}

/// One mesh of the benchmark.
#[derive(Serialize, Clone, Debug)]
pub struct BenchDomeRow {
    pub mesh_size_mm: f64,
    pub nodes: usize,
    pub dofs: usize,
    /// Numeric factorisations of the whole study.
    pub factorizations: u64,
    pub newton_iterations: usize,
    /// Study and output, seconds.
    pub wall_s: f64,
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: Option<f64>,
    pub classification: String,
    /// The wall time by phase (seconds, exclusive), `other` the unaccounted rest.
    pub split_s: PhaseSplit,
    /// Share of the wall time in named phases.
    pub accounted_share: f64,
    /// Stored entries of the tangent (upper triangle) and of the factor `L`.
    pub tangent_entries: usize,
    pub factor_entries: usize,
    /// One Newton iteration at the first step, by phase (ms).
    pub residual_ms: f64,
    pub tangent_ms: f64,
    pub factorization_ms: f64,
    pub solve_ms: f64,
}

/// Seconds per phase of a run.
#[derive(Serialize, Clone, Debug)]
pub struct PhaseSplit {
    /// Residual plus tangent assembly.
    pub assembly: f64,
    pub residual: f64,
    pub tangent: f64,
    pub factorization: f64,
    pub solves: f64,
    pub eigen_estimates: f64,
    pub certificates: f64,
    pub output: f64,
    pub other: f64,
}

impl PhaseSplit {
    fn of(totals: &PhaseTotals, wall_s: f64) -> Self {
        let x = |p| totals.exclusive(p);
        PhaseSplit {
            assembly: x(Phase::Residual) + x(Phase::Tangent),
            residual: x(Phase::Residual),
            tangent: x(Phase::Tangent),
            factorization: x(Phase::Factorization),
            solves: x(Phase::Solve),
            eigen_estimates: x(Phase::Eigen),
            certificates: x(Phase::Certificate),
            output: x(Phase::Output),
            other: (wall_s - totals.accounted()).max(0.0),
        }
    }
}

fn timed_ms(repeats: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    let mut t = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let s = Instant::now();
        f()?;
        t.push(1e3 * s.elapsed().as_secs_f64());
    }
    Ok(median(t))
}

fn bench_mesh(cell: &DomeCell, repeats: usize) -> Result<BenchDomeRow> {
    let (mut model, _mesh, _patch) = cell.indentation_model()?;
    let n = model.num_dofs();
    let pattern = model.pattern();
    let mut solver = LdltSolver::new(&pattern)?;
    solver.set_parallel(false);
    let (u, lambda) = (
        vec![0.0; n],
        cell.height / IndentationOptions::default().steps_per_height,
    );
    let (mut r, mut q) = (vec![0.0; n], vec![0.0; n]);
    let residual_ms = timed_ms(repeats, || {
        model.residual(&u, lambda, &mut r, &mut q)?;
        Ok(())
    })?;
    let mut values = vec![0.0; pattern.nnz()];
    let tangent_ms = timed_ms(repeats, || tangent(&mut model, &u, lambda, &mut values))?;
    let factorization_ms = timed_ms(repeats, || {
        solver.factorize(&values)?;
        Ok(())
    })?;
    let mut rhs = r.clone();
    let solve_ms = timed_ms(repeats, || {
        rhs.copy_from_slice(&r);
        solver.solve_in_place(&mut rhs)?;
        Ok(())
    })?;
    let out = std::env::temp_dir().join(format!(
        "manta-bench-dome-{}-{}",
        std::process::id(),
        cell.mesh_size
    ));
    let before = phases::snapshot();
    let start = Instant::now();
    let study = indentation::run(cell, &IndentationOptions::default())?;
    report::write_indentation(&study, cell, &out)?;
    report::write_summary(&DomeSummary::from_indentation(&study, cell), &out)?;
    let wall_s = start.elapsed().as_secs_f64();
    let totals = phases::snapshot().since(&before);
    // Best effort: a leftover temporary directory is harmless.
    let _ = std::fs::remove_dir_all(&out);
    Ok(BenchDomeRow {
        mesh_size_mm: cell.mesh_size,
        nodes: study.nodes,
        dofs: study.dofs,
        factorizations: totals.factorizations,
        newton_iterations: study.newton_iterations,
        wall_s,
        peak_force_n: study.features.peak.map(|(_, f)| f),
        classification: study.classification.as_str().to_string(),
        split_s: PhaseSplit::of(&totals, wall_s),
        accounted_share: totals.accounted() / wall_s,
        tangent_entries: pattern.nnz(),
        factor_entries: solver.factor_len(),
        residual_ms,
        tangent_ms,
        factorization_ms,
        solve_ms,
    })
}

fn format_table(cell: &DomeCell, rows: &[BenchDomeRow]) -> String {
    let mut s = format!(
        "indentation study, h = {} mm, t = {} mm, R = {} mm; wall time by phase (s)\n",
        cell.height, cell.thickness, cell.radius
    );
    s.push_str(&format!(
        "{:>9} {:>6} {:>6} {:>6} {:>6} {:>8} {:>8} {:>8} {:>8} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8} {:>9}\n",
        "mesh(mm)", "nodes", "dofs", "facts", "its", "wall", "assembly", "factor", "solves",
        "eigen", "certif", "output", "other", "named", "iter(ms)", "peak(N)"
    ));
    for r in rows {
        let p = &r.split_s;
        s.push_str(&format!(
            "{:>9.3} {:>6} {:>6} {:>6} {:>6} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>6.0}% {:>8.1} {:>9.4}\n",
            r.mesh_size_mm,
            r.nodes,
            r.dofs,
            r.factorizations,
            r.newton_iterations,
            r.wall_s,
            p.assembly,
            p.factorization,
            p.solves,
            p.eigen_estimates,
            p.certificates,
            p.output,
            p.other,
            100.0 * r.accounted_share,
            r.residual_ms + r.tangent_ms + r.factorization_ms + r.solve_ms,
            r.peak_force_n.unwrap_or(f64::NAN)
        ));
    }
    s.push_str(
        "facts = numeric factorisations of the study; named = share of the wall time in the named \
         phases; iter = residual + tangent + factorisation + solve of one Newton iteration at the \
         first step\n",
    );
    s
}

/// Runs the benchmark and prints the table (or JSON rows).
pub fn run(args: &BenchDomeArgs) -> Result<i32> {
    if args.repeats == 0 {
        bail!("invalid --repeats = 0: must be >= 1");
    }
    if args.cell.mesh_size_given() {
        bail!("invalid --mesh-size with `manta bench dome`: give the sizes with --meshes");
    }
    if args.meshes.is_empty() {
        bail!("invalid --meshes: give at least one element size (mm)");
    }
    let mut rows = Vec::with_capacity(args.meshes.len());
    let mut last = DomeCell::default();
    for &m in &args.meshes {
        let cell = args.cell.apply(DomeCell {
            mesh_size: m,
            ..DomeCell::default()
        });
        cell.validate(false)?;
        eprintln!("[bench dome] mesh {m} mm ...");
        rows.push(bench_mesh(&cell, args.repeats)?);
        last = cell;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", format_table(&last, &rows));
    }
    Ok(0)
}
