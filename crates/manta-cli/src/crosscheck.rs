//! `manta crosscheck dome`: the dome cell indentation test in manta and in CalculiX on the
//! same model ([`manta_ccx::crosscheck`], where the model, the material and what the
//! comparison can show are described); this prints the summary.

use std::path::PathBuf;

use anyhow::Result;
use manta_ccx::crosscheck::{self, CrosscheckOptions, Side};
use manta_output::to_json_pretty;
use manta_studies::dome::DomeCell;

use crate::dome::DomeFlags;
use crate::export_inp::ElementArg;

#[derive(clap::Subcommand, Clone, Debug)]
pub enum CrosscheckWhat {
    /// Dome cell indentation: manta vs CalculiX.
    Dome(CrosscheckDomeArgs),
}

#[derive(clap::Args, Clone, Debug)]
pub struct CrosscheckArgs {
    #[command(subcommand)]
    pub what: CrosscheckWhat,
}

#[derive(clap::Args, Clone, Debug)]
pub struct CrosscheckDomeArgs {
    #[command(flatten)]
    pub cell: DomeFlags,
    /// Element family: shell (manta KL triangle vs CalculiX S6) or solid (C3D10 in both).
    #[arg(long, value_enum, default_value_t = CrosscheckOptions::default().element.into())]
    pub element: ElementArg,
    /// Solid elements through the thickness (2..=16; with `--element solid`).
    #[arg(long, value_name = "N", default_value_t = CrosscheckOptions::default().layers)]
    pub layers: usize,
    /// Fixed increments of the CalculiX step over the depth 2.2 h.
    #[arg(long, default_value_t = CrosscheckOptions::default().increments)]
    pub increments: usize,
    /// CalculiX automatic incrementation instead of fixed increments: increments of
    /// 2.2 h / INCREMENTS at most, cut down to this fraction of the depth where Newton does
    /// not converge (e.g. 1e-5); up to 20 x INCREMENTS increments.
    #[arg(long, allow_hyphen_values = true, value_name = "FRACTION")]
    pub ccx_min_increment: Option<f64>,
    /// Threads for CalculiX (OMP_NUM_THREADS); manta's factorisation is sequential.
    #[arg(long, default_value_t = CrosscheckOptions::default().ccx_threads)]
    pub ccx_threads: usize,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/crosscheck")]
    pub out: PathBuf,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &CrosscheckArgs) -> Result<i32> {
    let CrosscheckWhat::Dome(a) = &args.what;
    let opts = CrosscheckOptions {
        element: a.element.deck_element(),
        layers: a.layers,
        increments: a.increments,
        ccx_min_increment: a.ccx_min_increment,
        ccx_threads: a.ccx_threads,
    };
    let cell = a.cell.apply(DomeCell::default());
    opts.validate(&cell)?;
    cell.validate(false).map_err(|e| anyhow::anyhow!("{e}"))?;
    crate::cost::check_cell(&cell, false, a.cell.force)?;
    let dir = crate::outdir::open(&a.out)?;
    let summary = match crosscheck::run(&cell, &opts, dir.path(), dir.target()) {
        Ok(s) => s,
        Err(e) => return Err(crate::outdir::abandon(dir, e.into())),
    };
    for n in &summary.notes {
        eprintln!("note: {n}");
    }
    if a.json {
        println!("{}", to_json_pretty(&summary));
    } else {
        let show = |name: &str, s: &Side| {
            println!(
                "{name:>9}: peak {:?} N at {:?} mm, min {:?} N, zero crossings {:?} mm, wall {:.2} s, reached {:.3} mm ({})",
                s.peak_force_n, s.peak_displacement_mm, s.min_force_n, s.zero_crossings_mm, s.wall_s, s.final_displacement_mm, s.note
            )
        };
        show("manta", &summary.manta);
        if let Some(c) = &summary.calculix {
            show("CalculiX", c);
            println!(
                "peak force difference {:?}, zero-crossing differences {:?}, speedup (CalculiX / manta wall time) {:.1}x",
                summary.peak_force_rel_diff, summary.zero_crossings_rel_diff, summary.speedup.unwrap_or(f64::NAN)
            );
        }
        println!(
            "deck {}, plot {}",
            summary.deck,
            summary.plot.as_deref().unwrap_or("-")
        );
    }
    Ok(crate::outdir::finish(dir, 0))
}
