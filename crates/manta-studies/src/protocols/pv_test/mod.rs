//! Pneumatic test of a sheet with one cavity: the cavity under a dome is inflated, which
//! pushes the dome down through the sheet (the watched apex goes from `+h` to about `-h`), and
//! vented again. The design supplies the model, the apex, the dome's scales and a mirrored
//! start ([`PvSubject`]); the dome cell is one such design.
//!
//! Three stages, each keeping what it computed when a later one fails:
//!
//! 1. **Pressure control** ([`pressure`]): the cavity pressure `p = lambda * 1 kPa` is traced
//!    from 0 by cylindrical arc-length, stopping at the first critical point, where the
//!    pressurised dome loses stability: that pressure is the *inversion pressure*, whether the
//!    point is a limit point (pressure maximum of the symmetric branch) or an asymmetric
//!    bifurcation before it (the kind is reported; with rigid base folds tall domes bifurcate
//!    first). No critical point up to `max_pressure_kpa` means no snap (`None`). Just past it,
//!    the snap at fixed pressure is followed by energy minimisation from the critical state
//!    pushed along its null vector.
//! 2. **Volume control** ([`volume`]): the cavity volume is prescribed step by step (the
//!    pressure is the free Lagrange multiplier), which passes the pressure maximum; the p–V
//!    curve is recorded until the apex is `2 h` down or the volume has grown by
//!    `volume_factor` cap volumes.
//! 3. **Vent** ([`vent`]): from the last volume-controlled state the pressure is lowered to 0
//!    under load control. A limit point on the way down means the dome snaps back (final state
//!    "ground", `u = 0`); otherwise the state at `p = 0` is "inverted" if the apex is below the
//!    sheet. When the volume-controlled path ends on an unstable branch, the snapped state of
//!    stage 1 is vented instead: energy minimisation at `p = 0` from it finds the stable state
//!    the cell settles in (inverted if that exists, ground otherwise); without either, the
//!    sheet is released from its mirrored dome at `p = 0`.
//!    The final state is certified vented (pressure model at `p = 0`) and sealed (isothermal
//!    gas at ambient pressure and the final volume).
//!
//! Apex displacements are positive downward (`-u_z` of the apex node), in mm; pressures are
//! gauge pressures in kPa; volumes in mm^3.

mod notes;
mod pressure;
mod vent;
mod volume;

use std::time::Instant;

use manta_geometry::DesignMesh;
use manta_model::ShellModel;
use manta_solvers::{ArcLengthKind, CriticalKind, PathControl, PathOptions, PathResult, Problem};
use serde::Serialize;

pub use notes::{Certificate, PvPoint, StageNote, VentedState};

use crate::StudyError;
use volume::VolumeEval;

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

/// A sheet design as the pneumatic test sees it.
pub struct PvSubject {
    /// The sheet with its one cavity (cavity 0) under pressure control, `p = lambda * 1 kPa`.
    pub model: ShellModel,
    /// The meshed design (written with the states).
    pub mesh: DesignMesh,
    /// Node whose downward displacement is watched (the apex of the inflated dome).
    pub apex: usize,
    /// As-made height of the dome (mm): the apex passes `height` down when the dome inverts.
    pub height: f64,
    /// Sheet thickness (mm): the size of the push off a critical state.
    pub thickness: f64,
    /// Volume the dome sweeps when it inverts once (mm^3): sets the volume stage's range.
    pub cap_volume: f64,
    /// A displacement with the dome mirrored through its base plane: the release start of the
    /// last vent fallback.
    pub mirrored: Vec<f64>,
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

/// Cylindrical arc-length control of initial step `ds`, between `min` and `max` times it.
fn cylindrical<'c>(ds: f64, min: f64, max: f64) -> PathControl<'c, ShellModel> {
    PathControl::ArcLength {
        initial_step: ds,
        min_step: min * ds,
        max_step: max * ds,
        kind: ArcLengthKind::Cylindrical,
    }
}

/// One pneumatic test while its stages run: the subject and what the stages have recorded.
struct PvRun<'a> {
    subject: PvSubject,
    opts: &'a PneumaticOptions,
    veval: VolumeEval,
    /// Path options every stage starts from.
    base: PathOptions,
    stages: Vec<StageNote>,
    states: Vec<(String, f64, Vec<f64>)>,
    iterations: usize,
}

