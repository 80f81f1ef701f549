//! Snap dynamics of a sheet with one cavity under a dome: a pressure pulse into the cavity,
//! then venting. The design supplies the model, mesh, watched apex and dome height
//! ([`PulseSubject`]); the dome cell is one such design.
//!
//! Default protocol ("pulse"): the chamber gauge pressure rises linearly over `rise_s` to
//! `pulse_factor` times the static inversion pressure (the first limit point of the
//! pressure-controlled path, computed first unless `pulse_pressure_kpa` is given), holds until
//! the snap has finished (the apex has passed through the sheet plane and `settle_periods`
//! periods of the lowest flat-state mode have passed, at most `max_hold_s`), then vents
//! linearly over `vent_s` and rings down for `ring_periods` periods. The final state is the
//! static equilibrium at zero pressure reached by Newton from the end of the ring-down;
//! "inverted" when its apex is below the sheet plane, "ground" otherwise (the classification of
//! the static pneumatic test).
//!
//! "Quasi-static" protocol: strongly dissipative time stepping (generalized-alpha with
//! `rho_inf = 0`, mass-proportional damping `quasi_static_zeta` times critical for the lowest
//! mode) under a slow ramp up to the peak and back to 0 over `quasi_static_periods` periods
//! each: the state jumps between stable branches as in ABAQUS' quasi-static implicit dynamics;
//! the pressure at the jump compares with the arc-length limit point.
//!
//! Apex displacement positive downward (mm), pressure gauge (kPa), energies mJ, time s.

mod features;
mod phases;

use std::time::Instant;

use manta_dynamics::{EnergyRecord, Rayleigh, Scheme};
use manta_geometry::DesignMesh;
use manta_model::ShellModel;
use manta_solvers::{linear_response, CriticalKind, Problem};
use serde::{Deserialize, Serialize};

pub use features::ringing;
use features::SnapFeatures;
use phases::{integrate_phases, settled_apex, PulsePlan, PulseSetup, Recorder};

use crate::StudyError;

/// Protocol of the dynamic test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    Pulse,
    QuasiStatic,
}

/// Mass matrix choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MassKind {
    Lumped,
    Consistent,
}

/// Options of the dynamic dome test (every field has a default; see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicDomeOptions {
    pub protocol: Protocol,
    /// Peak pressure (kPa); `None`: `pulse_factor` x the static inversion pressure.
    pub pulse_pressure_kpa: Option<f64>,
    pub pulse_factor: f64,
    pub rise_s: f64,
    pub vent_s: f64,
    pub settle_periods: f64,
    pub max_hold_s: f64,
    pub ring_periods: f64,
    pub scheme: Scheme,
    /// Rayleigh damping ratio at the lowest flat-state frequency f1 and at 10 f1.
    pub damping_ratio: f64,
    /// Relaxation time of the Kelvin–Voigt viscous material (s), added to the Rayleigh
    /// damping (objective: no damping of rigid motion; ratio `tau omega / 2` per mode); 0: none.
    pub viscous_tau_s: f64,
    pub mass: MassKind,
    /// Local error tolerance of the adaptive steps (mm); `None`: fixed steps.
    pub adaptive_tolerance_mm: Option<f64>,
    /// Initial (or fixed) step as a fraction of the lowest period.
    pub step_fraction: f64,
    pub quasi_static_zeta: f64,
    pub quasi_static_periods: f64,
    /// Keep every state for the animation at most this many times.
    pub frames: usize,
    pub max_steps: usize,
}

impl Default for DynamicDomeOptions {
    fn default() -> Self {
        DynamicDomeOptions {
            protocol: Protocol::Pulse,
            pulse_pressure_kpa: None,
            pulse_factor: 1.5,
            rise_s: 2e-3,
            vent_s: 2e-3,
            settle_periods: 10.0,
            max_hold_s: 20e-3,
            ring_periods: 20.0,
            scheme: Scheme::EnergyConsistent,
            damping_ratio: 0.02,
            viscous_tau_s: 0.0,
            mass: MassKind::Lumped,
            adaptive_tolerance_mm: Some(2e-3),
            step_fraction: 1.0 / 20.0,
            quasi_static_zeta: 3.0,
            quasi_static_periods: 60.0,
            frames: 120,
            max_steps: 50_000,
        }
    }
}

