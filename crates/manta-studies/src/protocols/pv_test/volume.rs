//! Stage 2 of the pneumatic test: the p–V curve under volume control, continued by
//! arc-length in `(u, p)` where a volume step fails.

use manta_model::{cavity, ShellModel, VolumeControl};
use manta_solvers::{
    trace_path, ConstraintFactory, CustomStep, PathControl, PathOptions, PathPoint, PathResult,
    Problem, StepConstraint, StepDecision, Termination,
};

use super::{cylindrical, PvPoint, PvRun, StageNote};

/// What the volume factory needs to evaluate the cavity volume of a state.
#[derive(Clone)]
pub(super) struct VolumeEval {
    nodes: Vec<[f64; 3]>,
    fixed: Vec<bool>,
    prescribed: Vec<f64>,
    triangles: Vec<[usize; 3]>,
}

impl VolumeEval {
    pub(super) fn new(model: &ShellModel) -> Self {
        VolumeEval {
            nodes: model.mesh.nodes.clone(),
            fixed: model.fixed.clone(),
            prescribed: model.prescribed.clone(),
            triangles: model.cavities[0].triangles.clone(),
        }
    }

    /// Volume of cavity 0 at `(u, lambda)` (mm^3).
    pub(super) fn volume(&self, u: &[f64], lambda: f64) -> f64 {
        let x = manta_model::positions(&self.nodes, &self.fixed, &self.prescribed, u, lambda);
        cavity::volume(&x, &self.triangles)
    }
}

/// What the volume stage found.
pub(super) struct VolumeStage {
    /// The p–V curve: volume-controlled points, then arc-length points if a volume step failed.
    pub curve: Vec<PvPoint>,
    /// How many of the first points of `curve` are volume controlled.
    pub volume_controlled: usize,
    /// The last converged state `(u, p kPa, negative pivots)`, the vent's start.
    pub last_state: Option<(Vec<f64>, f64, Option<usize>)>,
}

/// The pressure extremes of a p–V curve.
pub(super) struct PvExtremes {
    /// Largest pressure (kPa) and its volume (mm^3).
    pub max_pressure: Option<f64>,
    pub max_pressure_volume: Option<f64>,
    /// Smallest pressure after the largest (kPa).
    pub min_pressure_after_max: Option<f64>,
}

impl PvExtremes {
    pub(super) fn of(curve: &[PvPoint]) -> Self {
        let mut ext = PvExtremes {
            max_pressure: None,
            max_pressure_volume: None,
            min_pressure_after_max: None,
        };
        if let Some((k, p)) = curve
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.pressure_kpa.total_cmp(&b.1.pressure_kpa))
        {
            ext.max_pressure = Some(p.pressure_kpa);
            ext.max_pressure_volume = Some(p.volume_mm3);
            ext.min_pressure_after_max = curve[k..]
                .iter()
                .map(|q| q.pressure_kpa)
                .min_by(|a, b| a.total_cmp(b));
        }
        ext
    }
}

/// Where the volume stage ends: the apex `2 h` down or the volume at `v_end`.
struct VolumeEnd {
    apex: usize,
    height: f64,
    v_end: f64,
}

impl VolumeEnd {
    fn reached(&self, veval: &VolumeEval, p: &PathPoint) -> bool {
        let d = -p.u[3 * self.apex + 2];
        let v = veval.volume(&p.u, p.lambda);
        d >= 2.0 * self.height || v >= self.v_end - 1e-9 * self.v_end.abs()
    }
}

impl PvRun<'_> {
    /// Prescribes the cavity volume from `v_ref` in `volume_steps` steps over `volume_factor`
    /// cap volumes (the pressure is the free multiplier), and continues by arc-length where a
    /// volume step fails.
    pub(super) fn volume_stage(&mut self, v_ref: f64) -> VolumeStage {
        let total_dv = self.opts.volume_factor * self.subject.cap_volume;
        let end = VolumeEnd {
            apex: self.subject.apex,
            height: self.subject.height,
            v_end: v_ref + total_dv,
        };
        let res = self.trace_volume(total_dv / self.opts.volume_steps.max(1) as f64, &end);
        self.iterations += res.total_iterations;
        let mut stage = VolumeStage {
            curve: self.points(&res, 0),
            volume_controlled: 0,
            last_state: None,
        };
        self.keep("volume", &res);
        let mut note = StageNote::from_termination("volume", &res, "completed");
        if matches!(res.termination, Termination::CriticalPoint { .. }) {
            // a limit-point probe after a failed volume step: the path itself failed
            note.outcome = "not-converged".into();
        }
        let failed = note.outcome == "not-converged" || note.outcome == "max-steps";
        self.stages.push(note);
        stage.volume_controlled = stage.curve.len();
        if let Some(p) = res.points.last() {
            stage.last_state = Some((p.u.clone(), p.lambda, p.negative_pivots));
        }
        if failed && res.points.len() >= 2 {
            self.continue_by_arc_length(&res, total_dv, &end, &mut stage);
        }
        stage
    }

    /// The volume-controlled trace, `dv` per nominal step, to `end`.
    fn trace_volume(&mut self, dv: f64, end: &VolumeEnd) -> PathResult {
        let n = self.subject.model.num_dofs();
        let v_end = end.v_end;
        let ve = self.veval.clone();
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
            ..self.base
        };
        popts.newton.max_iter = 30;
        let ve = self.veval.clone();
        let control = PathControl::Custom(factory);
        trace_path(
            &mut self.subject.model,
            &vec![0.0; n],
            0.0,
            control,
            &popts,
            &mut |p| {
                if end.reached(&ve, p) {
                    StepDecision::Stop
                } else {
                    StepDecision::Continue
                }
            },
        )
    }

    /// Continues a failed volume-controlled path `res` by arc-length in `(u, p)` from its last
    /// two points (passes turning points of the volume too), to `end` or until the path turns
    /// back 2 % of the volume range below its start volume.
    fn continue_by_arc_length(
        &mut self,
        res: &PathResult,
        total_dv: f64,
        end: &VolumeEnd,
        stage: &mut VolumeStage,
    ) {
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
                .max(1e-9 * self.subject.height);
        let dir = if b.lambda < a.lambda { -1.0 } else { 1.0 };
        let control = cylindrical(ds, 1e-3, 4.0);
        let aopts = PathOptions {
            stop_on_critical: false,
            locate_critical: false,
            initial_direction: dir,
            max_steps: self.opts.volume_steps.max(1),
            ..self.base
        };
        let ve = self.veval.clone();
        let v1 = ve.volume(&b.u, b.lambda);
        let arc = trace_path(
            &mut self.subject.model,
            &b.u,
            b.lambda,
            control,
            &aopts,
            &mut |p| {
                let turned_back = ve.volume(&p.u, p.lambda) < v1 - 0.02 * total_dv;
                if end.reached(&ve, p) || turned_back {
                    StepDecision::Stop
                } else {
                    StepDecision::Continue
                }
            },
        );
        self.iterations += arc.total_iterations;
        stage.curve.extend(self.points(&arc, 1));
        self.keep("volume-arc", &arc);
        self.stages
            .push(StageNote::from_termination("volume-arc", &arc, "completed"));
        if let Some(p) = arc.points.last().filter(|_| arc.points.len() > 1) {
            stage.last_state = Some((p.u.clone(), p.lambda, p.negative_pivots));
        }
    }
}
