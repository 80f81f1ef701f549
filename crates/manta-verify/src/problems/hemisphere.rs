//! Problem 3: pinched hemisphere with an 18 deg hole. Quadrant `x, y >= 0` with symmetry planes
//! `x = 0` and `y = 0`; free equator and hole edges; radial loads of 1 (half of 2 on each symmetry
//! plane): outward at `(R, 0, 0)`, inward at `(0, R, 0)`; `u_z` fixed at one node against rigid
//! translation. Mesh: unstructured in Mercator coordinates (conformal), `X = phi`,
//! `Y = ln tan(theta/2)` (theta the polar angle), with the size scaled by `1/(R sin theta)`.

use std::time::Instant;

use manta_model::{Load, Material, ShellModel, ShellSpec};

use crate::{linear::linear_solution, mesh_label, meshes, Fidelity, VerifyError, VerifyRecord};

pub const REFERENCE: f64 = 0.0924;

pub fn deflection(h: f64) -> Result<(f64, String), VerifyError> {
    let (r, t) = (10.0, 0.04);
    let theta0 = 18f64.to_radians();
    let y0 = (theta0 / 2.0).tan().ln();
    let y1 = 0.0; // equator: ln tan(pi/4) = 0
    let err = |e| VerifyError::Mesh {
        problem: "3".into(),
        source: e,
    };
    let width = std::f64::consts::FRAC_PI_2;
    let flat = meshes::rectangle(width, y1 - y0, |p| {
        let theta = 2.0 * (p[1] + y0).exp().atan();
        h / (r * theta.sin())
    })
    .map_err(err)?;
    let mesh = meshes::snap_zero(
        flat.map(|p| {
            let phi = p[0];
            let theta = 2.0 * (p[1] + y0).exp().atan();
            [
                r * theta.sin() * phi.cos(),
                r * theta.sin() * phi.sin(),
                r * theta.cos(),
            ]
        }),
        1e-9,
    );
    let label = mesh_label(&mesh, "unstructured");
    let a = mesh.nearest_node([r, 0.0, 0.0]);
    let b = mesh.nearest_node([0.0, r, 0.0]);
    let mut spec = ShellSpec::new(
        mesh,
        t,
        Material::StVenantKirchhoff {
            youngs: 6.825e7,
            poisson: 0.3,
        },
    );
    let tol = 1e-9;
    spec.symmetry_plane(0, 0.0, tol);
    spec.symmetry_plane(1, 0.0, tol);
    spec.constraints.push((a, 2, 0.0));
    spec.loads.push(Load::NodalForce {
        node: a,
        force: [1.0, 0.0, 0.0],
        scaled: true,
    });
    spec.loads.push(Load::NodalForce {
        node: b,
        force: [0.0, -1.0, 0.0],
        scaled: true,
    });
    let mut model = ShellModel::new(spec).map_err(|e| VerifyError::Model {
        problem: "3".into(),
        source: e,
    })?;
    let u = linear_solution(&mut model, 1.0).map_err(|m| VerifyError::Solve {
        problem: "3".into(),
        message: m,
    })?;
    Ok((u[3 * a], label))
}

pub fn run(fidelity: Fidelity) -> Result<Vec<VerifyRecord>, VerifyError> {
    let h = match fidelity {
        Fidelity::Test => 0.5,
        Fidelity::Converged => 0.2,
    };
    let start = Instant::now();
    let (w, label) = deflection(h)?;
    Ok(vec![VerifyRecord::new(
        "3 pinched hemisphere",
        "radial displacement at a load point",
        REFERENCE,
        w,
        0.02,
        &label,
        start.elapsed().as_secs_f64(),
    )])
}
