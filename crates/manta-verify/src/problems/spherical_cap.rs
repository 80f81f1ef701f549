//! Problems 7 and 8: clamped shallow spherical caps under external pressure, full
//! (non-axisymmetric) unstructured models. `lambda = p / p_cl` through a cavity closed by the
//! base plane `z = 0` (through the origin, so it adds nothing to the volume).
//! Shallow-shell parameter `lambda_s = 2 [3 (1 - nu^2)]^(1/4) sqrt(H/t)`.

use std::time::Instant;

use manta_mesh::{circle_polygon, mesh_planar, PlanarDomain};
use manta_model::{Cavity, CavityControl, EdgeCondition, Material, ShellModel, ShellSpec};
use manta_solvers::{
    trace_path, ArcLengthKind, CriticalKind, PathControl, PathOptions, Problem, StepDecision,
    Termination,
};

use crate::{mesh_label, Fidelity, VerifyError, VerifyRecord};

/// First critical point of a clamped cap traced by pressure control.
pub struct CapResult {
    pub pressure_ratio: f64,
    pub kind: CriticalKind,
    pub negative_before: usize,
    pub negative_after: usize,
    /// Circumferential wave number of the null vector (0 = axisymmetric).
    pub wave_number: usize,
    pub label: String,
}

pub fn first_critical_point(lambda_s: f64, nu: f64, h_rel: f64) -> Result<CapResult, VerifyError> {
    let (a, t, youngs) = (10.0, 0.1, 1.0e4);
    let rise = t * (lambda_s / (2.0 * (3.0 * (1.0 - nu * nu)).powf(0.25))).powi(2);
    let rho = (a * a + rise * rise) / (2.0 * rise);
    let p_cl = 2.0 * youngs * t * t / (rho * rho * (3.0 * (1.0 - nu * nu)).sqrt());
    let h = h_rel * a;
    let segments = (2.0 * std::f64::consts::PI * a / h).ceil() as usize;
    let domain = PlanarDomain {
        outer: circle_polygon([0.0, 0.0], a, segments),
        holes: vec![],
        constraints: vec![],
    };
    let flat = mesh_planar(&domain, &|_| h, 1_000_000).map_err(|e| VerifyError::Mesh {
        problem: "7/8".into(),
        source: e,
    })?;
    let mesh = flat.map(|p| {
        let r2 = (p[0] * p[0] + p[1] * p[1]).min(a * a);
        [p[0], p[1], (rho * rho - r2).sqrt() - (rho - rise)]
    });
    let label = mesh_label(&mesh, "unstructured, full cap");
    let on_rim = move |p: [f64; 3]| ((p[0] * p[0] + p[1] * p[1]).sqrt() - a).abs() < 1e-6 * a;
    let triangles = mesh.triangles.clone();
    let mut spec = ShellSpec::new(
        mesh,
        t,
        Material::StVenantKirchhoff {
            youngs,
            poisson: nu,
        },
    );
    spec.fix_nodes_where(on_rim, &[0, 1, 2]);
    spec.edges_where(on_rim, EdgeCondition::Clamped);
    spec.cavities.push(Cavity {
        name: "under the cap".into(),
        triangles,
        control: CavityControl::Pressure {
            reference_pressure: -p_cl,
            scaled: true,
        },
    });
    let mut model = ShellModel::new(spec).map_err(|e| VerifyError::Model {
        problem: "7/8".into(),
        source: e,
    })?;
    let n = model.num_dofs();
    // arc length scaled by the linear response to a tenth of p_cl
    let u_lin =
        crate::linear::linear_solution(&mut model, 0.1).map_err(|m| VerifyError::Solve {
            problem: "7/8".into(),
            message: m,
        })?;
    let ds = u_lin.iter().map(|v| v * v).sum::<f64>().sqrt();
    let control = PathControl::ArcLength {
        initial_step: ds,
        min_step: 1e-3 * ds,
        max_step: ds,
        kind: ArcLengthKind::Cylindrical,
    };
    let mut opts = PathOptions {
        max_steps: 200,
        stop_on_critical: true,
        lambda_max: 1.6,
        critical_tolerance: 1e-3,
        ..PathOptions::default()
    };
    opts.newton.max_iter = 15;
    let result = trace_path(&mut model, &vec![0.0; n], 0.0, control, &opts, &mut |_| {
        StepDecision::Continue
    });
    crate::debug_path("7/8", &result);
    let Termination::CriticalPoint { index } = result.termination else {
        return Err(VerifyError::Solve {
            problem: "7/8".into(),
            message: format!("no critical point found: {:?}", result.termination),
        });
    };
    let cp = &result.critical_points[index];
    let wave_number = cp
        .null_vectors
        .first()
        .map(|v| wave_number(&model, v, 0.5 * a))
        .unwrap_or(0);
    Ok(CapResult {
        pressure_ratio: cp.lambda_estimate,
        kind: cp.kind,
        negative_before: cp.negative_before,
        negative_after: cp.negative_after,
        wave_number,
        label,
    })
}

