//! Snap dynamics of the pneumatic dome cell: a pressure pulse into the chamber, then venting.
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

use std::time::Instant;

use manta_dynamics::{
    integrate, natural_frequencies, AdaptiveOptions, DynamicOptions, EnergyRecord, History,
    LoadFactorLoading, Mass, ModeOptions, Observation, Rayleigh, Scheme, StepRecord,
};
use manta_geometry::DesignMesh;
use manta_model::ShellModel;
use manta_solvers::{linear_response, newton_solve, CriticalKind, NewtonOptions, Problem};
use serde::{Deserialize, Serialize};

use super::cell::DomeCell;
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

/// The inversion pressure (kPa) of the static pneumatic test: first limit point of the
/// pressure-controlled path (arc-length), `None` when none is found below `max_kpa` or the
/// first critical point is not a limit point at a positive pressure (the traced path can turn
/// back to negative pressures on coarse meshes of tall domes: then give the pulse pressure).
pub fn static_inversion_pressure(
    cell: &DomeCell,
    model: &mut ShellModel,
    apex: usize,
    max_kpa: f64,
) -> Result<Option<f64>, StudyError> {
    let n = model.num_dofs();
    let u_lin =
        linear_response(model, 1.0).map_err(|e| StudyError::solve("inversion", e.to_string()))?;
    let a1 = u_lin[3 * apex + 2].abs().max(1e-300);
    let norm = u_lin.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
    let ds = norm * (cell.height / 20.0) / a1;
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

fn crossings(t: &[f64], x: &[f64], level: f64) -> Vec<f64> {
    (1..x.len())
        .filter(|&i| (x[i - 1] - level) * (x[i] - level) <= 0.0 && x[i] != x[i - 1])
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (level - x[i - 1]) / (x[i] - x[i - 1]))
        .collect()
}

/// Frequency (Hz) and damping ratio of the oscillation of `x` about `level`.
pub fn ringing(t: &[f64], x: &[f64], level: f64) -> (Option<f64>, Option<f64>) {
    let c = crossings(t, x, level);
    // crossings come two per period
    let freq = (c.len() >= 3).then(|| 0.5 * (c.len() - 1) as f64 / (c[c.len() - 1] - c[0]));
    // peaks of |x - level| between successive crossings
    let mut peaks = Vec::new();
    for w in c.windows(2) {
        let m = (0..t.len())
            .filter(|&i| t[i] > w[0] && t[i] < w[1])
            .map(|i| (x[i] - level).abs())
            .fold(0.0f64, f64::max);
        if m > 0.0 {
            peaks.push(m);
        }
    }
    let zeta = (peaks.len() >= 4).then(|| {
        // half-period decrements: ln(A_k / A_{k+1}) = zeta pi / sqrt(1 - zeta^2)
        let k = peaks.len() - 1;
        let d = (peaks[0] / peaks[k]).ln() / k as f64;
        d / (std::f64::consts::PI * std::f64::consts::PI + d * d).sqrt()
    });
    (freq, zeta.filter(|z| z.is_finite()))
}

/// The dome cell as the dynamic test sees it: its pressure model, mesh, watched apex and
/// dome height (mm).
struct PulseSubject {
    model: ShellModel,
    mesh: DesignMesh,
    apex: usize,
    height: f64,
}

/// What the time integration needs before it starts: mass, lowest mode and peak pressure.
struct PulseSetup {
    mass: Mass,
    /// Lowest flat-state frequency (Hz) and its period (s).
    f1: f64,
    period: f64,
    /// Static inversion pressure (kPa) when the peak is derived from it.
    static_p: Option<f64>,
    peak: f64,
}

/// Time-stepping settings of the run: scheme, damping and step control.
struct PulsePlan {
    quasi: bool,
    scheme: Scheme,
    rayleigh: Rayleigh,
    base: DynamicOptions,
}

/// Sums over the phases of a run: step counts, energies and the last state.
struct PhaseTotals {
    steps: usize,
    rejected: usize,
    cuts: usize,
    newton_iterations: usize,
    viscous_dissipated: f64,
    /// Energy balance offsets carried from one phase to the next.
    offset: EnergyRecord,
    max_balance: f64,
    scale: f64,
    u: Vec<f64>,
    v: Vec<f64>,
    time: f64,
    failure: Option<String>,
    /// When the rise's apex first passed `h` (s), and when venting began (s).
    snap_cross: Option<f64>,
    vent_start: Option<f64>,
}

/// The history and the animation frames of a run, recorded by the integrator's observer.
struct Recorder {
    history: Vec<Sample>,
    frames: Vec<(f64, Vec<f64>)>,
    frame_dt: f64,
    last_frame: f64,
}

