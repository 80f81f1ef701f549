//! `manta bench sheet`: the engine on multi-dome sheets. A sheet of `rows x cols` paper cells
//! (22 mm, t 0.75, R 8, h 6.5, chambers on, one inlet per row of cells; the short edge at
//! `x = -11` clamped, the rest free) is solved in two stages:
//!
//! * `stable`: from every dome mirrored through its base plane, the stable state by energy
//!   minimisation, certified;
//! * `inflate`: the first row's chambers inflated from the as-made sheet through their
//!   inversions, held and vented ([`manta_studies::protocols::inflate_and_vent`]).
//!
//! Each case prints DOFs, numeric factorisations, wall time and peak memory (resident set,
//! reset before each case), and the exponent of wall time against DOFs fitted over the cases
//! of each stage.

use std::time::Instant;

use anyhow::{bail, Result};
use manta_geometry::{DomeSpec, SheetDesign};
use manta_linalg::phases;
use manta_model::Material;
use manta_studies::protocols::{inflate_and_vent, relax_to_stable, InflationOptions};
use manta_studies::sheet::{Sheet, SheetSetup};
use serde::Serialize;

/// Flags of `manta bench sheet`.
#[derive(clap::Args, Clone, Debug)]
pub struct BenchSheetArgs {
    /// Cells along x (with --rows: one case; without both: 1x1, 1x5, 3x3, 5x5).
    #[arg(long)]
    cols: Option<usize>,
    /// Cells along y.
    #[arg(long)]
    rows: Option<usize>,
    /// Element size on the domes and the sheet (mm).
    #[arg(long, default_value_t = 0.8, allow_hyphen_values = true)]
    mesh_size: f64,
    /// Stages to run: stable, inflate (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = vec!["stable".to_string(), "inflate".to_string()])]
    stages: Vec<String>,
    /// Print JSON instead of the table.
    #[arg(long)]
    json: bool,
}

/// One case of the benchmark.
#[derive(Serialize, Clone, Debug)]
pub struct SheetCase {
    pub rows: usize,
    pub cols: usize,
    pub stage: String,
    pub dofs: usize,
    pub factorizations: u64,
    pub wall_s: f64,
    #[serde(rename = "peak_memory_MB")]
    pub peak_memory_mb: Option<f64>,
    /// What the stage found (inverted domes, stability, events).
    pub result: String,
}

#[derive(Serialize)]
struct Report {
    cases: Vec<SheetCase>,
    /// Fitted exponent of wall time against DOFs, per stage.
    exponent: Vec<(String, Option<f64>)>,
}

/// Peak resident set (MB) since the last [`reset_peak_memory`], from `/proc` (Linux).
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Resets the kernel's peak resident set of this process (Linux; no-op elsewhere).
fn reset_peak_memory() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn paper_sheet(rows: usize, cols: usize, mesh_size: f64) -> Result<Sheet> {
    let design = SheetDesign::grid(rows, cols, 22.0, &[DomeSpec::paper(6.5)]);
    Ok(Sheet::build(SheetSetup {
        design,
        material: Material::StVenantKirchhoff {
            youngs: 26.0,
            poisson: 0.45,
        },
        density: 1.22e-9,
        mesh_size,
        sheet_size_factor: 1.0,
        clamped_segments: vec![3],
        gravity: None,
        liquid_density: 0.0,
    })?)
}

