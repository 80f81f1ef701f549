//! Pneumatic test of a dome cell: the cell as a [`PvSubject`] (its chamber the one cavity, the
//! dome's apex watched, the dome mirrored through its base as the last release start), run by
//! the protocol [`crate::protocols::pv_test`], which documents the stages.

use std::time::Instant;

use manta_geometry::DesignMesh;
use manta_model::ShellModel;
use manta_solvers::Problem;

use super::cell::DomeCell;
pub(crate) use crate::protocols::pv_test::kind_name;
pub use crate::protocols::pv_test::{
    cap_volume, Certificate, PneumaticOptions, PneumaticResult, PvPoint, PvSubject, StageNote,
    VentedState, AMBIENT_MPA,
};
use crate::{protocols::pv_test, StudyError};

/// Runs the pneumatic test of `cell`.
pub fn run(cell: &DomeCell, opts: &PneumaticOptions) -> Result<PneumaticResult, StudyError> {
    let start = Instant::now();
    let mesh = cell.mesh(true)?;
    let model = cell.pneumatic_model(&mesh, None)?;
    let apex = mesh.apex_nodes[0];
    let subject = PvSubject {
        mirrored: mirrored_dome(&model, &mesh, apex, cell.radius),
        model,
        mesh,
        apex,
        height: cell.height,
        thickness: cell.thickness,
        cap_volume: cap_volume(cell.radius, cell.height),
    };
    let mut result = pv_test::run(subject, opts)?;
    result.wall_s = start.elapsed().as_secs_f64();
    Ok(result)
}

/// The displacement that mirrors the dome through its base plane (`z -> -z` on the sheet's
/// nodes within `radius` of the apex and above the base; the chamber is not moved).
fn mirrored_dome(model: &ShellModel, mesh: &DesignMesh, apex: usize, radius: f64) -> Vec<f64> {
    let mut u: Vec<f64> = vec![0.0; model.num_dofs()];
    // nodes of the sheet part (the dome cap belongs to it; the chamber does not)
    let mut on_sheet = vec![false; mesh.mesh.nodes.len()];
    for (t, &p) in mesh.mesh.triangles.iter().zip(&mesh.part) {
        if p == 0 {
            for &v in t {
                on_sheet[v] = true;
            }
        }
    }
    let centre = mesh.mesh.nodes[apex];
    for (k, x) in mesh.mesh.nodes.iter().enumerate() {
        let r = ((x[0] - centre[0]).powi(2) + (x[1] - centre[1]).powi(2)).sqrt();
        if on_sheet[k] && r < radius && x[2] > 0.0 && !model.fixed[3 * k + 2] {
            u[3 * k + 2] = -2.0 * x[2];
        }
    }
    u
}