/// Runs the dynamic test on `cell`.
pub fn run(cell: &DomeCell, opts: &DynamicDomeOptions) -> Result<DynamicDomeResult, StudyError> {
    opts.validate()?;
    let start = Instant::now();
    let mesh = cell.mesh(true)?;
    let model = cell.pneumatic_model(&mesh, None)?;
    if cell.density <= 0.0 {
        return Err(StudyError::invalid(
            "density",
            cell.density,
            "> 0 tonne/mm^3 for dynamics",
        ));
    }
    let apex = mesh.apex_nodes[0];
    let mut subject = PulseSubject {
        model,
        mesh,
        apex,
        height: cell.height,
    };
    let setup = PulseSetup::new(cell, &mut subject, opts)?;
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
    let wall = start.elapsed().as_secs_f64();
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

impl PulseSetup {
    /// The mass matrix, the lowest flat-state mode and the peak pressure (given, or
    /// `pulse_factor` times the static inversion pressure).
    fn new(
        cell: &DomeCell,
        subject: &mut PulseSubject,
        opts: &DynamicDomeOptions,
    ) -> Result<Self, StudyError> {
        let model = &mut subject.model;
        let n = model.num_dofs();
        let mass = match opts.mass {
            MassKind::Lumped => Mass::Lumped(model.lumped_mass()),
            MassKind::Consistent => Mass::Consistent(model.consistent_mass()),
        };
        let modes =
            natural_frequencies(model, &mass, &vec![0.0; n], 0.0, 1, &ModeOptions::default())
                .map_err(|e| StudyError::solve("modes", e.to_string()))?;
        let f1 = modes[0].frequency_hz;
        let static_p = match opts.pulse_pressure_kpa {
            Some(_) => None,
            None => static_inversion_pressure(cell, model, subject.apex, 2000.0)?,
        };
        let peak = match (opts.pulse_pressure_kpa, static_p) {
            (Some(p), _) => p,
            (None, Some(p)) => opts.pulse_factor * p,
            (None, None) => {
                return Err(StudyError::solve(
                    "inversion",
                    "no limit point on the pressure path up to 2000 kPa: give --pulse-pressure",
                ))
            }
        };
        Ok(PulseSetup {
            mass,
            f1,
            period: 1.0 / f1,
            static_p,
            peak,
        })
    }
}

impl PulsePlan {
    /// Quasi-static: generalized-alpha with `rho_inf = 0` and mass-proportional damping
    /// `quasi_static_zeta` times critical at `f1`; pulse: the chosen scheme with Rayleigh
    /// damping `damping_ratio` at `f1` and `10 f1`. Steps scale with the lowest period.
    fn new(opts: &DynamicDomeOptions, setup: &PulseSetup) -> Result<Self, StudyError> {
        let quasi = opts.protocol == Protocol::QuasiStatic;
        let (f1, period) = (setup.f1, setup.period);
        let omega1 = 2.0 * std::f64::consts::PI * f1;
        let (scheme, rayleigh) = if quasi {
            (
                Scheme::GeneralizedAlpha { rho_inf: 0.0 },
                Rayleigh {
                    alpha: 2.0 * opts.quasi_static_zeta * omega1,
                    beta: 0.0,
                },
            )
        } else {
            (
                opts.scheme,
                Rayleigh::from_ratio(opts.damping_ratio, f1, 10.0 * f1)
                    .map_err(|e| StudyError::Invalid(e.to_string()))?,
            )
        };
        let adaptive = opts.adaptive_tolerance_mm.map(|tol| AdaptiveOptions {
            tolerance: tol,
            min_step: 1e-6 * period,
            max_step: if quasi { 2.0 * period } else { 0.5 * period },
            ..AdaptiveOptions::default()
        });
        let base = DynamicOptions {
            scheme,
            rayleigh,
            viscous_tau: opts.viscous_tau_s,
            step: opts.step_fraction * period,
            adaptive,
            min_step: 1e-7 * period,
            max_steps: opts.max_steps,
            ..DynamicOptions::default()
        };
        Ok(PulsePlan {
            quasi,
            scheme,
            rayleigh,
            base,
        })
    }

    /// The pressure histories of the phases with their end times and whether the phase stops
    /// once the snap has settled. Quasi-static: one slow ramp up and down; pulse: the rise and
    /// hold, then the vent and ring-down (its history is set when the rise ends).
    fn phases(&self, opts: &DynamicDomeOptions, setup: &PulseSetup) -> Vec<(History, f64, bool)> {
        if self.quasi {
            let ramp = opts.quasi_static_periods * setup.period;
            vec![(
                History::Table {
                    points: vec![(0.0, 0.0), (ramp, setup.peak), (2.0 * ramp, 0.0)],
                },
                2.0 * ramp + 5.0 * setup.period,
                false,
            )]
        } else {
            vec![
                (
                    History::Ramp {
                        start: 0.0,
                        duration: opts.rise_s,
                        from: 0.0,
                        to: setup.peak,
                    },
                    opts.rise_s + opts.max_hold_s,
                    true,
                ),
                (History::Constant { value: 0.0 }, 0.0, false), // vent: filled in below
            ]
        }
    }

    /// A guess of the run's end time (s), for spacing the animation frames.
    fn end_guess(&self, opts: &DynamicDomeOptions, setup: &PulseSetup) -> f64 {
        if self.quasi {
            let ramp = opts.quasi_static_periods * setup.period;
            2.0 * ramp + 5.0 * setup.period
        } else {
            opts.rise_s + opts.max_hold_s + opts.vent_s + opts.ring_periods * setup.period
        }
    }
}

impl Recorder {
    fn new(opts: &DynamicDomeOptions, setup: &PulseSetup, plan: &PulsePlan) -> Self {
        Recorder {
            history: Vec::new(),
            frames: Vec::new(),
            frame_dt: plan.end_guess(opts, setup) / opts.frames.max(1) as f64,
            last_frame: f64::NEG_INFINITY,
        }
    }

    /// Records a step's sample (energies continued from the earlier phases by `offset`) and,
    /// every `frame_dt`, its state; returns the apex displacement (mm, downward).
    fn record(&mut self, s: &StepRecord<'_>, apex: usize, offset: &EnergyRecord) -> f64 {
        let e = EnergyRecord {
            time: s.time,
            kinetic: s.energy.kinetic,
            strain: s.energy.strain,
            external_work: offset.external_work + s.energy.external_work,
            dissipated: offset.dissipated + s.energy.dissipated,
            balance: offset.balance + s.energy.balance,
        };
        let apex_d = -s.u[3 * apex + 2];
        self.history.push(Sample {
            time_s: s.time,
            pressure_kpa: s.lambda,
            apex_displacement_mm: apex_d,
            apex_velocity_mm_s: -s.v[3 * apex + 2],
            dt_s: s.dt,
            energy: e,
        });
        if s.time - self.last_frame >= self.frame_dt * (1.0 - 1e-9) {
            self.frames.push((s.time, s.u.to_vec()));
            self.last_frame = s.time;
        }
        apex_d
    }
}

impl PhaseTotals {
    fn new(n: usize) -> Self {
        PhaseTotals {
            steps: 0,
            rejected: 0,
            cuts: 0,
            newton_iterations: 0,
            viscous_dissipated: 0.0,
            offset: EnergyRecord::default(),
            max_balance: 0.0,
            scale: 0.0,
            u: vec![0.0; n],
            v: vec![0.0; n],
            time: 0.0,
            failure: None,
            snap_cross: None,
            vent_start: None,
        }
    }

    /// Adds a finished phase: its counts, its energies (the balance offsets of the next phase)
    /// and its last state.
    fn add(&mut self, res: manta_dynamics::DynamicResult) {
        self.steps += res.steps;
        self.rejected += res.rejected;
        self.cuts += res.cuts;
        self.newton_iterations += res.newton_iterations;
        self.viscous_dissipated += res.viscous_dissipated;
        let offset = self.offset;
        self.max_balance = self
            .max_balance
            .max(offset.balance.abs() + res.audit.max_balance);
        self.scale = self
            .scale
            .max(res.audit.scale().max(offset.external_work.abs()));
        self.offset = EnergyRecord {
            external_work: offset.external_work + res.audit.current.external_work,
            dissipated: offset.dissipated + res.audit.current.dissipated,
            balance: offset.balance + res.audit.current.balance,
            ..offset
        };
        self.u = res.u;
        self.v = res.v;
        self.time = res.time;
        if let Some(f) = res.failure {
            self.failure = Some(f.to_string());
        }
    }
}

/// Integrates the phases one after another from rest, each from the last state of the one
/// before; a phase that stops the snap (the rise) ends `settle_periods` periods after the
/// apex first passed `h`. A failed phase ends the run (its last converged state is kept).
fn integrate_phases(
    subject: &mut PulseSubject,
    setup: &PulseSetup,
    plan: &PulsePlan,
    opts: &DynamicDomeOptions,
    recorder: &mut Recorder,
) -> Result<PhaseTotals, StudyError> {
    let (apex, h) = (subject.apex, subject.height);
    let mut totals = PhaseTotals::new(subject.model.num_dofs());
    for (k, (hist, end, stop_after_snap)) in plan.phases(opts, setup).into_iter().enumerate() {
        let (hist, end) = if !plan.quasi && k == 1 {
            totals.vent_start = Some(totals.time);
            (
                History::Ramp {
                    start: totals.time,
                    duration: opts.vent_s,
                    from: setup.peak,
                    to: 0.0,
                },
                totals.time + opts.vent_s + opts.ring_periods * setup.period,
            )
        } else {
            (hist, end)
        };
        let phase_opts = DynamicOptions {
            end_time: end,
            ..plan.base
        };
        let mut crossed_at: Option<f64> = None;
        let settle = opts.settle_periods * setup.period;
        let loading = LoadFactorLoading(hist.clone());
        let offset = totals.offset;
        let res = integrate(
            &mut subject.model,
            &loading,
            &setup.mass,
            &totals.u,
            &totals.v,
            totals.time,
            &phase_opts,
            &mut |s| {
                if s.step == 0 && !recorder.history.is_empty() {
                    return Observation::Continue;
                }
                let apex_d = recorder.record(s, apex, &offset);
                if apex_d > h && crossed_at.is_none() {
                    crossed_at = Some(s.time);
                }
                match crossed_at {
                    Some(tc) if stop_after_snap && s.time >= tc + settle => Observation::Stop,
                    _ => Observation::Continue,
                }
            },
        )
        .map_err(|e| StudyError::solve("dynamics", e.to_string()))?;
        if k == 0 {
            totals.snap_cross = crossed_at;
        }
        totals.add(res);
        if totals.failure.is_some() {
            break;
        }
    }
    Ok(totals)
}

/// The apex displacement (mm, downward) of the static equilibrium at zero pressure that
/// Newton reaches from the end of the run (of the run's last state if Newton fails).
fn settled_apex(subject: &mut PulseSubject, u: &[f64]) -> f64 {
    let mut uf = u.to_vec();
    let mut lam = 0.0;
    let nopts = NewtonOptions {
        max_iter: 50,
        ..NewtonOptions::default()
    };
    let settled = newton_solve(&mut subject.model, &mut uf, &mut lam, None, &nopts).is_ok();
    let apex_z = 3 * subject.apex + 2;
    if settled {
        -uf[apex_z]
    } else {
        -u[apex_z]
    }
}

/// What the history says about the snap and the ring-down.
struct SnapFeatures {
    snap_time: Option<f64>,
    snap_duration: Option<f64>,
    snap_pressure: Option<f64>,
    snap_back: Option<f64>,
    peak_velocity: f64,
    ring_frequency: Option<f64>,
    ring_damping: Option<f64>,
}

impl SnapFeatures {
    /// Snap time (the apex passes `h`), duration (from `h/2` to `3h/2`) and pressure; the
    /// quasi-static snap-back pressure (the second passage of `h`); the ring-down about the
    /// final apex displacement after venting (or over the last 5 periods).
    fn of(
        history: &[Sample],
        subject: &PulseSubject,
        setup: &PulseSetup,
        plan: &PulsePlan,
        totals: &PhaseTotals,
        opts: &DynamicDomeOptions,
        final_apex: f64,
    ) -> Self {
        let h = subject.height;
        let times: Vec<f64> = history.iter().map(|s| s.time_s).collect();
        let apex_d: Vec<f64> = history.iter().map(|s| s.apex_displacement_mm).collect();
        let snap_duration = {
            let a = crossings(&times, &apex_d, 0.5 * h).first().copied();
            let b = crossings(&times, &apex_d, 1.5 * h).first().copied();
            match (a, b) {
                (Some(a), Some(b)) if b > a => Some(b - a),
                _ => None,
            }
        };
        let snap_time = crossings(&times, &apex_d, h)
            .first()
            .copied()
            .or(totals.snap_cross);
        let pressure_at = |tq: f64| {
            history
                .iter()
                .find(|s| s.time_s >= tq)
                .map(|s| s.pressure_kpa)
        };
        let snap_back = if plan.quasi {
            let c = crossings(&times, &apex_d, h);
            c.get(1).copied().and_then(pressure_at)
        } else {
            None
        };
        let ring_from = match totals.vent_start {
            Some(tv) => tv + opts.vent_s,
            None => times.last().copied().unwrap_or(0.0) - 5.0 * setup.period,
        };
        let (tr, xr): (Vec<f64>, Vec<f64>) = history
            .iter()
            .filter(|s| s.time_s >= ring_from)
            .map(|s| (s.time_s, s.apex_displacement_mm))
            .unzip();
        let (ring_frequency, ring_damping) = if plan.quasi {
            (None, None)
        } else {
            ringing(&tr, &xr, final_apex)
        };
        SnapFeatures {
            snap_time,
            snap_duration,
            snap_pressure: snap_time.and_then(pressure_at),
            snap_back,
            peak_velocity: history
                .iter()
                .map(|s| s.apex_velocity_mm_s.abs())
                .fold(0.0, f64::max),
            ring_frequency,
            ring_damping,
        }
    }
}