/// Circumferential wave number of the vertical component of `mode` on the ring of nodes
/// nearest radius `r`: half the number of sign changes around the ring.
fn wave_number(model: &ShellModel, mode: &[f64], r: f64) -> usize {
    let width = 0.08 * r;
    let mut ring: Vec<(f64, f64)> = model
        .mesh
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, p)| ((p[0] * p[0] + p[1] * p[1]).sqrt() - r).abs() < width)
        .map(|(k, p)| (p[1].atan2(p[0]), mode[3 * k + 2]))
        .collect();
    ring.sort_by(|x, y| x.0.total_cmp(&y.0));
    let scale = ring.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
    let signs: Vec<bool> = ring
        .iter()
        .filter(|x| x.1.abs() > 0.05 * scale)
        .map(|x| x.1 > 0.0)
        .collect();
    if signs.is_empty() {
        return 0;
    }
    let changes = (0..signs.len())
        .filter(|&k| signs[k] != signs[(k + 1) % signs.len()])
        .count();
    changes / 2
}

fn h_rel(fidelity: Fidelity) -> f64 {
    match fidelity {
        Fidelity::Test => 0.07,
        Fidelity::Converged => 0.035,
    }
}

/// Problem 7: axisymmetric snap-through pressure, nu = 0.3 (Budiansky 1959).
pub fn run_axisymmetric(fidelity: Fidelity) -> Result<Vec<VerifyRecord>, VerifyError> {
    let mut out = Vec::new();
    for (lambda_s, reference) in [(4.0, 0.578), (5.0, 0.629)] {
        let start = Instant::now();
        let c = first_critical_point(lambda_s, 0.3, h_rel(fidelity))?;
        let mut rec = VerifyRecord::new(
            "7 clamped cap snap-through",
            &format!(
                "p/p_cl at the limit point, lambda={lambda_s} ({:?}, n={}, pivots {}->{})",
                c.kind, c.wave_number, c.negative_before, c.negative_after
            ),
            reference,
            c.pressure_ratio,
            0.05,
            &c.label,
            start.elapsed().as_secs_f64(),
        );
        rec.passed &= c.kind == CriticalKind::LimitPoint;
        out.push(rec);
    }
    Ok(out)
}

/// Problem 8: asymmetric bifurcation before the axisymmetric limit point, nu = 1/3 (Huang 1964).
pub fn run_asymmetric(fidelity: Fidelity) -> Result<Vec<VerifyRecord>, VerifyError> {
    let mut out = Vec::new();
    for (lambda_s, reference, n_ref) in [(7.0, 0.760, 3), (8.0, 0.766, 4)] {
        let start = Instant::now();
        let c = first_critical_point(lambda_s, 1.0 / 3.0, h_rel(fidelity))?;
        let mut rec = VerifyRecord::new(
            "8 clamped cap bifurcation",
            &format!("p/p_cl at the first critical point, lambda={lambda_s} ({:?}, n={} [ref {n_ref}], pivots {}->{})", c.kind, c.wave_number, c.negative_before, c.negative_after),
            reference,
            c.pressure_ratio,
            0.05,
            &c.label,
            start.elapsed().as_secs_f64(),
        );
        rec.passed &= c.kind == CriticalKind::Bifurcation && c.negative_after > c.negative_before;
        out.push(rec);
    }
    Ok(out)
}
