//! The published verification problems 1-11 (`manta verify`), run on meshes generated here.
//!
//! Every problem builds its own mesh (unstructured where the problem allows), solves it with the
//! same model and solvers the studies use, and reports the computed quantity next to the
//! published reference. No reference value enters a computation. Each problem's module
//! ([`problems`]) states the problem (geometry, material, supports, load), its reference
//! values and tolerances; the sources:
//!
//! | # | problem | module | reference |
//! |---|---|---|---|
//! | 1 | Scordelis–Lo roof | [`problems::scordelis_lo`] | MacNeal & Harder 1985; Belytschko et al. 1985 |
//! | 2 | pinched cylinder with end diaphragms | [`problems::pinched_cylinder`] | MacNeal & Harder 1985; Belytschko et al. 1985 |
//! | 3 | pinched hemisphere with an 18 deg hole | [`problems::hemisphere`] | MacNeal & Harder 1985; Belytschko et al. 1985 |
//! | 4 | cantilever rolled up by an end moment | [`problems::cantilever`] | Sze, Liu & Lo 2004, Finite Elem. Anal. Des. 40:1551 (and the closed form) |
//! | 5 | cantilever under end shear | [`problems::cantilever`] | Sze, Liu & Lo 2004 |
//! | 6 | hinged cylindrical roof, snap-through and snap-back | [`problems::hinged_roof`] | Sze, Liu & Lo 2004 |
//! | 7 | axisymmetric snap-through of clamped shallow caps | [`problems::spherical_cap`] | Budiansky 1959; Dumir & Nath 1984; Teng & Rotter 1989 |
//! | 8 | asymmetric bifurcation of the same caps | [`problems::spherical_cap`] | Huang 1964; Teng & Rotter 1989 |
//! | 9 | inflated incompressible neo-Hookean sphere | [`problems::sphere`] | membrane solution `p = 2 mu (t0/R0)(1/s - 1/s^7)` |
//! | 10 | complete sphere under external pressure | [`problems::sphere`] | classical buckling pressure |
//! | 11 | clamped circular plate, first natural frequency | [`problems::clamped_plate`] | `omega_1 = 10.2158 sqrt(D / (rho t)) / a^2` |

pub mod axisymmetric;
pub mod decks;
pub mod linear;
pub mod meshes;
pub mod problems;

use serde::Serialize;

/// One checked quantity.
#[derive(Clone, Debug, Serialize)]
pub struct VerifyRecord {
    pub problem: String,
    pub quantity: String,
    pub reference: f64,
    pub computed: f64,
    pub rel_error: f64,
    pub tolerance: f64,
    pub passed: bool,
    /// Mesh description, e.g. "1234 nodes, 2301 triangles, unstructured".
    pub mesh: String,
    pub wall_s: f64,
}

impl VerifyRecord {
    pub fn new(
        problem: &str,
        quantity: &str,
        reference: f64,
        computed: f64,
        tolerance: f64,
        mesh: &str,
        wall_s: f64,
    ) -> Self {
        Self::with_scale(
            problem,
            quantity,
            reference,
            computed,
            tolerance,
            reference.abs(),
            mesh,
            wall_s,
        )
    }

    /// As [`VerifyRecord::new`] with the error measured relative to `max(|reference|, scale)`
    /// (for quantities whose reference value is zero).
    #[allow(clippy::too_many_arguments)]
    pub fn with_scale(
        problem: &str,
        quantity: &str,
        reference: f64,
        computed: f64,
        tolerance: f64,
        scale: f64,
        mesh: &str,
        wall_s: f64,
    ) -> Self {
        let rel_error = (computed - reference).abs() / reference.abs().max(scale);
        VerifyRecord {
            problem: problem.to_string(),
            quantity: quantity.to_string(),
            reference,
            computed,
            rel_error,
            tolerance,
            passed: rel_error.is_finite() && rel_error <= tolerance,
            mesh: mesh.to_string(),
            wall_s,
        }
    }
}

