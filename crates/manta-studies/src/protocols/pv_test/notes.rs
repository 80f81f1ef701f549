//! What the pneumatic test records: its points, the certificates of its final state, the
//! vented state and how each stage ended.

use manta_solvers::{PathResult, StabilityCertificate, Termination};
use serde::Serialize;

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
    pub(crate) fn new(stage: &str, outcome: &str, message: impl Into<String>) -> Self {
        StageNote {
            stage: stage.into(),
            outcome: outcome.into(),
            step: None,
            pressure_kpa: None,
            residual: None,
            message: message.into(),
        }
    }

    pub(crate) fn from_termination(stage: &str, res: &PathResult, completed: &str) -> Self {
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
