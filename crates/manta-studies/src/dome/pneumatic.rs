//! Pneumatic test of a dome cell: the cavity between the dome and its chamber is inflated, which
//! pushes the dome down through the sheet (the apex goes from `+h` to about `-h`).
//!
//! Three stages, each keeping what it computed when a later one fails:
//!
//! 1. **Pressure control**: the cavity pressure `p = lambda * 1 kPa` is traced from 0 by
//!    cylindrical arc-length, stopping at the first critical point, where the pressurised dome
//!    loses stability: that pressure is the *inversion pressure*, whether the point is a limit
//!    point (pressure maximum of the symmetric branch) or an asymmetric bifurcation before it
//!    (the kind is reported; with rigid base folds tall domes bifurcate first). No critical point
//!    up to `max_pressure_kpa` means no snap (`None`). Just past it, the snap at fixed pressure
//!    is followed by energy minimisation from the critical state pushed along its null vector.
//! 2. **Volume control**: the cavity volume is prescribed step by step (the pressure is the free
//!    Lagrange multiplier), which passes the pressure maximum; the p–V curve is recorded until
//!    the apex is `2 h` down or the volume has grown by `volume_factor` cap volumes.
//! 3. **Vent**: from the last volume-controlled state the pressure is lowered to 0 under load
//!    control. A limit point on the way down means the dome snaps back (final state "ground",
//!    `u = 0`); otherwise the state at `p = 0` is "inverted" if the apex is below the sheet.
//!    When the volume-controlled path ends on an unstable branch, the snapped state of stage 1 is
//!    vented instead: energy minimisation at `p = 0` from it finds the stable state the cell
//!    settles in (inverted if that exists, ground otherwise).
//!    The final state is certified vented (pressure model at `p = 0`) and sealed (isothermal gas
//!    at ambient pressure and the final volume).
//!
//! Apex displacements are positive downward (`-u_z` of the apex node), in mm; pressures are
//! gauge pressures in kPa; volumes in mm^3.

use std::time::Instant;

use manta_geometry::DesignMesh;
use manta_model::{cavity, ShellModel, VolumeControl};
use manta_solvers::{
    linear_response, minimize_energy, stability_certificate, trace_path, ArcLengthKind,
    ConstraintFactory, CriticalKind, CustomStep, MinimizeOptions, PathControl, PathOptions,
    PathResult, Problem, StabilityCertificate, StabilityOptions, StepConstraint, StepDecision,
    Termination,
};
use serde::Serialize;

use super::cell::DomeCell;
use crate::StudyError;

/// Ambient (atmospheric) pressure, absolute (MPa).
pub const AMBIENT_MPA: f64 = 0.101325;

/// Options of the pneumatic test.
#[derive(Clone, Debug)]
pub struct PneumaticOptions {
    /// Pressure-control stage stops (no snap) at this gauge pressure (kPa).
    pub max_pressure_kpa: f64,
    /// Volume-control stage covers this many dome-cap volumes.
    pub volume_factor: f64,
    /// Nominal number of volume steps over the whole volume change.
    pub volume_steps: usize,
    /// Arc-length size of the pressure stage: about this many steps per dome height of apex
    /// displacement (from the linear response).
    pub steps_per_height: f64,
    /// Number of load steps of the vent stage.
    pub vent_steps: usize,
    /// Maximum number of steps of each stage.
    pub max_steps: usize,
    /// Full displacement states are kept for every `keep_every`-th point (and the last one).
    pub keep_every: usize,
}

impl Default for PneumaticOptions {
    fn default() -> Self {
        PneumaticOptions {
            max_pressure_kpa: 500.0,
            volume_factor: 2.2,
            volume_steps: 60,
            steps_per_height: 40.0,
            vent_steps: 40,
            max_steps: 600,
            keep_every: 5,
        }
    }
}

/// One converged point of a pneumatic path.
#[derive(Clone, Debug, Serialize)]
pub struct PvPoint {
    pub pressure_kpa: f64,
    pub volume_mm3: f64,
    /// Downward apex displacement (mm).
    pub apex_displacement_mm: f64,
    pub negative_pivots: Option<usize>,
}