impl PvRun<'_> {
    /// The pneumatic point of the converged state `(u, lambda)`.
    fn point(&self, u: &[f64], lambda: f64, neg: Option<usize>) -> PvPoint {
        let s = self.subject.model.cavity_states(u, lambda);
        PvPoint {
            pressure_kpa: lambda,
            volume_mm3: s.first().map(|c| c.volume).unwrap_or(f64::NAN),
            apex_displacement_mm: -u[3 * self.subject.apex + 2],
            negative_pivots: neg,
        }
    }

    /// The pneumatic points of a traced path.
    fn points(&self, res: &PathResult, skip: usize) -> Vec<PvPoint> {
        res.points
            .iter()
            .skip(skip)
            .map(|p| self.point(&p.u, p.lambda, p.negative_pivots))
            .collect()
    }

    /// Keeps the full state of every `keep_every`-th point of `res` (and its last) for output.
    fn keep(&mut self, stage: &str, res: &PathResult) {
        let n = res.points.len();
        let every = self.opts.keep_every.max(1);
        for (k, p) in res.points.iter().enumerate() {
            if k % every == 0 || k + 1 == n {
                self.states.push((stage.into(), p.lambda, p.u.clone()));
            }
        }
    }

    /// Downward displacement of the apex in `u` (mm).
    fn apex_down(&self, u: &[f64]) -> f64 {
        -u[3 * self.subject.apex + 2]
    }
}

/// Runs the pneumatic test of `subject`.
pub fn run(subject: PvSubject, opts: &PneumaticOptions) -> Result<PneumaticResult, StudyError> {
    let start = Instant::now();
    let n = subject.model.num_dofs();
    let veval = VolumeEval::new(&subject.model);
    let v_ref = veval.volume(&vec![0.0; n], 0.0);
    let v_cap = subject.cap_volume;
    let mut base = PathOptions {
        max_steps: opts.max_steps,
        ..PathOptions::default()
    };
    base.newton.max_iter = 20;
    let mut run = PvRun {
        subject,
        opts,
        veval,
        base,
        stages: Vec::new(),
        states: Vec::new(),
        iterations: 0,
    };
    let pressure = run.pressure_stage();
    let volume = run.volume_stage(v_ref);
    let extremes = volume::PvExtremes::of(&volume.curve);
    if pressure.path.is_empty() && volume.curve.is_empty() {
        return Err(StudyError::solve(
            "pneumatic",
            format!("nothing could be computed: {:?}", run.stages),
        ));
    }
    let vented = run.vent_stage(volume.last_state.as_ref(), pressure.snapped.as_ref());
    let finals = run.certify_final(vented.final_u.as_deref());
    let nodes = run.subject.model.num_nodes();
    Ok(PneumaticResult {
        inversion_pressure_kpa: pressure.inversion,
        first_critical_kind: pressure.first_kind,
        first_critical_pressure_kpa: pressure.first_pressure,
        pressure_path: pressure.path,
        pv_curve: volume.curve,
        pv_volume_controlled: volume.volume_controlled,
        max_pressure_on_pv_kpa: extremes.max_pressure,
        max_pressure_volume_mm3: extremes.max_pressure_volume,
        min_pressure_after_max_kpa: extremes.min_pressure_after_max,
        vent_path: vented.path,
        snap_back_pressure_kpa: vented.snap_back,
        vented_final_state: vented.final_state,
        vented_certificate: finals.vented,
        sealed_certificate: finals.sealed,
        final_apex_displacement_mm: finals.apex_displacement,
        final_volume_mm3: finals.volume,
        reference_volume_mm3: v_ref,
        cap_volume_mm3: v_cap,
        nodes,
        dofs: n,
        newton_iterations: run.iterations,
        wall_s: start.elapsed().as_secs_f64(),
        stages: run.stages,
        states: run.states,
        mesh: run.subject.mesh,
    })
}

/// How a critical point's kind is written in files and summaries.
pub(crate) fn kind_name(k: CriticalKind) -> &'static str {
    match k {
        CriticalKind::LimitPoint => "limit-point",
        CriticalKind::Bifurcation => "bifurcation",
        CriticalKind::Unknown => "unknown",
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
