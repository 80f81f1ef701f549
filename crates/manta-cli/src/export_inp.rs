//! `manta export-inp`: writes a model manta builds as an ABAQUS/CalculiX deck that both run
//! unchanged (and `manta solve` reads back): the dome cell indentation test, or a
//! verification shell problem of `manta_verify`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use manta_ccx::export::{dome_deck, DeckElement, DomeDeckOptions};
use manta_inp::writer::render;
use manta_studies::dome::DomeCell;

use crate::dome::DomeFlags;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ElementArg {
    /// Shell triangles (S3, or S6 with --quadratic).
    Shell,
    /// 10-node tetrahedra through the thickness (C3D10).
    Solid,
}

impl ElementArg {
    pub fn deck_element(self) -> DeckElement {
        match self {
            ElementArg::Shell => DeckElement::Shell,
            ElementArg::Solid => DeckElement::Solid,
        }
    }
}

impl From<DeckElement> for ElementArg {
    fn from(e: DeckElement) -> Self {
        match e {
            DeckElement::Shell => ElementArg::Shell,
            DeckElement::Solid => ElementArg::Solid,
        }
    }
}

#[derive(clap::Subcommand, Clone, Debug)]
pub enum ExportWhat {
    /// The dome cell indentation test (clamped or pinned cell edges, apex patch pushed down by
    /// 2.2 h in fixed increments).
    Dome(DomeExportArgs),
    /// A verification problem of `manta verify` (1: Scordelis-Lo, 5: cantilever end shear) on
    /// the mesh `manta verify` uses.
    Benchmark(BenchmarkExportArgs),
}

#[derive(clap::Args, Clone, Debug)]
pub struct ExportArgs {
    #[command(subcommand)]
    pub what: ExportWhat,
}

#[derive(clap::Args, Clone, Debug)]
pub struct DomeExportArgs {
    #[command(flatten)]
    pub cell: DomeFlags,
    /// Element family.
    #[arg(long, value_enum, default_value_t = DomeDeckOptions::default().element.into())]
    pub element: ElementArg,
    /// Solid elements through the thickness (2..=16; with `--element solid`).
    #[arg(long, value_name = "N", default_value_t = DomeDeckOptions::default().layers)]
    pub layers: usize,
    /// Quadratic shells (S6, mid-side nodes on the sphere for dome edges, on the chord
    /// elsewhere) instead of S3.
    #[arg(long)]
    pub quadratic: bool,
    /// Increments of the indentation step (fixed size; the default is 40 per h over the depth
    /// 2.2 h).
    #[arg(long, default_value_t = DomeDeckOptions::default().increments)]
    pub increments: usize,
    /// Output deck.
    #[arg(long, value_name = "FILE", default_value = "out/export/dome.inp")]
    pub out: PathBuf,
}

#[derive(clap::Args, Clone, Debug)]
pub struct BenchmarkExportArgs {
    /// Problem number (1 or 5).
    #[arg(long)]
    pub problem: u32,
    /// Use the mesh of `manta verify` (converged) instead of the test mesh.
    #[arg(long)]
    pub converged: bool,
    #[arg(long, value_name = "FILE", default_value = "out/export/benchmark.inp")]
    pub out: PathBuf,
}

/// Checks `--out` (a file path whose directory can be created) before the deck is built.
fn check_out(path: &Path) -> Result<()> {
    let shown = manta_output::shorten(&path.display().to_string());
    if path.as_os_str().is_empty() || path.file_name().is_none() {
        bail!("invalid --out '{shown}': expected a file path");
    }
    if path.is_dir() {
        bail!("invalid --out '{shown}': it is a directory, expected a file path");
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("invalid --out '{shown}': cannot create its directory"))?;
    }
    Ok(())
}

/// Writes the deck whole or not at all (temp file + rename).
fn write(path: &Path, text: &str) -> Result<()> {
    manta_output::write_file_atomic(path, text.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

pub fn run(args: &ExportArgs) -> Result<i32> {
    match &args.what {
        ExportWhat::Dome(a) => {
            let cell = a.cell.apply(DomeCell::default());
            cell.validate(false).map_err(|e| anyhow::anyhow!("{e}"))?;
            crate::cost::check_cell(&cell, false, a.cell.force)?;
            check_out(&a.out)?;
            let opts = DomeDeckOptions {
                element: a.element.deck_element(),
                quadratic: a.quadratic,
                layers: a.layers,
                increments: a.increments,
            };
            let d = dome_deck(&cell, &opts)?;
            write(&a.out, &render(&d.deck))?;
            println!(
                "wrote {} ({} nodes, {} corner nodes, patch {} nodes, depth {} mm in {} increments)",
                a.out.display(),
                d.deck.nodes.len(),
                d.corner_nodes,
                d.patch_nodes,
                d.depth_mm,
                a.increments
            );
        }
        ExportWhat::Benchmark(a) => {
            check_out(&a.out)?;
            let text = match (a.problem, a.converged) {
                (1, false) => manta_verify::decks::scordelis_lo(0.9)?,
                (1, true) => manta_verify::decks::scordelis_lo(0.35)?,
                (5, false) => manta_verify::decks::cantilever_end_shear(0.1)?,
                (5, true) => manta_verify::decks::cantilever_end_shear(0.05)?,
                (p, _) => bail!("invalid --problem {p}: decks exist for problems 1 and 5 (problem 4's follower end moment needs rotational DOFs)"),
            };
            write(&a.out, &text)?;
            println!("wrote {}", a.out.display());
        }
    }
    Ok(0)
}
