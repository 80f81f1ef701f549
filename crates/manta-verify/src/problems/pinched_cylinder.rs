//! Problem 2: pinched cylinder with end diaphragms. Octant: axis along y, `x = R sin(phi)`,
//! `z = R cos(phi)`, `phi in [0, 90 deg]`, `y in [0, L/2]`, diaphragm at `y = 0`, symmetry planes
//! `x = 0`, `z = 0`, `y = L/2`; load `P/4` at `(0, L/2, R)` towards the axis. The mesh is graded
//! towards the load point.

use std::time::Instant;

use manta_model::{Load, Material, ShellModel, ShellSpec};

use crate::{linear::linear_solution, mesh_label, meshes, Fidelity, VerifyError, VerifyRecord};

pub const REFERENCE: f64 = 1.8248e-5;

pub fn deflection(h_min: f64, growth: f64) -> Result<(f64, String), VerifyError> {
    let (r, l, t) = (300.0, 600.0, 3.0);
    let arc = r * std::f64::consts::FRAC_PI_2;
    let err = |e| VerifyError::Mesh {
        problem: "2".into(),
        source: e,
    };
    let h_max = 12.0 * h_min;
    let flat = meshes::rectangle(arc, l / 2.0, |p| {
        let d = (p[0] * p[0] + (p[1] - l / 2.0).powi(2)).sqrt();
        (h_min + growth * d).min(h_max)
    })
    .map_err(err)?;
    let mesh = meshes::roll_onto_cylinder(&flat, r);
    let label = mesh_label(&mesh, "unstructured, graded");
    let load_node = mesh.nearest_node([0.0, l / 2.0, r]);
    let mut spec = ShellSpec::new(
        mesh,
        t,
        Material::StVenantKirchhoff {
            youngs: 3e6,
            poisson: 0.3,
        },
    );
    let tol = 1e-9;
    spec.fix_nodes_where(|p| p[1].abs() < tol, &[0, 2]);
    spec.symmetry_plane(1, l / 2.0, tol);
    spec.symmetry_plane(0, 0.0, tol);
    spec.symmetry_plane(2, 0.0, tol);
    spec.loads.push(Load::NodalForce {
        node: load_node,
        force: [0.0, 0.0, -0.25],
        scaled: true,
    });
    let mut model = ShellModel::new(spec).map_err(|e| VerifyError::Model {
        problem: "2".into(),
        source: e,
    })?;
    let u = linear_solution(&mut model, 1.0).map_err(|m| VerifyError::Solve {
        problem: "2".into(),
        message: m,
    })?;
    Ok((-u[3 * load_node + 2], label))
}

pub fn run(fidelity: Fidelity) -> Result<Vec<VerifyRecord>, VerifyError> {
    let (h, g) = match fidelity {
        Fidelity::Test => (3.0, 0.15),
        Fidelity::Converged => (1.0, 0.08),
    };
    let start = Instant::now();
    let (w, label) = deflection(h, g)?;
    Ok(vec![VerifyRecord::new(
        "2 pinched cylinder",
        "radial deflection under the load",
        REFERENCE,
        w,
        0.03,
        &label,
        start.elapsed().as_secs_f64(),
    )])
}
