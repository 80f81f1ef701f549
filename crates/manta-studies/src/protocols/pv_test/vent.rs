//! Stage 3 of the pneumatic test: the vent to zero gauge pressure, its fallbacks, and the
//! certificates of the final state.

use manta_model::CavityControl;
use manta_solvers::{
    minimize_energy, stability_certificate, trace_path, MinimizeOptions, PathControl, PathOptions,
    PathResult, StabilityCertificate, StabilityOptions, StepDecision, Termination,
};

use super::{Certificate, PvPoint, PvRun, StageNote, VentedState, AMBIENT_MPA};

/// What the vent found.
pub(super) struct VentStage {
    /// The vent path (pressure decreasing).
    pub path: Vec<PvPoint>,
    /// Pressure at which the dome snapped back (kPa).
    pub snap_back: Option<f64>,
    pub final_state: Option<VentedState>,
    /// The displacement of the final state.
    pub final_u: Option<Vec<f64>>,
}

/// The final state's certificates and measures.
pub(super) struct FinalState {
    pub vented: Option<Certificate>,
    pub sealed: Option<Certificate>,
    pub apex_displacement: Option<f64>,
    pub volume: Option<f64>,
}

impl PvRun<'_> {
    /// Vents the last volume-controlled state `last = (u, p, negative pivots)`; without a
    /// conclusive vent, the state snapped to under pressure (`snapped`), and without that the
    /// mirrored dome, are released at `p = 0` instead.
    pub(super) fn vent_stage(
        &mut self,
        last: Option<&(Vec<f64>, f64, Option<usize>)>,
        snapped: Option<&(Vec<f64>, f64)>,
    ) -> VentStage {
        let mut vent = VentStage {
            path: Vec::new(),
            snap_back: None,
            final_state: None,
            final_u: None,
        };
        match last {
            None => self.stages.push(StageNote::new(
                "vent",
                "skipped",
                "no volume-controlled state to vent from",
            )),
            Some((u, p, neg)) => self.vent_from(u, *p, *neg, &mut vent),
        }
        if let Some((u_last, _, neg_last)) = last {
            self.require_stable_inverted_start(u_last, *neg_last, &mut vent);
        }
        if vent.final_state.is_none() {
            if let Some((u_snap, _)) = snapped {
                self.release(u_snap.clone(), Release::Snapped, &mut vent);
            }
        }
        if vent.final_state.is_none() {
            let u = self.subject.mirrored.clone();
            self.release(u, Release::Mirrored, &mut vent);
        }
        vent
    }

    /// Lowers the pressure from `(u_last, p_last)` to 0 in `vent_steps` load steps, stopping
    /// at a limit point (the dome snaps back to ground).
    fn vent_from(
        &mut self,
        u_last: &[f64],
        p_last: f64,
        neg_last: Option<usize>,
        vent: &mut VentStage,
    ) {
        if neg_last.unwrap_or(0) > 0 {
            self.stages.push(StageNote::new(
                "vent",
                "warning",
                format!(
                    "the state vented from is unstable under pressure control ({} negative \
                     pivots): the vent path is not unique",
                    neg_last.unwrap_or(0)
                ),
            ));
        }
        let res = self.trace_vent(u_last, p_last);
        self.iterations += res.total_iterations;
        vent.path = self.points(&res, 0);
        self.keep("vent", &res);
        self.stages
            .push(StageNote::from_termination("vent", &res, "completed"));
        let h = self.subject.height;
        match &res.termination {
            Termination::LambdaBound => {
                let u = res.points.last().map(|p| p.u.clone()).unwrap_or_default();
                let d = self.apex_down(&u);
                vent.final_state = Some(if h - d < 0.0 {
                    VentedState::Inverted
                } else {
                    VentedState::Ground
                });
                vent.final_u = Some(u);
            }
            Termination::CriticalPoint { index } => {
                vent.snap_back = res.critical_points.get(*index).map(|c| c.lambda_estimate);
                vent.final_state = Some(VentedState::Ground);
                vent.final_u = Some(vec![0.0; u_last.len()]);
            }
            // the stable state the cell settles in at p = 0 from the last converged vent state
            _ => {
                if let Some(p) = res.points.last() {
                    self.release(p.u.clone(), Release::FailedVent, vent);
                }
            }
        }
    }

    /// The load-controlled vent trace from `(u_last, p_last)` to zero gauge pressure.
    fn trace_vent(&mut self, u_last: &[f64], p_last: f64) -> PathResult {
        let step = -p_last / self.opts.vent_steps.max(1) as f64;
        let popts = PathOptions {
            stop_on_critical: true,
            lambda_min: if p_last > 0.0 { 0.0 } else { f64::NEG_INFINITY },
            lambda_max: if p_last > 0.0 { f64::INFINITY } else { 0.0 },
            ..self.base
        };
        let control = PathControl::Load { step };
        trace_path(
            &mut self.subject.model,
            u_last,
            p_last,
            control,
            &popts,
            &mut |_| StepDecision::Continue,
        )
    }

    /// A vent verdict needs a stable, inverted state to vent from; otherwise "ground" would
    /// only mean that a critical point was met on the way down from some unstable branch.
    fn require_stable_inverted_start(
        &mut self,
        u_last: &[f64],
        neg_last: Option<usize>,
        vent: &mut VentStage,
    ) {
        let apex_last = self.apex_down(u_last);
        let h = self.subject.height;
        if vent.final_state.is_some() && (neg_last.unwrap_or(1) > 0 || apex_last < 1.5 * h) {
            self.stages.push(StageNote::new(
                "vent",
                "inconclusive",
                format!(
                    "the volume-controlled path did not reach a stable inverted state (apex \
                     displacement {apex_last:.3} mm, {} negative pivots): no vented final state \
                     is reported",
                    neg_last.unwrap_or(0)
                ),
            ));
            vent.final_state = None;
        }
    }

    /// Releases the cell from `u` at `p = 0`: energy minimisation settles in the nearest
    /// stable state (never a saddle), inverted if the apex ends more than `h` down.
    fn release(&mut self, mut u: Vec<f64>, from: Release, vent: &mut VentStage) {
        match minimize_energy(
            &mut self.subject.model,
            &mut u,
            0.0,
            &MinimizeOptions::default(),
        ) {
            Ok(r) => {
                self.iterations += r.iterations;
                let d = self.apex_down(&u);
                let inverted = d > self.subject.height;
                vent.final_state = Some(if inverted {
                    VentedState::Inverted
                } else {
                    VentedState::Ground
                });
                let message = from.message(r.iterations, d, inverted);
                self.stages
                    .push(StageNote::new("vent", "completed", message));
                vent.final_u = Some(u);
            }
            Err(e) => self
                .stages
                .push(StageNote::new("vent", "failed", from.failure(&e))),
        }
    }

    /// The final state's apex displacement and volume, kept for output, and its certificates
    /// vented (pressure model at `p = 0`) and sealed (isothermal gas at ambient pressure and
    /// the final volume).
    pub(super) fn certify_final(&mut self, final_u: Option<&[f64]>) -> FinalState {
        let mut fin = FinalState {
            vented: None,
            sealed: None,
            apex_displacement: None,
            volume: None,
        };
        let Some(u) = final_u else { return fin };
        fin.apex_displacement = Some(self.apex_down(u));
        let v = self.veval.volume(u, 0.0);
        fin.volume = Some(v);
        let full = self.subject.model.full_displacement(u, 0.0);
        self.states.push(("final".into(), 0.0, full));
        let vented = stability_certificate(
            &mut self.subject.model,
            u,
            0.0,
            &StabilityOptions::default(),
        );
        fin.vented = self.noted(vented, "vented");
        let gas = CavityControl::IsothermalGas {
            sealed_pressure: AMBIENT_MPA,
            sealed_volume: Some(v),
            ambient_pressure: AMBIENT_MPA,
        };
        // the sealed cell is the same model with its cavity sealed, restored afterwards
        let model = &mut self.subject.model;
        let pressure = model.cavities[0].control;
        let sealed = match model.set_cavity_control(0, gas) {
            Ok(()) => Ok(stability_certificate(
                model,
                u,
                0.0,
                &StabilityOptions::default(),
            )),
            Err(e) => Err(e),
        };
        let restored = model.set_cavity_control(0, pressure);
        match sealed {
            Ok(c) => fin.sealed = self.noted(c, "sealed"),
            Err(e) => self
                .stages
                .push(StageNote::new("certify", "failed", format!("sealed: {e}"))),
        }
        if let Err(e) = restored {
            self.stages.push(StageNote::new(
                "certify",
                "failed",
                format!("restoring the pressure control: {e}"),
            ));
        }
        fin
    }

    /// A certificate as plain data, a failure written to the stage notes.
    fn noted<E: std::fmt::Display>(
        &mut self,
        certificate: Result<StabilityCertificate, E>,
        stage: &str,
    ) -> Option<Certificate> {
        match certificate {
            Ok(c) => Some(Certificate::from(&c)),
            Err(e) => {
                self.stages
                    .push(StageNote::new("certify", "failed", format!("{stage}: {e}")));
                None
            }
        }
    }
}

