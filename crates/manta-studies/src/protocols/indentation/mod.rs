//! Indentation test of a dome (any model of it, shell or solid, through [`Indentable`]): the
//! nodes of a small patch at the apex are pushed down
//! together (vertical displacement `d = lambda` prescribed, in-plane free) from 0 to `2.2 h`,
//! traced by arc-length in `(u, lambda)` so that snap-backs in `d` are followed too.
//! Curve: apex displacement (mm), indenter force (N), strain energy (mJ), negative pivots.
//! A displacement step that lands on an equilibrium with negative pivots (the symmetric path
//! past a bifurcation) is left as a test machine leaves it: the state is pushed along its most
//! unstable mode and relaxed by energy minimisation at the same displacement (or a step or two
//! on, where a stalled minimisation is retried), and the path goes on from that stable state (a
//! jump in the curve from the last stable point; the unstable landing point is dropped). So
//! every mesh follows the stable branch after a bifurcation, not whichever branch its
//! round-off picks.
//! Then the inverted zero-force state is released (patch free) and certified.

use std::time::Instant;

use manta_geometry::DesignMesh;
use manta_solvers::{
    follow_stable_path, newton_solve, stability_certificate, NewtonOptions, SnapBackTracing,
    StabilityOptions, StablePath, StablePathEnd, StablePathOptions, StablePoint, StepDecision,
};
use serde::Serialize;

pub mod classify;
pub mod indentable;

pub use classify::{classify, curve_features, Classification, CurveFeatures};
pub use indentable::Indentable;

use crate::StudyError;

/// One converged point of the indentation path.
#[derive(Clone, Debug, Serialize)]
pub struct CurvePoint {
    pub displacement_mm: f64,
    pub force_n: f64,
    pub energy_mj: f64,
    pub negative_pivots: Option<usize>,
}

/// The released inverted equilibrium.
#[derive(Clone, Debug, Serialize)]
pub struct InvertedState {
    pub apex_displacement_mm: f64,
    pub energy_mj: f64,
    pub negative_pivots: usize,
    pub smallest_eigenvalues: Vec<f64>,
    pub stable: bool,
}

/// Options of the indentation test.
#[derive(Clone, Debug)]
pub struct IndentationOptions {
    /// Final displacement as a multiple of the dome height.
    pub depth_factor: f64,
    /// Displacement steps per dome height (the nominal step).
    pub steps_per_height: f64,
    pub max_steps: usize,
    /// Arc-length steps a trace of a snap-back may take before the path jumps instead; 0
    /// jumps at once (what a displacement-controlled test machine does).
    pub snap_back_steps: usize,
}

impl Default for IndentationOptions {
    fn default() -> Self {
        IndentationOptions {
            depth_factor: 2.2,
            steps_per_height: 40.0,
            max_steps: 600,
            snap_back_steps: 0,
        }
    }
}

/// Everything the indentation test computed.
pub struct IndentationResult {
    pub curve: Vec<CurvePoint>,
    /// Full displacement vectors of the curve points (for VTU output).
    pub states: Vec<Vec<f64>>,
    pub features: CurveFeatures,
    pub classification: Classification,
    pub inverted: Option<InvertedState>,
    /// Strain energy of the unstable zero-force state (the top of the barrier between ground
    /// and inverted states); an upper bound (highest traced energy before the inverted state)
    /// when the path jumped over that state.
    pub energy_barrier_mj: Option<f64>,
    pub nodes: usize,
    pub dofs: usize,
    pub newton_iterations: usize,
    pub wall_s: f64,
    /// How the path ended and went, in words ("completed (...)" when the final depth was
    /// reached).
    pub termination: String,
    /// How the path ended.
    pub path_end: StablePathEnd,
    /// Curve indices reached by a jump (a snap-through at fixed displacement): the segment
    /// `k - 1 -> k` is not an equilibrium path.
    pub jump_ends: Vec<usize>,
    pub mesh: DesignMesh,
    pub min_angle_deg: f64,
}