/// Stability certificate of a final state (plain data).
#[derive(Clone, Debug, Serialize)]
pub struct Certificate {
    pub negative_pivots: usize,
    pub zero_pivots: usize,
    pub stable: bool,
    /// Eigenvalues of the tangent nearest zero (ascending magnitude).
    pub smallest_eigenvalues: Vec<f64>,
    pub relative_residual: f64,
    pub is_equilibrium: bool,
}

impl From<&StabilityCertificate> for Certificate {
    fn from(c: &StabilityCertificate) -> Self {
        Certificate {
            negative_pivots: c.negative,
            zero_pivots: c.zero,
            stable: c.stable,
            smallest_eigenvalues: c.eigenvalues.clone(),
            relative_residual: c.relative_residual,
            is_equilibrium: c.is_equilibrium,
        }
    }
}

/// Final state after venting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VentedState {
    /// The dome stays inverted at zero gauge pressure (apex below the sheet).
    Inverted,
    /// The dome is back in (or snapped back to) its as-made shape.
    Ground,
}

/// How one stage ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StageNote {
    /// "pressure", "volume", "vent" or "certify".
    pub stage: String,
    /// "completed", "critical-point", "pressure-bound", "max-steps", "not-converged",
    /// "skipped" or "failed".
    pub outcome: String,
    /// Failing (or last) step.
    pub step: Option<usize>,
    /// Pressure of the last iterate (kPa).
    pub pressure_kpa: Option<f64>,
    /// Residual norm of the last iterate (N).
    pub residual: Option<f64>,
    pub message: String,
}

impl StageNote {
    fn new(stage: &str, outcome: &str, message: impl Into<String>) -> Self {
        StageNote {
            stage: stage.into(),
            outcome: outcome.into(),
            step: None,
            pressure_kpa: None,
            residual: None,
            message: message.into(),
        }
    }

    fn from_termination(stage: &str, res: &PathResult, completed: &str) -> Self {
        let last = res.points.last();
        let mut note = StageNote::new(stage, "completed", completed);
        note.step = last.map(|p| p.step);
        note.pressure_kpa = last.map(|p| p.lambda);
        match &res.termination {
            Termination::ObserverStopped => {}
            Termination::LambdaBound => {
                note.outcome = "pressure-bound".into();
                note.message = "the pressure bound was reached".into();
            }
            Termination::MaxSteps => {
                note.outcome = "max-steps".into();
                note.message = "the maximum number of steps was reached".into();
            }
            Termination::CriticalPoint { index } => {
                note.outcome = "critical-point".into();
                if let Some(cp) = res.critical_points.get(*index) {
                    note.message = format!(
                        "{:?} at {:.4} kPa ({:?}, negative pivots {} -> {})",
                        cp.kind,
                        cp.lambda_estimate,
                        cp.detected_by,
                        cp.negative_before,
                        cp.negative_after
                    );
                }
            }
            Termination::NotConverged {
                step,
                lambda,
                residual_norm,
                reason,
            } => {
                note.outcome = "not-converged".into();
                note.step = Some(*step);
                note.pressure_kpa = Some(*lambda);
                note.residual = Some(*residual_norm);
                note.message = reason.clone();
            }
        }
        for w in &res.warnings {
            note.message.push_str(&format!("; warning: {w}"));
        }
        note
    }
}