/// Mesh fineness: `Test` keeps the test suite fast, `Converged` is what `manta verify` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fidelity {
    Test,
    Converged,
}

/// Failure to run a problem at all (as opposed to a failed comparison).
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    #[error("problem {problem}: mesh: {source}")]
    Mesh {
        problem: String,
        source: manta_mesh::MeshError,
    },
    #[error("problem {problem}: model: {source}")]
    Model {
        problem: String,
        source: manta_model::ModelError,
    },
    #[error("problem {problem}: solver: {message}")]
    Solve { problem: String, message: String },
}

/// Identifiers of the problems, in the order of the table above.
pub const PROBLEMS: [u32; 11] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];

/// Runs one problem.
pub fn run(problem: u32, fidelity: Fidelity) -> Result<Vec<VerifyRecord>, VerifyError> {
    use problems::*;
    match problem {
        1 => scordelis_lo::run(fidelity),
        2 => pinched_cylinder::run(fidelity),
        3 => hemisphere::run(fidelity),
        4 => cantilever::run_end_moment(fidelity),
        5 => cantilever::run_end_shear(fidelity),
        6 => hinged_roof::run(fidelity),
        7 => spherical_cap::run_axisymmetric(fidelity),
        8 => spherical_cap::run_asymmetric(fidelity),
        9 => sphere::run_inflation(fidelity),
        10 => sphere::run_external_pressure(fidelity),
        11 => clamped_plate::run(fidelity),
        other => Err(VerifyError::Solve {
            problem: other.to_string(),
            message: "no such problem (1..=11)".into(),
        }),
    }
}

/// Parabolic refinement of a discrete extremum at index `i` of `(x, y)` samples: `(x*, y*)`.
pub(crate) fn refine_extremum(x: &[f64], y: &[f64], i: usize) -> (f64, f64) {
    if i == 0 || i + 1 >= y.len() {
        return (x[i], y[i]);
    }
    let (x0, x1, x2) = (x[i - 1], x[i], x[i + 1]);
    let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
    let d01 = (y1 - y0) / (x1 - x0);
    let d12 = (y2 - y1) / (x2 - x1);
    let a = (d12 - d01) / (x2 - x0);
    if a == 0.0 || !a.is_finite() {
        return (x1, y1);
    }
    let b = d01 - a * (x0 + x1);
    let xs = -b / (2.0 * a);
    if !(xs >= x0.min(x2) && xs <= x0.max(x2)) {
        return (x1, y1);
    }
    let ys = y1 + (xs - x1) * (d01 + a * (xs - x0));
    (xs, ys)
}

/// Linear interpolation of `y` at `x = at` on the first segment that brackets it after index `from`.
pub(crate) fn interpolate_at(x: &[f64], y: &[f64], at: f64, from: usize) -> Option<f64> {
    (from.max(1)..x.len()).find_map(|k| {
        let (a, b) = (x[k - 1], x[k]);
        ((a - at) * (b - at) <= 0.0 && a != b)
            .then(|| y[k - 1] + (y[k] - y[k - 1]) * (at - a) / (b - a))
    })
}

/// Logs path statistics (debug level).
pub(crate) fn debug_path(problem: &str, result: &manta_solvers::PathResult) {
    if log::log_enabled!(log::Level::Debug) {
        log::debug!(
            "problem {problem}: {} points, {} Newton iterations, {} cuts, {:?}, critical points {:?}, warnings {:?}",
            result.points.len(),
            result.total_iterations,
            result.step_cuts,
            result.termination,
            result.critical_points.iter().map(|c| (c.lambda_estimate, c.kind, c.bisections, c.negative_before, c.negative_after, c.located, c.bracket_lambda)).collect::<Vec<_>>(),
            result.warnings
        );
    }
}

pub(crate) fn mesh_label(mesh: &manta_mesh::TriMesh, kind: &str) -> String {
    let q = mesh.quality();
    format!(
        "{} nodes, {} triangles, {kind}, min angle {:.0} deg",
        mesh.nodes.len(),
        mesh.triangles.len(),
        q.min_angle_deg
    )
}