impl DynamicDomeOptions {
    pub fn validate(&self) -> Result<(), StudyError> {
        let pos = |f: &str, v: f64, unit: &str| -> Result<(), StudyError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(StudyError::invalid(
                    f,
                    v,
                    &format!("a finite value > 0 {unit}"),
                ))
            }
        };
        if let Some(p) = self.pulse_pressure_kpa {
            pos("pulse-pressure", p, "kPa")?;
        }
        pos("pulse-factor", self.pulse_factor, "")?;
        pos("rise", self.rise_s, "s")?;
        pos("vent", self.vent_s, "s")?;
        pos("settle-periods", self.settle_periods, "")?;
        pos("max-hold", self.max_hold_s, "s")?;
        pos("ring-periods", self.ring_periods, "")?;
        pos("step-fraction", self.step_fraction, "")?;
        pos("quasi-static-zeta", self.quasi_static_zeta, "")?;
        pos("quasi-static-periods", self.quasi_static_periods, "")?;
        if !(self.damping_ratio.is_finite() && self.damping_ratio >= 0.0) {
            return Err(StudyError::invalid(
                "damping-ratio",
                self.damping_ratio,
                "a finite value >= 0",
            ));
        }
        if !(self.viscous_tau_s.is_finite() && self.viscous_tau_s >= 0.0) {
            return Err(StudyError::invalid(
                "viscous-tau",
                self.viscous_tau_s,
                "a finite value >= 0 s",
            ));
        }
        if let Some(t) = self.adaptive_tolerance_mm {
            pos("adaptive-tolerance", t, "mm")?;
        }
        if self.max_steps == 0 {
            return Err(StudyError::invalid("max-steps", 0, ">= 1"));
        }
        self.scheme
            .validate()
            .map_err(|e| StudyError::Invalid(e.to_string()))
    }
}

/// One sample of the time history.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sample {
    pub time_s: f64,
    pub pressure_kpa: f64,
    pub apex_displacement_mm: f64,
    pub apex_velocity_mm_s: f64,
    pub dt_s: f64,
    pub energy: EnergyRecord,
}

/// Result of the dynamic test.
#[derive(Clone, Debug, Serialize)]
pub struct DynamicDomeResult {
    pub protocol: Protocol,
    pub final_state: String,
    pub final_apex_displacement_mm: f64,
    pub static_inversion_pressure_kpa: Option<f64>,
    pub peak_pressure_kpa: f64,
    /// Time from the start of the pulse at which the apex passes the sheet plane (s).
    pub snap_time_s: Option<f64>,
    /// Time for the apex to travel from 25 % to 75 % of `2 h` (s).
    pub snap_duration_s: Option<f64>,
    /// Pressure at the moment the apex passes the sheet plane (kPa).
    pub snap_pressure_kpa: Option<f64>,
    /// Quasi-static protocol: pressure on the way down at which the dome returns (kPa).
    pub snap_back_pressure_kpa: Option<f64>,
    pub peak_apex_velocity_mm_s: f64,
    pub ringing_frequency_hz: Option<f64>,
    /// Damping ratio from the logarithmic decrement of the ring-down.
    pub ringing_damping_ratio: Option<f64>,
    pub first_frequency_hz: f64,
    pub rayleigh: Rayleigh,
    /// Kelvin–Voigt relaxation time used (s), and the energy it dissipated (mJ).
    pub viscous_tau_s: f64,
    pub viscous_dissipated_mj: f64,
    pub scheme: String,
    /// `max_t |B| / max(|W|, T + U)` over the whole run.
    pub energy_balance_error: f64,
    pub external_work_mj: f64,
    pub dissipated_mj: f64,
    pub steps: usize,
    pub rejected_steps: usize,
    pub step_cuts: usize,
    pub newton_iterations: usize,
    pub dofs: usize,
    pub wall_s: f64,
    pub steps_per_second: f64,
    /// Where a run stopped early (the history keeps the last converged state).
    pub failure: Option<String>,
    #[serde(skip)]
    pub history: Vec<Sample>,
    /// `(time, u)` for the animation.
    #[serde(skip)]
    pub frames: Vec<(f64, Vec<f64>)>,
    #[serde(skip)]
    pub mesh: DesignMesh,
}