/// Everything the pneumatic test computed.
#[derive(Clone, Debug, Serialize)]
pub struct PneumaticResult {
    /// Pressure of the first critical point under pressure control (kPa), limit point or
    /// bifurcation (kind in `first_critical_kind`); None: no snap up to `max_pressure_kpa` (or
    /// the stage failed before, see `stages`).
    pub inversion_pressure_kpa: Option<f64>,
    /// Kind of the first critical point of the pressure stage, if any (written as
    /// "limit-point", "bifurcation" or "unknown").
    #[serde(serialize_with = "serialize_kind")]
    pub first_critical_kind: Option<CriticalKind>,
    /// Pressure of the first critical point of any kind (kPa).
    pub first_critical_pressure_kpa: Option<f64>,
    /// Stage 1: pressure-controlled path.
    pub pressure_path: Vec<PvPoint>,
    /// Stage 2: volume-controlled p–V curve.
    pub pv_curve: Vec<PvPoint>,
    /// The first `pv_volume_controlled` points of `pv_curve` are volume controlled; the rest
    /// (after a failed volume step) continue by arc-length in `(u, p)`.
    pub pv_volume_controlled: usize,
    /// Largest pressure on the p–V curve (kPa) and its volume (mm^3).
    pub max_pressure_on_pv_kpa: Option<f64>,
    pub max_pressure_volume_mm3: Option<f64>,
    /// Smallest pressure on the p–V curve after its maximum (kPa).
    pub min_pressure_after_max_kpa: Option<f64>,
    /// Stage 3: vent path (pressure decreasing).
    pub vent_path: Vec<PvPoint>,
    /// Pressure at which the dome snapped back while venting (kPa).
    pub snap_back_pressure_kpa: Option<f64>,
    pub vented_final_state: Option<VentedState>,
    pub vented_certificate: Option<Certificate>,
    pub sealed_certificate: Option<Certificate>,
    pub final_apex_displacement_mm: Option<f64>,
    pub final_volume_mm3: Option<f64>,
    /// Cavity volume of the as-made state (mm^3).
    pub reference_volume_mm3: f64,
    /// Volume of the dome cap `pi h^2 (3 rho - h) / 3` (mm^3).
    pub cap_volume_mm3: f64,
    pub nodes: usize,
    pub dofs: usize,
    pub newton_iterations: usize,
    pub wall_s: f64,
    /// How every stage ended.
    pub stages: Vec<StageNote>,
    /// Full displacement states `(stage, pressure kPa, u)` of a few points (VTU output).
    #[serde(skip)]
    pub states: Vec<(String, f64, Vec<f64>)>,
    #[serde(skip)]
    pub mesh: DesignMesh,
}

/// Volume of the spherical cap of base radius `r` and height `h`.
pub fn cap_volume(r: f64, h: f64) -> f64 {
    let rho = (r * r + h * h) / (2.0 * h);
    std::f64::consts::PI * h * h * (3.0 * rho - h) / 3.0
}

/// What the volume factory needs to evaluate the cavity volume of a state.
#[derive(Clone)]
struct VolumeEval {
    nodes: Vec<[f64; 3]>,
    fixed: Vec<bool>,
    prescribed: Vec<f64>,
    triangles: Vec<[usize; 3]>,
}

impl VolumeEval {
    fn new(model: &ShellModel) -> Self {
        VolumeEval {
            nodes: model.mesh.nodes.clone(),
            fixed: model.fixed.clone(),
            prescribed: model.prescribed.clone(),
            triangles: model.cavities[0].triangles.clone(),
        }
    }

    fn volume(&self, u: &[f64], lambda: f64) -> f64 {
        let x: Vec<[f64; 3]> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(n, p)| {
                let mut q = *p;
                for (i, qi) in q.iter_mut().enumerate() {
                    let d = 3 * n + i;
                    *qi += if self.fixed[d] {
                        lambda * self.prescribed[d]
                    } else {
                        u[d]
                    };
                }
                q
            })
            .collect();
        cavity::volume(&x, &self.triangles)
    }
}

fn point(model: &ShellModel, apex: usize, u: &[f64], lambda: f64, neg: Option<usize>) -> PvPoint {
    let s = model.cavity_states(u, lambda);
    PvPoint {
        pressure_kpa: lambda,
        volume_mm3: s.first().map(|c| c.volume).unwrap_or(f64::NAN),
        apex_displacement_mm: -u[3 * apex + 2],
        negative_pivots: neg,
    }
}

