//! Pressure schedules with inertia: from a state of rest, some inlets of a sheet follow given
//! gauge-pressure histories while the equation of motion `M a + C v + r(u, t) = 0` is
//! integrated (`manta_dynamics`, lumped mass, mass-proportional damping `α M` and an objective
//! Kelvin–Voigt viscosity of relaxation time `τ`); the state
//! the sheet settles in at the end is the stable equilibrium at the final pressures, found by
//! energy minimisation from the last state and certified ([`relax_to_stable`]). The mass and
//! any fluid forces are those of the sheet's surroundings ([`super::medium`]).
//!
//! Time scales come from the sheet: `f1` is the lowest natural frequency about the starting
//! state, the damping ratio `ζ` is matched at `f1` and `10 f1` (modal ratio
//! `α/2ω + τω/2`, Rayleigh's fit with `τ` in place of `β`), the first step is
//! `step_fraction / f1` and the adaptive step is kept below `max_step_periods / f1`.

use manta_dynamics::{
    integrate_with_forces, natural_frequencies, AdaptiveOptions, CavityPressureLoading,
    DynamicOptions, EnergyRecord, History, ModeOptions, Observation, Rayleigh, Scheme,
    ViscousForce,
};
use manta_model::ShellModel;
use manta_solvers::Problem;
use serde::Serialize;

use super::medium::Surroundings;
use super::relax::{relax_to_stable, Relaxed};
use crate::sheet::Sheet;
use crate::StudyError;

/// One inlet's gauge pressure (kPa) over time (s).
#[derive(Clone, Debug)]
pub struct InletSchedule {
    pub inlet: usize,
    pub pressure_kpa: History,
}

impl InletSchedule {
    /// Rise from 0 at `start` to `peak` over `rise`, hold for `hold`, vent to 0 over `vent`
    /// (kPa, s).
    pub fn pulse(inlet: usize, start: f64, peak: f64, rise: f64, hold: f64, vent: f64) -> Self {
        let t = [
            start,
            start + rise,
            start + rise + hold,
            start + rise + hold + vent,
        ];
        InletSchedule {
            inlet,
            pressure_kpa: History::Table {
                points: vec![(t[0], 0.0), (t[1], peak), (t[2], peak), (t[3], 0.0)],
            },
        }
    }
}

/// How the motion is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ScheduleOptions {
    pub scheme: Scheme,
    /// Damping ratio at `f1` and `10 f1` (mass-proportional and Kelvin–Voigt parts).
    pub damping_ratio: f64,
    /// Allowed local displacement error per step (mm).
    pub adaptive_tolerance_mm: f64,
    /// First step as a fraction of the lowest period.
    pub step_fraction: f64,
    /// Largest step as a fraction of the lowest period.
    pub max_step_periods: f64,
    pub max_steps: usize,
    /// Relative residual at which a step's Newton iteration has converged (2 x 1 strip,
    /// mesh 2.4: 1e-7 takes 20 % fewer iterations than 1e-9 for the same burst to 5 digits).
    pub newton_tolerance: f64,
    /// States kept for the animation, at most.
    pub frames: usize,
}

impl Default for ScheduleOptions {
    fn default() -> Self {
        ScheduleOptions {
            scheme: Scheme::EnergyConsistent,
            damping_ratio: 0.02,
            adaptive_tolerance_mm: 2e-3,
            step_fraction: 1.0 / 50.0,
            max_step_periods: 1.0 / 20.0,
            max_steps: 50_000,
            newton_tolerance: 1e-7,
            frames: 100,
        }
    }
}

impl ScheduleOptions {
    pub fn validate(&self) -> Result<(), StudyError> {
        for (field, v) in [
            ("adaptive tolerance", self.adaptive_tolerance_mm),
            ("step fraction", self.step_fraction),
            ("max step periods", self.max_step_periods),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(StudyError::invalid(field, v, "a finite value > 0"));
            }
        }
        if !(self.damping_ratio.is_finite() && (0.0..=1.0).contains(&self.damping_ratio)) {
            return Err(StudyError::invalid(
                "damping ratio",
                self.damping_ratio,
                "0 <= ratio <= 1",
            ));
        }
        if !(self.newton_tolerance > 0.0 && self.newton_tolerance < 1e-2) {
            return Err(StudyError::invalid(
                "newton tolerance",
                self.newton_tolerance,
                "0 < tolerance < 1e-2",
            ));
        }
        if self.max_steps == 0 {
            return Err(StudyError::invalid("max steps", 0, ">= 1"));
        }
        self.scheme
            .validate()
            .map_err(|e| StudyError::Invalid(e.to_string()))
    }
}

