//! Writers shared by the sheet studies: ParaView series of states of a [`Sheet`].

use std::path::{Path, PathBuf};

use manta_output::{PvdSeries, SurfaceFrame};

use crate::sheet::Sheet;
use crate::StudyError;

/// One state of a series: its time (any increasing parameter: pressure, step, state number)
/// and full displacements.
pub struct StateFrame<'a> {
    pub time: f64,
    pub u: &'a [f64],
}

/// Indices of about `count` frames evenly spread over `0..n` (first and last included).
fn spread(n: usize, count: usize) -> Vec<usize> {
    if n <= count {
        return (0..n).collect();
    }
    let mut out: Vec<usize> = (0..count)
        .map(|k| ((k as f64) * (n - 1) as f64 / (count - 1).max(1) as f64).round() as usize)
        .collect();
    out.dedup();
    out
}

/// Writes `name.pvd` with at most `max_frames` of `frames` (the deformed sheet, its
/// displacement and the part of every triangle). Times that do not increase are replaced by
/// the frame numbers.
pub fn write_states_pvd(
    sheet: &Sheet,
    dir: &Path,
    name: &str,
    frames: &[StateFrame],
    max_frames: usize,
) -> Result<PathBuf, StudyError> {
    let mesh = &sheet.mesh.mesh;
    let part: Vec<f64> = sheet.mesh.part.iter().map(|&p| p as f64).collect();
    let picked = spread(frames.len(), max_frames.max(2));
    let increasing = picked
        .windows(2)
        .all(|w| frames[w[1]].time > frames[w[0]].time);
    let mut pvd = PvdSeries::new(dir, name)?;
    for (k, &i) in picked.iter().enumerate() {
        let u = frames[i].u;
        let disp: Vec<[f64; 3]> = (0..mesh.nodes.len())
            .map(|n| [u[3 * n], u[3 * n + 1], u[3 * n + 2]])
            .collect();
        let deformed: Vec<[f64; 3]> = mesh
            .nodes
            .iter()
            .zip(&disp)
            .map(|(x, d)| [x[0] + d[0], x[1] + d[1], x[2] + d[2]])
            .collect();
        let time = if increasing { frames[i].time } else { k as f64 };
        pvd.add(
            time,
            &SurfaceFrame {
                nodes: &deformed,
                triangles: &mesh.triangles,
                point_vectors: vec![("displacement_mm", &disp)],
                point_scalars: Vec::new(),
                cell_scalars: vec![("part", &part)],
            },
        )?;
    }
    Ok(pvd.finish()?)
}

/// Writes `plot` as `dir/name.png` and `dir/name.svg` and adds both to `files`.
pub fn write_plot_pair(
    dir: &Path,
    name: &str,
    plot: &manta_output::LinePlot,
    files: &mut Vec<PathBuf>,
) -> Result<(), StudyError> {
    let png = dir.join(format!("{name}.png"));
    let svg = dir.join(format!("{name}.svg"));
    manta_output::write_plot(plot, &png, Some(&svg))?;
    files.push(png);
    files.push(svg);
    Ok(())
}
