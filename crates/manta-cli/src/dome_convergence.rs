//! `manta dome convergence`: the dome study on a sequence of element sizes, with the relative
//! change of the peak force, zero crossings and inversion pressure from mesh to mesh
//! ([`manta_studies::dome::convergence::run`], which says how a study resumes). This opens
//! `--out` (locked while a run uses it, not replaced as a whole: it holds the finished work),
//! runs each mesh's dome study into `OUT/mesh_<size>/` (replaced as a whole once its study is
//! done) and prints the table.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use manta_studies::dome::convergence::{
    self, ConvergenceOptions, ConvergenceSummary, MeshProgress, MeshStudy, CSV_FILE,
};
use manta_studies::dome::DomeCell;

use crate::dome::{run_study, with_default, DomeArgs, DomeFlags};

/// Default output directory.
const DEFAULT_OUT: &str = "out/dome_convergence";

/// Flags of `manta dome convergence`.
#[derive(clap::Args, Clone, Debug)]
pub struct ConvergenceArgs {
    #[command(flatten)]
    cell: DomeFlags,
    /// Dome element sizes (mm), coarse to fine, comma separated.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_delimiter = ',',
        value_name = "LIST",
        default_values_t = ConvergenceOptions::default().meshes
    )]
    meshes: Vec<f64>,
    /// Also run the pneumatic inversion test on every mesh.
    #[arg(long)]
    pneumatic: bool,
    /// Converged when the change over the last two meshes is below this (percent).
    #[arg(long, allow_hyphen_values = true, value_name = "PERCENT", default_value_t = ConvergenceOptions::default().tolerance_percent)]
    tolerance: f64,
    #[arg(long, value_name = "DIR", help = with_default("Output directory", DEFAULT_OUT))]
    out: Option<PathBuf>,
    /// Print the summary as JSON on stdout (and nothing else on stdout).
    #[arg(long)]
    json: bool,
    /// No progress indicator.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// `manta dome convergence`.
pub fn run(args: &ConvergenceArgs) -> Result<i32> {
    if args.cell.mesh_size_given() {
        bail!("invalid --mesh-size with `manta dome convergence`: give the sizes with --meshes");
    }
    let opts = ConvergenceOptions {
        meshes: args.meshes.clone(),
        pneumatic: args.pneumatic,
        tolerance_percent: args.tolerance,
    };
    let base = args.cell.apply(DomeCell::default());
    opts.validate(&base).map_err(|e| anyhow!("{e}"))?;
    for cell in opts.cells(&base) {
        crate::cost::check_cell(&cell, args.pneumatic, args.cell.force)?;
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT));
    let dir = crate::outdir::open_resumable(&out)?;
    let out = dir.path().to_path_buf();
    let csv_path = out.join(CSV_FILE);
    let bar = crate::progress::counter(
        args.quiet || args.json,
        args.meshes.len() as u64,
        "{bar:30} {pos}/{len} meshes {msg} [{elapsed}]",
    );
    let mut progress = |p: MeshProgress| match p {
        MeshProgress::Running(m) => bar.set_message(format!("mesh {m} mm")),
        MeshProgress::Finished(_) => bar.inc(1),
    };
    let mut study = |cell: &DomeCell, mesh_dir: &Path| -> Result<Option<MeshStudy>> {
        let mut study_args = DomeArgs::default();
        study_args.json = true;
        study_args.quiet = true;
        study_args.cell.force = args.cell.force;
        let mesh_dir = crate::outdir::open(mesh_dir)?;
        let Some(study) = run_study(cell, &study_args, args.pneumatic, &mesh_dir)? else {
            crate::outdir::finish(mesh_dir, 1);
            eprintln!(
                "error: the study on mesh {} mm failed; the finished meshes are kept in {}",
                cell.mesh_size,
                csv_path.display()
            );
            return Ok(None);
        };
        let code = crate::outdir::finish(mesh_dir, study.code);
        Ok(Some(MeshStudy {
            summary: study.summary,
            code,
        }))
    };
    let done = convergence::run(&base, &opts, &out, &mut progress, &mut study);
    bar.finish_and_clear();
    let done = done?;
    if let Some(e) = &done.plot_error {
        eprintln!("error: writing the convergence plot: {e}");
    }
    if args.json {
        println!("{}", manta_output::to_json_pretty(&done.summary));
    } else {
        print_table(&done.summary, &out);
    }
    Ok(done.code)
}

fn print_table(s: &ConvergenceSummary, out: &Path) {
    print!("{:<24}", "mesh size (mm)");
    for r in &s.rows {
        print!("{:>14}", r.mesh_size_mm);
    }
    println!("{:>14}", "last change");
    print!("{:<24}", "nodes");
    for r in &s.rows {
        print!("{:>14}", r.nodes);
    }
    println!();
    print!("{:<24}", "classification");
    for r in &s.rows {
        print!("{:>14}", r.classification);
    }
    println!();
    for q in &s.quantities {
        print!("{:<24}", q.quantity);
        for v in &q.values {
            match v {
                Some(v) => print!("{v:>14.5}"),
                None => print!("{:>14}", "-"),
            }
        }
        match q.changes.last().copied().flatten() {
            Some(c) => {
                let mark = if c.abs() < s.tolerance_percent / 100.0 {
                    "ok"
                } else {
                    "NOT converged"
                };
                println!("{:>+13.2}% {mark}", 100.0 * c);
            }
            None => println!("{:>14}", "-"),
        }
    }
    print!("{:<24}", "Newton iterations");
    for r in &s.rows {
        print!("{:>14}", r.newton_iterations);
    }
    println!();
    print!("{:<24}", "wall (s)");
    for r in &s.rows {
        match r.wall_s {
            Some(w) => print!("{w:>14.1}"),
            None => print!("{:>14}", "-"),
        }
    }
    println!();
    println!(
        "\n{} (tolerance {} % on the change over the last two meshes)",
        if s.converged {
            "converged"
        } else {
            "NOT converged"
        },
        s.tolerance_percent
    );
    println!(
        "files: {0}/convergence.csv, convergence_meta.json, convergence.json, convergence.png, \
         mesh_<size>/",
        out.display()
    );
}