/// Where a release at `p = 0` starts.
#[derive(Clone, Copy)]
enum Release {
    /// The last converged state of a vent that failed on the way down.
    FailedVent,
    /// The state the dome snapped to under pressure.
    Snapped,
    /// The dome mirrored through its base plane.
    Mirrored,
}

impl Release {
    fn message(self, iterations: usize, d: f64, inverted: bool) -> String {
        match self {
            Release::FailedVent => {
                "fallback: energy minimisation at p = 0 from the last vent state".into()
            }
            Release::Snapped => format!(
                "snapped state vented to p = 0 (energy minimisation, {iterations} iterations): \
                 apex displacement {d:.3} mm"
            ),
            Release::Mirrored => format!(
                "vented state released from the mirrored dome at p = 0 (energy minimisation, \
                 {iterations} iterations): apex displacement {d:.3} mm, {}",
                if inverted {
                    "inverted"
                } else {
                    "back at ground"
                },
            ),
        }
    }

    fn failure(self, e: &impl std::fmt::Display) -> String {
        match self {
            Release::FailedVent => format!("fallback energy minimisation at p = 0: {e}"),
            Release::Snapped => format!("energy minimisation at p = 0 from the snapped state: {e}"),
            Release::Mirrored => {
                format!("energy minimisation from the mirrored dome at p = 0: {e}")
            }
        }
    }
}
