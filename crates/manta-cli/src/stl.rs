//! `--stl FILE` of the design subcommands: the design as a printable solid (one closed shell
//! per part, binary STL in mm), with its checks printed.

use std::path::Path;

use anyhow::{anyhow, Result};
use manta_geometry::{enclosed_volume, open_edges};
use manta_studies::sheet::{printable, SheetSetup};
use serde::Serialize;

/// What was written.
#[derive(Serialize)]
struct StlSummary {
    file: String,
    shells: usize,
    triangles: usize,
    /// Edges of any shell not shared by exactly two of its triangles (0: closed).
    open_edges: usize,
    /// Sum of the shells' enclosed volumes (the chamber shells overlap the sheet's along
    /// their circles by about t x t/2 per mm).
    volume_mm3: f64,
    mesh_size_mm: f64,
}

/// Writes the setup's printable solid to `path` and prints what it is.
pub(crate) fn export(setup: &SheetSetup, path: &Path, json: bool) -> Result<i32> {
    let shells = printable(setup).map_err(|e| anyhow!("{e}"))?;
    let triangles: Vec<[[f64; 3]; 3]> = shells.iter().flatten().copied().collect();
    manta_output::write_stl(path, &triangles, "manta printable solid, mm")?;
    let summary = StlSummary {
        file: path.display().to_string(),
        shells: shells.len(),
        triangles: triangles.len(),
        open_edges: shells.iter().map(open_edges).sum(),
        volume_mm3: shells.iter().map(enclosed_volume).sum(),
        mesh_size_mm: setup.mesh_size,
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} closed shells (sheet and chambers), {} triangles, {} open edges, \
             {:.1} mm^3, mesh {} mm",
            summary.file,
            summary.shells,
            summary.triangles,
            summary.open_edges,
            summary.volume_mm3,
            summary.mesh_size_mm
        );
    }
    Ok(i32::from(summary.open_edges > 0))
}