/// A sheet design as the dynamic test sees it.
pub struct PulseSubject {
    /// The sheet with its one cavity (cavity 0) under pressure control, `p = lambda * 1 kPa`,
    /// and a density.
    pub model: ShellModel,
    /// The meshed design (written with the frames).
    pub mesh: DesignMesh,
    /// Node whose downward displacement is watched (the apex of the pulsed dome).
    pub apex: usize,
    /// As-made dome height (mm): the apex passes `height` down when the dome inverts.
    pub height: f64,
}

/// The inversion pressure (kPa) of the static pneumatic test of a dome of `height` (mm): first limit point of the
/// pressure-controlled path (arc-length), `None` when none is found below `max_kpa` or the
/// first critical point is not a limit point at a positive pressure (the traced path can turn
/// back to negative pressures on coarse meshes of tall domes: then give the pulse pressure).
pub fn static_inversion_pressure(
    height: f64,
    model: &mut ShellModel,
    apex: usize,
    max_kpa: f64,
) -> Result<Option<f64>, StudyError> {
    let n = model.num_dofs();
    let u_lin =
        linear_response(model, 1.0).map_err(|e| StudyError::solve("inversion", e.to_string()))?;
    let a1 = u_lin[3 * apex + 2].abs().max(1e-300);
    let norm = u_lin.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
    let ds = norm * (height / 20.0) / a1;
    let first = crate::protocols::limit::first_critical_point(
        model,
        &vec![0.0; n],
        (ds, 2.0 * ds),
        max_kpa,
    );
    Ok(first
        .filter(|c| c.kind == CriticalKind::LimitPoint && c.lambda_estimate > 0.0)
        .map(|c| c.lambda_estimate))
}

/// Runs the dynamic test of `subject`; its wall time counts from `started` (the study's
/// start, meshing included).
pub fn run(
    mut subject: PulseSubject,
    opts: &DynamicDomeOptions,
    started: Instant,
) -> Result<DynamicDomeResult, StudyError> {
    opts.validate()?;
    let setup = PulseSetup::new(&mut subject, opts)?;
    let plan = PulsePlan::new(opts, &setup)?;
    let mut recorder = Recorder::new(opts, &setup, &plan);
    let totals = integrate_phases(&mut subject, &setup, &plan, opts, &mut recorder)?;
    if recorder.frames.last().map(|f| f.0) != Some(totals.time) {
        recorder.frames.push((totals.time, totals.u.clone()));
    }
    let final_apex = settled_apex(&mut subject, &totals.u);
    let features = SnapFeatures::of(
        &recorder.history,
        &subject,
        &setup,
        &plan,
        &totals,
        opts,
        final_apex,
    );
    let wall = started.elapsed().as_secs_f64();
    Ok(DynamicDomeResult {
        protocol: opts.protocol,
        final_state: if final_apex > subject.height {
            "inverted"
        } else {
            "ground"
        }
        .to_string(),
        final_apex_displacement_mm: final_apex,
        static_inversion_pressure_kpa: setup.static_p,
        peak_pressure_kpa: setup.peak,
        snap_time_s: features.snap_time,
        snap_duration_s: features.snap_duration,
        snap_pressure_kpa: features.snap_pressure,
        snap_back_pressure_kpa: features.snap_back,
        peak_apex_velocity_mm_s: features.peak_velocity,
        ringing_frequency_hz: features.ring_frequency,
        ringing_damping_ratio: features.ring_damping,
        first_frequency_hz: setup.f1,
        rayleigh: plan.rayleigh,
        viscous_tau_s: opts.viscous_tau_s,
        viscous_dissipated_mj: totals.viscous_dissipated,
        scheme: plan.scheme.name(),
        energy_balance_error: totals.max_balance / totals.scale.max(f64::MIN_POSITIVE),
        external_work_mj: totals.offset.external_work,
        dissipated_mj: totals.offset.dissipated,
        steps: totals.steps,
        rejected_steps: totals.rejected,
        step_cuts: totals.cuts,
        newton_iterations: totals.newton_iterations,
        dofs: subject.model.num_dofs(),
        wall_s: wall,
        steps_per_second: totals.steps as f64 / wall.max(1e-9),
        failure: totals.failure,
        history: recorder.history,
        frames: recorder.frames,
        mesh: subject.mesh,
    })
}
