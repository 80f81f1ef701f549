//! The first critical pressure of an inlet: the pressure-controlled equilibrium path of the
//! inlets' chambers from a vented equilibrium, traced by arc-length up to its first critical
//! point (a limit point where the first domes snap through, or a bifurcation).

use manta_model::ShellModel;
use manta_solvers::{
    linear_response, trace_path, ArcLengthKind, CriticalKind, CriticalPoint, PathControl,
    PathOptions, StepDecision,
};

use crate::sheet::Sheet;
use crate::StudyError;

/// Where the first critical point lies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstCritical {
    /// Estimated gauge pressure (kPa).
    pub pressure_kpa: f64,
    pub kind: CriticalKind,
}

/// The first critical point with a positive pressure on the path of `inlets` from `start`
/// (every inlet vented there), below `max_kpa`; `None` when the path reaches `max_kpa`, turns
/// back to negative pressures or ends first. Arc-length steps (displacements only) are sized
/// as the linear response to `step_kpa` and may grow to four times that: on a long, free
/// strip the linear response is dominated by the bending of the whole strip, so sizing them
/// by a displacement instead would take hundreds of steps to reach the domes' snap.
pub fn first_critical_pressure(
    sheet: &mut Sheet,
    inlets: &[usize],
    start: &[f64],
    max_kpa: f64,
    step_kpa: f64,
) -> Result<Option<FirstCritical>, StudyError> {
    sheet.pressurise(inlets)?;
    let u_lin = linear_response(&mut sheet.model, 1.0)
        .map_err(|e| StudyError::solve("first critical pressure", e.to_string()))?;
    let norm = u_lin.iter().map(|v| v * v).sum::<f64>().sqrt();
    let ds = norm * step_kpa;
    let first = first_critical_point(&mut sheet.model, start, (ds, 4.0 * ds), max_kpa);
    sheet.pressurise(&[])?;
    Ok(first
        .filter(|c| c.lambda_estimate > 0.0)
        .map(|c| FirstCritical {
            pressure_kpa: c.lambda_estimate,
            kind: c.kind,
        }))
}

/// The first critical point of the path of `model` from `(start, λ = 0)` below `max_kpa`:
/// cylindrical arc-length with steps `initial` growing to at most `max` (and down to
/// `initial / 1e4`), at most 400 steps of 20 Newton iterations.
pub(crate) fn first_critical_point(
    model: &mut ShellModel,
    start: &[f64],
    (initial, max): (f64, f64),
    max_kpa: f64,
) -> Option<CriticalPoint> {
    let control = PathControl::ArcLength {
        initial_step: initial,
        min_step: 1e-4 * initial,
        max_step: max,
        kind: ArcLengthKind::Cylindrical,
    };
    let mut opts = PathOptions {
        max_steps: 400,
        stop_on_critical: true,
        lambda_max: max_kpa,
        ..PathOptions::default()
    };
    opts.newton.max_iter = 20;
    let res = trace_path(model, start, 0.0, control, &opts, &mut |_| {
        StepDecision::Continue
    });
    res.critical_points.into_iter().next()
}