/// One accepted time step.
#[derive(Clone, Debug, Serialize)]
pub struct ScheduleSample {
    pub time_s: f64,
    /// Gauge pressure of each schedule's inlet (kPa), in the schedules' order.
    pub pressures_kpa: Vec<f64>,
    /// The caller's probes at this state (e.g. tip displacement, mm).
    pub probes: Vec<f64>,
    /// Which domes are inverted.
    pub inverted: Vec<bool>,
    pub energy: EnergyRecord,
}

/// Everything a schedule run gives.
#[derive(Debug)]
pub struct ScheduleRun {
    pub samples: Vec<ScheduleSample>,
    /// `(time, u)` for the animation.
    pub frames: Vec<(f64, Vec<f64>)>,
    /// The stable state settled in at the final pressures (`None` when the run failed before
    /// its end: then `u_end` is the last converged state).
    pub rest: Option<Relaxed>,
    pub u_end: Vec<f64>,
    pub end_time_s: f64,
    pub first_frequency_hz: f64,
    /// Mass-proportional damping (its `beta` is 0) and the Kelvin–Voigt relaxation time (s).
    pub rayleigh: Rayleigh,
    pub viscous_tau_s: f64,
    /// `max_t |B| / max(|W|, T + U)`.
    pub energy_balance_error: f64,
    pub steps: usize,
    pub rejected_steps: usize,
    pub step_cuts: usize,
    pub newton_iterations: usize,
    /// Where the integration stopped early.
    pub failure: Option<String>,
}

/// The lowest natural frequency (Hz) of the vented sheet about the equilibrium `u` with the
/// mass of its surroundings (its own lumped mass in air, with the added mass in water).
pub fn lowest_frequency(
    sheet: &mut Sheet,
    u: &[f64],
    surroundings: &Surroundings,
) -> Result<f64, StudyError> {
    sheet.pressurise(&[])?;
    let mass = &surroundings.mass;
    // f1 only sets time scales; on long strips the relative residual of the lowest mode stalls
    // near 1e-6 (f1 of a few Hz beside dome modes of kHz), far below what a time scale needs
    let opts = ModeOptions {
        tolerance: 1e-5,
        ..ModeOptions::default()
    };
    let modes = natural_frequencies(&mut sheet.model, mass, u, 0.0, 1, &opts)
        .map_err(|e| StudyError::solve("modes about the start", e.to_string()))?;
    Ok(modes[0].frequency_hz)
}

/// What the caller watches at every accepted step.
pub struct Watch<'a> {
    /// Values recorded in each sample (e.g. a tip displacement, mm).
    pub probes: &'a dyn Fn(&[f64]) -> Vec<f64>,
    /// Told the time (s) reached.
    pub progress: &'a dyn Fn(f64),
}