fn certify(
    model: &mut ShellModel,
    u: &[f64],
    stage: &str,
    stages: &mut Vec<StageNote>,
) -> Option<Certificate> {
    match stability_certificate(model, u, 0.0, &StabilityOptions::default()) {
        Ok(c) => Some(Certificate::from(&c)),
        Err(e) => {
            stages.push(StageNote::new("certify", "failed", format!("{stage}: {e}")));
            None
        }
    }
}

fn keep(states: &mut Vec<(String, f64, Vec<f64>)>, stage: &str, pts: &PathResult, every: usize) {
    let n = pts.points.len();
    for (k, p) in pts.points.iter().enumerate() {
        if k % every.max(1) == 0 || k + 1 == n {
            states.push((stage.into(), p.lambda, p.u.clone()));
        }
    }
}

fn serialize_kind<S: serde::Serializer>(
    kind: &Option<CriticalKind>,
    s: S,
) -> Result<S::Ok, S::Error> {
    match kind {
        Some(k) => s.serialize_some(kind_name(*k)),
        None => s.serialize_none(),
    }
}

/// How a critical point's kind is written in files and summaries.
pub(crate) fn kind_name(k: CriticalKind) -> &'static str {
    match k {
        CriticalKind::LimitPoint => "limit-point",
        CriticalKind::Bifurcation => "bifurcation",
        CriticalKind::Unknown => "unknown",
    }
}

/// The snap of the pressurised dome just past its first critical point `cp`: energy
/// minimisation at 1.02 times the critical pressure from the critical state pushed along its
/// first null vector (amplitude a tenth of the thickness; a symmetric limit point needs no
/// push, an asymmetric bifurcation does). Returns the snapped state and its pressure (kPa).
fn snap_at_pressure(
    model: &mut ShellModel,
    cp: &manta_solvers::CriticalPoint,
    thickness: f64,
    iterations: &mut usize,
) -> Result<(Vec<f64>, f64), String> {
    let (mut u, lambda_c) = cp
        .nearest_state()
        .or_else(|| {
            (!cp.u_estimate.is_empty()).then(|| (cp.u_estimate.clone(), cp.lambda_estimate))
        })
        .ok_or_else(|| "no critical state to snap from".to_string())?;
    if let Some(phi) = cp.null_vectors.first() {
        let amax = phi.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if amax > 0.0 {
            for (ui, pi) in u.iter_mut().zip(phi) {
                *ui += 0.1 * thickness * pi / amax;
            }
        }
    }
    let p = 1.02 * lambda_c.max(cp.lambda_estimate);
    let report = minimize_energy(model, &mut u, p, &MinimizeOptions::default())
        .map_err(|e| format!("energy minimisation at {p:.2} kPa from the critical state: {e}"))?;
    *iterations += report.iterations;
    Ok((u, p))
}

