//! Stage 1 of the pneumatic test: pressure control up to the first critical point, and the
//! snap just past it.

use manta_solvers::{
    linear_response, minimize_energy, trace_path, CriticalKind, CriticalPoint, MinimizeOptions,
    PathOptions, PathResult, StepDecision,
};

use super::{cylindrical, PvPoint, PvRun, StageNote};

/// What the pressure stage found.
pub(super) struct PressureStage {
    /// The pressure-controlled path.
    pub path: Vec<PvPoint>,
    /// Pressure of the first critical point (kPa): the inversion pressure.
    pub inversion: Option<f64>,
    pub first_kind: Option<CriticalKind>,
    pub first_pressure: Option<f64>,
    /// The state the dome snapped to just past the critical point, and its pressure (kPa).
    pub snapped: Option<(Vec<f64>, f64)>,
}

impl PvRun<'_> {
    /// Traces `p = lambda * 1 kPa` from the as-made state by cylindrical arc-length (about
    /// `steps_per_height` steps per dome height of apex displacement, sized from the linear
    /// response) to its first critical point, and snaps past it.
    pub(super) fn pressure_stage(&mut self) -> PressureStage {
        let mut stage = PressureStage {
            path: Vec::new(),
            inversion: None,
            first_kind: None,
            first_pressure: None,
            snapped: None,
        };
        let u_lin = match linear_response(&mut self.subject.model, 1.0) {
            Ok(u) => u,
            Err(e) => {
                let note = StageNote::new("pressure", "failed", format!("linear response: {e}"));
                self.stages.push(note);
                return stage;
            }
        };
        let res = self.trace_pressure(&u_lin);
        self.iterations += res.total_iterations;
        stage.path = self.points(&res, 0);
        self.keep("pressure", &res);
        match res.critical_points.first() {
            Some(cp) if cp.lambda_estimate.is_nan() || cp.lambda_estimate <= 0.0 => {
                self.stages.push(branch_left_note(cp.lambda_estimate))
            }
            Some(cp) => {
                stage.first_kind = Some(cp.kind);
                stage.first_pressure = Some(cp.lambda_estimate);
                stage.inversion = Some(cp.lambda_estimate);
                stage.snapped = self.snap_noted(cp);
                if !cp.u_estimate.is_empty() {
                    let state = (
                        "pressure-critical".into(),
                        cp.lambda_estimate,
                        cp.u_estimate.clone(),
                    );
                    self.states.push(state);
                }
            }
            None => {}
        }
        self.stages
            .push(StageNote::from_termination("pressure", &res, "completed"));
        stage
    }

    /// The arc-length trace of the pressure stage, its step sized from the linear response
    /// `u_lin` to 1 kPa.
    fn trace_pressure(&mut self, u_lin: &[f64]) -> PathResult {
        let n = u_lin.len();
        let a1 = u_lin[3 * self.subject.apex + 2].abs().max(1e-300);
        let norm = u_lin.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
        let ds = norm * (self.subject.height / self.opts.steps_per_height) / a1;
        let control = cylindrical(ds, 1e-4, 2.0);
        let popts = PathOptions {
            stop_on_critical: true,
            lambda_max: self.opts.max_pressure_kpa,
            ..self.base
        };
        trace_path(
            &mut self.subject.model,
            &vec![0.0; n],
            0.0,
            control,
            &popts,
            &mut |_| StepDecision::Continue,
        )
    }

    /// [`Self::snap_at_pressure`], its outcome written to the stage notes.
    fn snap_noted(&mut self, cp: &CriticalPoint) -> Option<(Vec<f64>, f64)> {
        match self.snap_at_pressure(cp) {
            Ok((u, p)) => {
                let d = self.apex_down(&u);
                let message = format!(
                    "snap at {p:.2} kPa (energy minimisation from the critical state): apex \
                     displacement {d:.3} mm"
                );
                self.stages
                    .push(StageNote::new("snap", "completed", message));
                Some((u, p))
            }
            Err(e) => {
                self.stages.push(StageNote::new("snap", "failed", e));
                None
            }
        }
    }

    /// The snap of the pressurised dome just past its first critical point `cp`: energy
    /// minimisation at 1.02 times the critical pressure from the critical state pushed along
    /// its first null vector (amplitude a tenth of the thickness; a symmetric limit point needs
    /// no push, an asymmetric bifurcation does). Returns the snapped state and its pressure
    /// (kPa).
    fn snap_at_pressure(&mut self, cp: &CriticalPoint) -> Result<(Vec<f64>, f64), String> {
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
                    *ui += 0.1 * self.subject.thickness * pi / amax;
                }
            }
        }
        let p = 1.02 * lambda_c.max(cp.lambda_estimate);
        let report = minimize_energy(
            &mut self.subject.model,
            &mut u,
            p,
            &MinimizeOptions::default(),
        )
        .map_err(|e| format!("energy minimisation at {p:.2} kPa from the critical state: {e}"))?;
        self.iterations += report.iterations;
        Ok((u, p))
    }
}

/// The note of a first critical point at a gauge pressure `<= 0`, where a pressurised dome
/// cannot lose stability: the path left the branch it started on.
fn branch_left_note(lambda: f64) -> StageNote {
    StageNote::new(
        "pressure",
        "failed",
        format!(
            "the first critical point lies at {lambda:.3} kPa (<= 0): the pressure path left its \
             branch; no inversion pressure is reported"
        ),
    )
}
