//! Problem 1: Scordelis–Lo roof (MacNeal & Harder 1985). Quarter model: cylinder axis along y,
//! `x = R sin(phi)`, `z = R cos(phi)`, `phi in [0, 40 deg]`, `y in [0, L/2]`. Rigid diaphragm at
//! `y = 0` (`u_x = u_z = 0`), symmetry planes `x = 0` and `y = L/2`, free straight edge at 40 deg.

use std::time::Instant;

use manta_model::{Load, Material, ShellModel, ShellSpec};

use crate::{linear::linear_solution, mesh_label, meshes, Fidelity, VerifyError, VerifyRecord};

pub const REFERENCE: f64 = 0.3024;

/// Vertical deflection of the free edge at mid-length for element size `h` (in arc length).
pub fn deflection(h: f64) -> Result<(f64, String), VerifyError> {
    let (r, l, t) = (25.0, 50.0, 0.25);
    let phi_max = 40f64.to_radians();
    let err = |e| VerifyError::Mesh {
        problem: "1".into(),
        source: e,
    };
    let flat = meshes::rectangle(r * phi_max, l / 2.0, |_| h).map_err(err)?;
    let mesh = meshes::roll_onto_cylinder(&flat, r);
    let label = mesh_label(&mesh, "unstructured");
    let tip = mesh.nearest_node([r * phi_max.sin(), l / 2.0, r * phi_max.cos()]);
    let mut spec = ShellSpec::new(
        mesh,
        t,
        Material::StVenantKirchhoff {
            youngs: 4.32e8,
            poisson: 0.0,
        },
    );
    let tol = 1e-9;
    spec.fix_nodes_where(|p| p[1].abs() < tol, &[0, 2]);
    spec.symmetry_plane(1, l / 2.0, tol);
    spec.symmetry_plane(0, 0.0, tol);
    spec.loads.push(Load::AreaLoad {
        traction: [0.0, 0.0, -90.0],
        elements: None,
        scaled: true,
    });
    let mut model = ShellModel::new(spec).map_err(|e| VerifyError::Model {
        problem: "1".into(),
        source: e,
    })?;
    let u = linear_solution(&mut model, 1.0).map_err(|m| VerifyError::Solve {
        problem: "1".into(),
        message: m,
    })?;
    Ok((-u[3 * tip + 2], label))
}

pub fn run(fidelity: Fidelity) -> Result<Vec<VerifyRecord>, VerifyError> {
    let h = match fidelity {
        Fidelity::Test => 0.9,
        Fidelity::Converged => 0.35,
    };
    let start = Instant::now();
    let (w, label) = deflection(h)?;
    Ok(vec![VerifyRecord::new(
        "1 Scordelis-Lo roof",
        "midside free-edge deflection",
        REFERENCE,
        w,
        0.02,
        &label,
        start.elapsed().as_secs_f64(),
    )])
}