/// Runs the pneumatic test.
pub fn run(cell: &DomeCell, opts: &PneumaticOptions) -> Result<PneumaticResult, StudyError> {
    let start = Instant::now();
    let mesh = cell.mesh(true)?;
    let mut model = cell.pneumatic_model(&mesh, None)?;
    let n = model.num_dofs();
    let apex = mesh.apex_nodes[0];
    let h = cell.height;
    let veval = VolumeEval::new(&model);
    let v_ref = veval.volume(&vec![0.0; n], 0.0);
    let v_cap = cap_volume(cell.radius, h);
    let mut stages = Vec::new();
    let mut states = Vec::new();
    let mut iterations = 0usize;

    let mut base = PathOptions {
        max_steps: opts.max_steps,
        ..PathOptions::default()
    };
    base.newton.max_iter = 20;

    // ---- 1. pressure control (arc-length) up to the first critical point
    let mut pressure_path = Vec::new();
    let (mut inversion, mut first_kind, mut first_p) = (None, None, None);
    let mut snapped: Option<(Vec<f64>, f64)> = None;
    match linear_response(&mut model, 1.0) {
        Err(e) => stages.push(StageNote::new(
            "pressure",
            "failed",
            format!("linear response: {e}"),
        )),
        Ok(u_lin) => {
            let a1 = u_lin[3 * apex + 2].abs().max(1e-300);
            let norm = u_lin.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
            let ds = norm * (h / opts.steps_per_height) / a1;
            let control = PathControl::ArcLength {
                initial_step: ds,
                min_step: 1e-4 * ds,
                max_step: 2.0 * ds,
                kind: ArcLengthKind::Cylindrical,
            };
            let popts = PathOptions {
                stop_on_critical: true,
                lambda_max: opts.max_pressure_kpa,
                ..base
            };
            let res = trace_path(&mut model, &vec![0.0; n], 0.0, control, &popts, &mut |_| {
                StepDecision::Continue
            });
            iterations += res.total_iterations;
            for p in &res.points {
                pressure_path.push(point(&model, apex, &p.u, p.lambda, p.negative_pivots));
            }
            keep(&mut states, "pressure", &res, opts.keep_every);
            if let Some(cp) = res
                .critical_points
                .first()
                .filter(|cp| cp.lambda_estimate.is_nan() || cp.lambda_estimate <= 0.0)
            {
                // a pressurised dome cannot lose stability at a gauge pressure <= 0: the path
                // left the branch it started on
                stages.push(StageNote::new(
                    "pressure",
                    "failed",
                    format!(
                        "the first critical point lies at {:.3} kPa (<= 0): the pressure path \
                         left its branch; no inversion pressure is reported",
                        cp.lambda_estimate
                    ),
                ));
            } else if let Some(cp) = res.critical_points.first() {
                first_kind = Some(cp.kind);
                first_p = Some(cp.lambda_estimate);
                inversion = Some(cp.lambda_estimate);
                snapped = snap_at_pressure(&mut model, cp, cell.thickness, &mut iterations)
                    .map(|(u, p)| {
                        let d = -u[3 * apex + 2];
                        stages.push(StageNote::new(
                            "snap",
                            "completed",
                            format!(
                                "snap at {p:.2} kPa (energy minimisation from the critical \
                                 state): apex displacement {d:.3} mm"
                            ),
                        ));
                        (u, p)
                    })
                    .map_err(|e| {
                        stages.push(StageNote::new("snap", "failed", e));
                    })
                    .ok();
                if !cp.u_estimate.is_empty() {
                    states.push((
                        "pressure-critical".into(),
                        cp.lambda_estimate,
                        cp.u_estimate.clone(),
                    ));
                }
            }
            stages.push(StageNote::from_termination("pressure", &res, "completed"));
        }
    }

    // ---- 2. volume control
    let total_dv = opts.volume_factor * v_cap;
    let dv = total_dv / opts.volume_steps.max(1) as f64;
    let v_end = v_ref + total_dv;
    let mut pv_curve = Vec::new();
    let mut last_state: Option<(Vec<f64>, f64, Option<usize>)> = None;
    let pv_volume_controlled;
    {
        let ve = veval.clone();
        let factory: ConstraintFactory<'_, ShellModel> = Box::new(
            move |s: &CustomStep<'_>| -> Box<dyn StepConstraint<ShellModel>> {
                let v0 = ve.volume(s.u0, s.lambda0);
                let target = (v0 + dv * s.scale).min(v_end.max(v0 + 1e-3 * dv));
                Box::new(VolumeControl::single(0, target))
            },
        );
        let mut popts = PathOptions {
            stop_on_critical: false,
            locate_critical: false,
            max_cuts: 8,
            ..base
        };
        popts.newton.max_iter = 30;
        let ve = veval.clone();
        let res = trace_path(
            &mut model,
            &vec![0.0; n],
            0.0,
            PathControl::Custom(factory),
            &popts,
            &mut |p| {
                let d = -p.u[3 * apex + 2];
                let v = ve.volume(&p.u, p.lambda);
                if d >= 2.0 * h || v >= v_end - 1e-9 * v_end.abs() {
                    StepDecision::Stop
                } else {
                    StepDecision::Continue
                }
            },
        );
        iterations += res.total_iterations;
        for p in &res.points {
            pv_curve.push(point(&model, apex, &p.u, p.lambda, p.negative_pivots));
        }
        keep(&mut states, "volume", &res, opts.keep_every);
        let mut note = StageNote::from_termination("volume", &res, "completed");
        if matches!(res.termination, Termination::CriticalPoint { .. }) {
            // a limit-point probe after a failed volume step: the path itself failed
            note.outcome = "not-converged".into();
        }
        let failed = note.outcome == "not-converged" || note.outcome == "max-steps";
        stages.push(note);
        pv_volume_controlled = pv_curve.len();
        if let Some(p) = res.points.last() {
            last_state = Some((p.u.clone(), p.lambda, p.negative_pivots));
        }
        // the volume-controlled path failed before the end: continue by arc-length in
        // (u, p) from its last two points (passes turning points of the volume too)
        if failed && res.points.len() >= 2 {
            let (a, b) = (
                &res.points[res.points.len() - 2],
                &res.points[res.points.len() - 1],
            );
            let ds =
                a.u.iter()
                    .zip(&b.u)
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f64>()
                    .sqrt()
                    .max(1e-9 * h);
            let dir = if b.lambda < a.lambda { -1.0 } else { 1.0 };
            let control = PathControl::ArcLength {
                initial_step: ds,
                min_step: 1e-3 * ds,
                max_step: 4.0 * ds,
                kind: ArcLengthKind::Cylindrical,
            };
            let aopts = PathOptions {
                stop_on_critical: false,
                locate_critical: false,
                initial_direction: dir,
                max_steps: opts.volume_steps.max(1),
                ..base
            };
            let ve = veval.clone();
            let (u1, l1) = (b.u.clone(), b.lambda);
            let v1 = ve.volume(&u1, l1);
            let arc = trace_path(&mut model, &u1, l1, control, &aopts, &mut |p| {
                let d = -p.u[3 * apex + 2];
                let v = ve.volume(&p.u, p.lambda);
                // stop at the end, or when the path turns back below its start volume
                if d >= 2.0 * h || v >= v_end - 1e-9 * v_end.abs() || v < v1 - 0.02 * total_dv {
                    StepDecision::Stop
                } else {
                    StepDecision::Continue
                }
            });
            iterations += arc.total_iterations;
            for p in arc.points.iter().skip(1) {
                pv_curve.push(point(&model, apex, &p.u, p.lambda, p.negative_pivots));
            }
            keep(&mut states, "volume-arc", &arc, opts.keep_every);
            stages.push(StageNote::from_termination("volume-arc", &arc, "completed"));
            if arc.points.len() > 1 {
                let p = arc.points.last().unwrap();
                last_state = Some((p.u.clone(), p.lambda, p.negative_pivots));
            }
        }
    }
    let (mut pmax, mut vmax, mut pmin_after) = (None, None, None);
    if let Some((k, p)) = pv_curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.pressure_kpa.total_cmp(&b.1.pressure_kpa))
    {
        // only an interior maximum is a snap-through pressure maximum
        pmax = Some(p.pressure_kpa);
        vmax = Some(p.volume_mm3);
        pmin_after = pv_curve[k..]
            .iter()
            .map(|q| q.pressure_kpa)
            .min_by(|a, b| a.total_cmp(b));
    }

    if pressure_path.is_empty() && pv_curve.is_empty() {
        return Err(StudyError::solve(
            "pneumatic",
            format!("nothing could be computed: {stages:?}"),
        ));
    }

    // ---- 3. vent from the last volume-controlled state
    let mut vent_path = Vec::new();
    let (mut final_state, mut snap_back, mut final_u) = (None, None, None);
    match &last_state {
        None => stages.push(StageNote::new(
            "vent",
            "skipped",
            "no volume-controlled state to vent from",
        )),
        Some((u_last, p_last, neg_last)) => {
            if neg_last.unwrap_or(0) > 0 {
                stages.push(StageNote::new(
                    "vent",
                    "warning",
                    format!(
                        "the state vented from is unstable under pressure control ({} negative \
                         pivots): the vent path is not unique",
                        neg_last.unwrap_or(0)
                    ),
                ));
            }
            let step = -p_last / opts.vent_steps.max(1) as f64;
            let popts = PathOptions {
                stop_on_critical: true,
                lambda_min: if *p_last > 0.0 {
                    0.0
                } else {
                    f64::NEG_INFINITY
                },
                lambda_max: if *p_last > 0.0 { f64::INFINITY } else { 0.0 },
                ..base
            };
            let res = trace_path(
                &mut model,
                u_last,
                *p_last,
                PathControl::Load { step },
                &popts,
                &mut |_| StepDecision::Continue,
            );
            iterations += res.total_iterations;
            for p in &res.points {
                vent_path.push(point(&model, apex, &p.u, p.lambda, p.negative_pivots));
            }
            keep(&mut states, "vent", &res, opts.keep_every);
            stages.push(StageNote::from_termination("vent", &res, "completed"));
            match &res.termination {
                Termination::LambdaBound => {
                    let u = res.points.last().map(|p| p.u.clone()).unwrap_or_default();
                    let d = -u[3 * apex + 2];
                    final_state = Some(if h - d < 0.0 {
                        VentedState::Inverted
                    } else {
                        VentedState::Ground
                    });
                    final_u = Some(u);
                }
                Termination::CriticalPoint { index } => {
                    snap_back = res.critical_points.get(*index).map(|c| c.lambda_estimate);
                    final_state = Some(VentedState::Ground);
                    final_u = Some(vec![0.0; n]);
                }
                _ => {
                    // fall back: the stable state the cell settles in at p = 0 from the last
                    // converged vent state (energy minimisation: a minimum, never a saddle)
                    if let Some(p) = res.points.last() {
                        let mut u = p.u.clone();
                        match minimize_energy(&mut model, &mut u, 0.0, &MinimizeOptions::default())
                        {
                            Ok(r) => {
                                iterations += r.iterations;
                                let d = -u[3 * apex + 2];
                                final_state = Some(if h - d < 0.0 {
                                    VentedState::Inverted
                                } else {
                                    VentedState::Ground
                                });
                                stages.push(StageNote::new(
                                    "vent",
                                    "completed",
                                    "fallback: energy minimisation at p = 0 from the last vent state",
                                ));
                                final_u = Some(u);
                            }
                            Err(e) => stages.push(StageNote::new(
                                "vent",
                                "failed",
                                format!("fallback energy minimisation at p = 0: {e}"),
                            )),
                        }
                    }
                }
            }
        }
    }

    // A vent verdict needs a stable, inverted state to vent from; otherwise "ground" would only
    // mean that a critical point was met on the way down from some unstable branch.
    if let Some((u_last, _, neg_last)) = &last_state {
        let apex_last = -u_last[3 * apex + 2];
        if final_state.is_some() && (neg_last.unwrap_or(1) > 0 || apex_last < 1.5 * h) {
            stages.push(StageNote::new(
                "vent",
                "inconclusive",
                format!(
                    "the volume-controlled path did not reach a stable inverted state (apex \
                     displacement {apex_last:.3} mm, {} negative pivots): no vented final state \
                     is reported",
                    neg_last.unwrap_or(0)
                ),
            ));
            final_state = None;
        }
    }
    // Without a traced inverted branch, vent the state the dome snapped to under pressure.
    if final_state.is_none() {
        if let Some((u_snap, _)) = &snapped {
            let mut u = u_snap.clone();
            match minimize_energy(&mut model, &mut u, 0.0, &MinimizeOptions::default()) {
                Ok(r) => {
                    iterations += r.iterations;
                    let d = -u[3 * apex + 2];
                    final_state = Some(if d > h {
                        VentedState::Inverted
                    } else {
                        VentedState::Ground
                    });
                    stages.push(StageNote::new(
                        "vent",
                        "completed",
                        format!(
                            "snapped state vented to p = 0 (energy minimisation, {} iterations): \
                             apex displacement {d:.3} mm",
                            r.iterations
                        ),
                    ));
                    final_u = Some(u);
                }
                Err(e) => stages.push(StageNote::new(
                    "vent",
                    "failed",
                    format!("energy minimisation at p = 0 from the snapped state: {e}"),
                )),
            }
        }
    }
    // Without a traced inverted branch, ask directly whether the inverted dome is an
    // equilibrium of the vented cell: start Newton from the mirror image of the dome
    // (z -> -z on the cap) at p = 0 and certify what it converges to.
    if final_state.is_none() {
        let mut u: Vec<f64> = vec![0.0; n];
        // nodes of the sheet part (the dome cap belongs to it; the chamber does not)
        let mut on_sheet = vec![false; mesh.mesh.nodes.len()];
        for (t, &p) in mesh.mesh.triangles.iter().zip(&mesh.part) {
            if p == 0 {
                for &v in t {
                    on_sheet[v] = true;
                }
            }
        }
        for (k, x) in mesh.mesh.nodes.iter().enumerate() {
            let r = ((x[0] - mesh.mesh.nodes[apex][0]).powi(2)
                + (x[1] - mesh.mesh.nodes[apex][1]).powi(2))
            .sqrt();
            if on_sheet[k] && r < cell.radius && x[2] > 0.0 && !model.fixed[3 * k + 2] {
                u[3 * k + 2] = -2.0 * x[2];
            }
        }
        // Released from the mirror image, the vented cell settles in the nearest stable state
        // (energy minimisation never stops at a saddle): inverted if that is stable.
        match minimize_energy(&mut model, &mut u, 0.0, &MinimizeOptions::default()) {
            Ok(r) => {
                iterations += r.iterations;
                let d = -u[3 * apex + 2];
                let inverted = d > h;
                final_state = Some(if inverted {
                    VentedState::Inverted
                } else {
                    VentedState::Ground
                });
                stages.push(StageNote::new(
                    "vent",
                    "completed",
                    format!(
                        "vented state released from the mirrored dome at p = 0 (energy \
                         minimisation, {} iterations): apex displacement {d:.3} mm, {}",
                        r.iterations,
                        if inverted {
                            "inverted"
                        } else {
                            "back at ground"
                        },
                    ),
                ));
                final_u = Some(u);
            }
            Err(e) => {
                stages.push(StageNote::new(
                    "vent",
                    "failed",
                    format!("energy minimisation from the mirrored dome at p = 0: {e}"),
                ));
            }
        }
    }

    // ---- certificates of the final state
    let (mut vented_cert, mut sealed_cert, mut final_d, mut final_v) = (None, None, None, None);
    if let Some(u) = &final_u {
        final_d = Some(-u[3 * apex + 2]);
        let v = veval.volume(u, 0.0);
        final_v = Some(v);
        states.push(("final".into(), 0.0, model.full_displacement(u, 0.0)));
        vented_cert = certify(&mut model, u, "vented", &mut stages);
        match cell.pneumatic_model(&mesh, Some((AMBIENT_MPA, v, AMBIENT_MPA))) {
            Ok(mut gas) => sealed_cert = certify(&mut gas, u, "sealed", &mut stages),
            Err(e) => stages.push(StageNote::new("certify", "failed", format!("sealed: {e}"))),
        }
    }

    Ok(PneumaticResult {
        inversion_pressure_kpa: inversion,
        first_critical_kind: first_kind,
        first_critical_pressure_kpa: first_p,
        pressure_path,
        pv_curve,
        pv_volume_controlled,
        max_pressure_on_pv_kpa: pmax,
        max_pressure_volume_mm3: vmax,
        min_pressure_after_max_kpa: pmin_after,
        vent_path,
        snap_back_pressure_kpa: snap_back,
        vented_final_state: final_state,
        vented_certificate: vented_cert,
        sealed_certificate: sealed_cert,
        final_apex_displacement_mm: final_d,
        final_volume_mm3: final_v,
        reference_volume_mm3: v_ref,
        cap_volume_mm3: v_cap,
        nodes: model.num_nodes(),
        dofs: n,
        newton_iterations: iterations,
        wall_s: start.elapsed().as_secs_f64(),
        stages,
        states,
        mesh,
    })
}