/// Integrates `schedules` from rest at `start` (an equilibrium with every inlet vented, whose
/// lowest natural frequency is `f1` Hz, see [`lowest_frequency`]) up to `end_s` with the mass
/// and fluid forces of `surroundings`, sampling the watch's probes at every step; the other
/// inlets stay vented.
pub fn run_schedule(
    sheet: &mut Sheet,
    start: &[f64],
    (f1, end_s): (f64, f64),
    schedules: &[InletSchedule],
    (opts, surroundings): (&ScheduleOptions, &Surroundings),
    watch: &Watch,
) -> Result<ScheduleRun, StudyError> {
    opts.validate()?;
    crate::checks::positive("first frequency", f1, "Hz")?;
    if !(end_s.is_finite() && end_s > 0.0) {
        return Err(StudyError::invalid(
            "end time",
            end_s,
            "a finite value > 0 s",
        ));
    }
    if sheet.setup.density <= 0.0 {
        return Err(StudyError::invalid(
            "density",
            sheet.setup.density,
            "> 0 tonne/mm^3 for dynamics",
        ));
    }
    let loading = cavity_loading(sheet, schedules)?;
    sheet.pressurise(&[])?;
    let n = sheet.model.num_dofs();
    let mass = &surroundings.mass;
    let period = 1.0 / f1;
    let fit = Rayleigh::from_ratio(opts.damping_ratio, f1, 10.0 * f1)
        .map_err(|e| StudyError::Invalid(e.to_string()))?;
    // β K₀ with the initial stiffness damps the large rotations of a long strip as if they
    // strained it (it crept back over seconds after a burst); a Kelvin–Voigt viscosity of the
    // same modal ratio τω/2 = βω/2 is objective, so β goes into τ
    let rayleigh = Rayleigh {
        alpha: fit.alpha,
        beta: 0.0,
    };
    let dyn_opts = DynamicOptions {
        scheme: opts.scheme,
        rayleigh,
        viscous_tau: fit.beta,
        step: opts.step_fraction * period,
        adaptive: Some(AdaptiveOptions {
            tolerance: opts.adaptive_tolerance_mm,
            min_step: 1e-7 * period,
            max_step: opts.max_step_periods * period,
            ..AdaptiveOptions::default()
        }),
        min_step: 1e-8 * period,
        max_steps: opts.max_steps,
        end_time: end_s,
        newton_tolerance: opts.newton_tolerance,
        ..DynamicOptions::default()
    };
    let frame_dt = end_s / opts.frames.max(1) as f64;
    let mut samples = Vec::new();
    let mut frames: Vec<(f64, Vec<f64>)> = Vec::new();
    let frames_of = |t: f64, frames: &[(f64, Vec<f64>)]| {
        frames
            .last()
            .is_none_or(|f| t - f.0 >= frame_dt * (1.0 - 1e-9))
    };
    let forces: Vec<Box<dyn ViscousForce<ShellModel>>> = surroundings
        .drag
        .iter()
        .map(|d| Box::new(d.clone()) as Box<dyn ViscousForce<ShellModel>>)
        .collect();
    let res = integrate_with_forces(
        &mut sheet.model,
        &loading,
        mass,
        (start, &vec![0.0; n], 0.0),
        &dyn_opts,
        forces,
        &mut |s| {
            samples.push(ScheduleSample {
                time_s: s.time,
                pressures_kpa: schedules
                    .iter()
                    .map(|c| c.pressure_kpa.value(s.time))
                    .collect(),
                probes: (watch.probes)(s.u),
                inverted: sheet.frames.inverted(s.u),
                energy: s.energy,
            });
            if frames_of(s.time, &frames) {
                frames.push((s.time, s.u.to_vec()));
            }
            (watch.progress)(s.time);
            Observation::Continue
        },
    )
    .map_err(|e| StudyError::solve("dynamics", e.to_string()))?;
    if frames.last().map(|f| f.0) != Some(res.time) {
        frames.push((res.time, res.u.clone()));
    }
    let failure = res.failure.as_ref().map(|f| f.to_string());
    // the loading left the cavities at their final pressures: settle there
    let final_kpa: Vec<f64> = schedules
        .iter()
        .map(|c| c.pressure_kpa.value(res.time))
        .collect();
    let rest = if failure.is_none() && final_kpa.iter().all(|&p| p == 0.0) {
        sheet.pressurise(&[])?;
        Some(relax_to_stable(sheet, &res.u, 0.0)?)
    } else {
        None
    };
    Ok(ScheduleRun {
        samples,
        frames,
        rest,
        energy_balance_error: res.audit.max_balance / res.audit.scale().max(f64::MIN_POSITIVE),
        u_end: res.u,
        end_time_s: res.time,
        first_frequency_hz: f1,
        rayleigh,
        viscous_tau_s: fit.beta,
        steps: res.steps,
        rejected_steps: res.rejected,
        step_cuts: res.cuts,
        newton_iterations: res.newton_iterations,
        failure,
    })
}

/// The cavities of each schedule's inlet follow its history; the sheet's own loads (gravity)
/// stay at full value.
fn cavity_loading(
    sheet: &Sheet,
    schedules: &[InletSchedule],
) -> Result<CavityPressureLoading, StudyError> {
    let mut cavities = Vec::new();
    for s in schedules {
        s.pressure_kpa
            .validate()
            .map_err(|e| StudyError::Invalid(format!("schedule of inlet {}: {e}", s.inlet)))?;
        let domes = sheet.domes_on(&[s.inlet]);
        if domes.is_empty() {
            return Err(StudyError::invalid(
                "schedule inlet",
                s.inlet,
                "an inlet that feeds at least one chamber",
            ));
        }
        cavities.extend(
            domes
                .iter()
                .filter_map(|&d| sheet.dome_cavity[d])
                .map(|c| (c, s.pressure_kpa.clone())),
        );
    }
    Ok(CavityPressureLoading {
        load_factor: History::Constant { value: 0.0 },
        cavities,
    })
}