fn run_case(rows: usize, cols: usize, stage: &str, mesh_size: f64) -> Result<SheetCase> {
    reset_peak_memory();
    let before = phases::snapshot();
    let start = Instant::now();
    let mut sheet = paper_sheet(rows, cols, mesh_size)?;
    let dofs = sheet.model.num_nodes() * 3;
    let result = match stage {
        "stable" => {
            let all = vec![true; sheet.domes()];
            let u0 = sheet.mirrored(&all);
            let r = relax_to_stable(&mut sheet, &u0, 0.0)?;
            let n = r.inverted.iter().filter(|&&i| i).count();
            format!(
                "{n} of {} domes inverted, {} (negative pivots {}), energy {:.3} mJ",
                sheet.domes(),
                if r.stable { "stable" } else { "unstable" },
                r.negative_pivots,
                r.strain_energy_mj
            )
        }
        "inflate" => {
            let u0 = vec![0.0; dofs];
            let r = inflate_and_vent(&mut sheet, &[0], &u0, &InflationOptions::default())?;
            let events: Vec<String> = r
                .events
                .iter()
                .map(|e| format!("{:.1} kPa: {:?}", e.pressure_kpa, e.inverted))
                .collect();
            let vented = r.vented.as_ref().map_or("not vented".to_string(), |v| {
                format!(
                    "vented: {} inverted, {}",
                    v.inverted.iter().filter(|&&i| i).count(),
                    if v.stable { "stable" } else { "unstable" }
                )
            });
            format!(
                "events [{}]; {vented}; rise {} points ({}), vent {} points; {}",
                events.join("; "),
                r.rise.len(),
                r.rise_end,
                r.vented.as_ref().map_or(0, |v| v.path.len()),
                r.notes.join("; ")
            )
        }
        other => bail!("invalid stage `{other}`: expected stable or inflate"),
    };
    let totals = phases::snapshot().since(&before);
    Ok(SheetCase {
        rows,
        cols,
        stage: stage.to_string(),
        dofs,
        factorizations: totals.factorizations,
        wall_s: start.elapsed().as_secs_f64(),
        peak_memory_mb: peak_memory_mb(),
        result,
    })
}

/// Least-squares slope of `ln wall` against `ln dofs` (None with fewer than two sizes).
fn exponent(cases: &[&SheetCase]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = cases
        .iter()
        .map(|c| ((c.dofs as f64).ln(), c.wall_s.max(1e-9).ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (pts.len() >= 2 && sxx > 0.0).then(|| sxy / sxx)
}

/// Runs the benchmark.
pub fn run(args: &BenchSheetArgs) -> Result<i32> {
    let sizes: Vec<(usize, usize)> = match (args.rows, args.cols) {
        (Some(r), Some(c)) => vec![(r, c)],
        (None, None) => vec![(1, 1), (1, 5), (3, 3), (5, 5)],
        _ => bail!("invalid --rows/--cols: give both, or neither for the default cases"),
    };
    if let Some(&(r, c)) = sizes
        .iter()
        .find(|(r, c)| *r == 0 || *c == 0 || r * c > 100)
    {
        bail!("invalid sheet {r} x {c}: expected 1 <= rows, cols and rows x cols <= 100 cells");
    }
    let mut cases = Vec::new();
    for stage in &args.stages {
        for &(rows, cols) in &sizes {
            eprintln!("[bench sheet] {rows} x {cols}, {stage} ...");
            cases.push(run_case(rows, cols, stage, args.mesh_size)?);
        }
    }
    let exponent: Vec<(String, Option<f64>)> = args
        .stages
        .iter()
        .map(|s| {
            let of: Vec<&SheetCase> = cases.iter().filter(|c| &c.stage == s).collect();
            (s.clone(), exponent(&of))
        })
        .collect();
    let report = Report { cases, exponent };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(0);
    }
    println!(
        "{:>5} {:>5} {:>8} {:>8} {:>6} {:>9} {:>10}  result",
        "rows", "cols", "stage", "dofs", "facts", "wall(s)", "peak(MB)"
    );
    for c in &report.cases {
        println!(
            "{:>5} {:>5} {:>8} {:>8} {:>6} {:>9.2} {:>10.1}  {}",
            c.rows,
            c.cols,
            c.stage,
            c.dofs,
            c.factorizations,
            c.wall_s,
            c.peak_memory_mb.unwrap_or(f64::NAN),
            c.result
        );
    }
    for (s, e) in &report.exponent {
        match e {
            Some(e) => println!("{s}: wall time ~ DOFs^{e:.2}"),
            None => println!("{s}: one size, no exponent"),
        }
    }
    Ok(0)
}