fn interpolate(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

/// The path in words: how it ended, the snap-backs traced, the jumps and the notes.
fn path_summary(path: &StablePath) -> String {
    let jumps = path.jump_starts();
    let mut text = path.end.to_string();
    if path.end.completed() && (path.snap_backs_traced > 0 || !jumps.is_empty()) {
        text = format!(
            "completed ({} snap-back(s) traced by arc-length, jumps at displacement {:?} mm)",
            path.snap_backs_traced, jumps
        );
    }
    for note in &path.notes {
        text = format!("{text}; {note}");
    }
    text
}

/// The indentation test on any model of a dome of `height` (mm; the depth and step scale with
/// it), shell or solid: `patch` in the model's node numbering, `release` builds the model with
/// the patch free.
pub fn run_model<M: Indentable>(
    height: f64,
    opts: &IndentationOptions,
    start: Instant,
    mut model: M,
    mesh: DesignMesh,
    patch: &[usize],
    release: impl Fn(&DesignMesh) -> Result<M, StudyError>,
) -> Result<IndentationResult, StudyError> {
    let n = model.num_dofs();
    let depth = opts.depth_factor * height;
    let mut path_opts = StablePathOptions::new(depth, height / opts.steps_per_height);
    path_opts.max_points = opts.max_steps;
    path_opts.snap_back = (opts.snap_back_steps > 0).then(|| SnapBackTracing {
        max_steps: opts.snap_back_steps,
        ..SnapBackTracing::default()
    });
    let path = follow_stable_path(&mut model, &vec![0.0; n], 0.0, &path_opts, &mut |p| {
        log::debug!(
            "indentation: {:?} to {:.5} mm, negative pivots {:?}",
            p.arrival,
            p.lambda,
            p.negative_pivots
        );
        StepDecision::Continue
    });
    log::debug!(
        "indentation: {} points, factorisations {:?}",
        path.points.len(),
        path.factorizations
    );
    let (curve, states) = curve_of(&model, &path, patch)?;
    let jump_ends = path.jump_ends();
    let d: Vec<f64> = curve.iter().map(|c| c.displacement_mm).collect();
    let f: Vec<f64> = curve.iter().map(|c| c.force_n).collect();
    let features = curve_features(&d, &f, 1e-3, &jump_ends);

    let inverted = release_inverted(&model, &path, &features, &mesh, height, &release)?;
    let classification = classify(
        &features,
        inverted.as_ref().map(|s| s.stable),
        path.end.completed(),
    );
    let energy_barrier_mj = energy_barrier(&features, &curve);
    Ok(IndentationResult {
        nodes: model.node_count(),
        dofs: n,
        newton_iterations: path.iterations,
        jump_ends,
        wall_s: start.elapsed().as_secs_f64(),
        termination: path_summary(&path),
        path_end: path.end.clone(),
        min_angle_deg: mesh.min_angle_deg,
        curve,
        states,
        features,
        classification,
        inverted,
        energy_barrier_mj,
        mesh,
    })
}

/// The force–displacement curve of `path` (the patch force is minus the sum of the patch
/// nodes' vertical residuals, the reaction of the indenter) with the strain energy, and the
/// mid-surface displacement of every point.
fn curve_of<M: Indentable>(
    model: &M,
    path: &StablePath,
    patch: &[usize],
) -> Result<(Vec<CurvePoint>, Vec<Vec<f64>>), StudyError> {
    let mut curve = Vec::with_capacity(path.points.len());
    let mut states = Vec::with_capacity(path.points.len());
    for p in &path.points {
        let r = model
            .full_residual(&p.u, p.lambda)
            .map_err(|e| StudyError::solve("indentation (reaction)", e.to_string()))?;
        let energy = model.total_strain_energy(&p.u, p.lambda)?;
        let force: f64 = patch.iter().map(|&k| -r[3 * k + 2]).sum();
        curve.push(CurvePoint {
            displacement_mm: p.lambda,
            force_n: force,
            energy_mj: energy,
            negative_pivots: p.negative_pivots,
        });
        states.push(model.surface_displacement(&p.u, p.lambda));
    }
    Ok((curve, states))
}

/// Releases the zero-force states on the inverted side of the curve (the patch free, Newton at
/// zero load from the interpolated state) and certifies them, until one is a stable inverted
/// state (its apex more than `height` down); the last one released otherwise.
fn release_inverted<M: Indentable>(
    model: &M,
    path: &StablePath,
    features: &CurveFeatures,
    mesh: &DesignMesh,
    height: f64,
    release: &impl Fn(&DesignMesh) -> Result<M, StudyError>,
) -> Result<Option<InvertedState>, StudyError> {
    let mut inverted: Option<InvertedState> = None;
    // Release each zero-force candidate on the inverted side until one is a stable inverted state.
    for &(k, s) in &features.rising_crossings {
        let full = |p: &StablePoint| model.full_displacement(&p.u, p.lambda);
        let guess = interpolate(&full(&path.points[k]), &full(&path.points[k + 1]), s);
        let mut released = release(mesh)?;
        let mut u = guess;
        let mut lambda = 0.0;
        let nopts = NewtonOptions {
            max_iter: 40,
            ..NewtonOptions::default()
        };
        if newton_solve(&mut released, &mut u, &mut lambda, None, &nopts).is_err() {
            continue;
        }
        let cert = stability_certificate(&mut released, &u, 0.0, &StabilityOptions::default())
            .map_err(|e| StudyError::solve("stability certificate", e.to_string()))?;
        let apex = mesh.apex_nodes[0];
        let apex_d = -released.surface_displacement(&u, 0.0)[3 * apex + 2];
        let state = InvertedState {
            apex_displacement_mm: apex_d,
            energy_mj: released.total_strain_energy(&u, 0.0)?,
            negative_pivots: cert.negative,
            smallest_eigenvalues: cert.eigenvalues.clone(),
            stable: cert.stable && apex_d > height,
        };
        let stable = state.stable;
        if inverted.is_none() || stable {
            inverted = Some(state);
        }
        if stable {
            break;
        }
    }
    Ok(inverted)
}

/// The energy barrier (mJ): the strain energy at the unstable zero-force state that tops it;
/// where the path jumped over it, the highest strain energy of the traced states before the
/// inverted state bounds it above.
fn energy_barrier(features: &CurveFeatures, curve: &[CurvePoint]) -> Option<f64> {
    features
        .barrier_crossing
        .map(|(k, s)| curve[k].energy_mj + s * (curve[k + 1].energy_mj - curve[k].energy_mj))
        .or_else(|| {
            features.inverted_crossing.map(|(k, _)| {
                curve[..=k]
                    .iter()
                    .map(|c| c.energy_mj)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
        })
}
