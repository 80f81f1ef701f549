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
    LoadFactorLoading, Mass, ModeOptions, Observation, Rayleigh, Scheme,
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

/// Runs the dynamic test on `cell`.
pub fn run(cell: &DomeCell, opts: &DynamicDomeOptions) -> Result<DynamicDomeResult, StudyError> {
    opts.validate()?;
    let start = Instant::now();
    let mesh = cell.mesh(true)?;
    let mut model = cell.pneumatic_model(&mesh, None)?;
    if cell.density <= 0.0 {
        return Err(StudyError::invalid(
            "density",
            cell.density,
            "> 0 tonne/mm^3 for dynamics",
        ));
    }
    let n = model.num_dofs();
    let apex = mesh.apex_nodes[0];
    let h = cell.height;
    let mass = match opts.mass {
        MassKind::Lumped => Mass::Lumped(model.lumped_mass()),
        MassKind::Consistent => Mass::Consistent(model.consistent_mass()),
    };
    let modes = natural_frequencies(
        &mut model,
        &mass,
        &vec![0.0; n],
        0.0,
        1,
        &ModeOptions::default(),
    )
    .map_err(|e| StudyError::solve("modes", e.to_string()))?;
    let f1 = modes[0].frequency_hz;
    let period = 1.0 / f1;

    let static_p = match opts.pulse_pressure_kpa {
        Some(_) => None,
        None => static_inversion_pressure(cell, &mut model, apex, 2000.0)?,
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

    let quasi = opts.protocol == Protocol::QuasiStatic;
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

    let mut history: Vec<Sample> = Vec::new();
    let mut frames: Vec<(f64, Vec<f64>)> = Vec::new();
    let frame_dt = std::cell::Cell::new(0.0f64);
    let mut totals = (0usize, 0usize, 0usize, 0usize);
    let mut viscous_dissipated = 0.0;
    let mut failure = None;
    // balance offsets carried from one phase to the next
    let mut offset = EnergyRecord::default();
    let mut max_balance = 0.0f64;
    let mut scale = 0.0f64;
    let mut u = vec![0.0; n];
    let mut v = vec![0.0; n];
    let mut t0 = 0.0;
    let mut snap_cross: Option<f64> = None;

    // phases: (history, end time, stop rule)
    let phases: Vec<(History, f64, bool)> = if quasi {
        let ramp = opts.quasi_static_periods * period;
        vec![(
            History::Table {
                points: vec![(0.0, 0.0), (ramp, peak), (2.0 * ramp, 0.0)],
            },
            2.0 * ramp + 5.0 * period,
            false,
        )]
    } else {
        vec![
            (
                History::Ramp {
                    start: 0.0,
                    duration: opts.rise_s,
                    from: 0.0,
                    to: peak,
                },
                opts.rise_s + opts.max_hold_s,
                true,
            ),
            (History::Constant { value: 0.0 }, 0.0, false), // vent: filled in below
        ]
    };
    let total_end_guess = if quasi {
        phases[0].1
    } else {
        opts.rise_s + opts.max_hold_s + opts.vent_s + opts.ring_periods * period
    };
    frame_dt.set(total_end_guess / opts.frames.max(1) as f64);
    let mut last_frame = f64::NEG_INFINITY;
    let mut vent_start = None;

    for (k, (hist, end, stop_after_snap)) in phases.into_iter().enumerate() {
        let (hist, end) = if !quasi && k == 1 {
            vent_start = Some(t0);
            (
                History::Ramp {
                    start: t0,
                    duration: opts.vent_s,
                    from: peak,
                    to: 0.0,
                },
                t0 + opts.vent_s + opts.ring_periods * period,
            )
        } else {
            (hist, end)
        };
        let phase_opts = DynamicOptions {
            end_time: end,
            ..base
        };
        let mut crossed_at: Option<f64> = None;
        let settle = opts.settle_periods * period;
        let loading = LoadFactorLoading(hist.clone());
        let res = integrate(
            &mut model,
            &loading,
            &mass,
            &u,
            &v,
            t0,
            &phase_opts,
            &mut |s| {
                if s.step == 0 && !history.is_empty() {
                    return Observation::Continue;
                }
                let e = EnergyRecord {
                    time: s.time,
                    kinetic: s.energy.kinetic,
                    strain: s.energy.strain,
                    external_work: offset.external_work + s.energy.external_work,
                    dissipated: offset.dissipated + s.energy.dissipated,
                    balance: offset.balance + s.energy.balance,
                };
                let apex_d = -s.u[3 * apex + 2];
                history.push(Sample {
                    time_s: s.time,
                    pressure_kpa: s.lambda,
                    apex_displacement_mm: apex_d,
                    apex_velocity_mm_s: -s.v[3 * apex + 2],
                    dt_s: s.dt,
                    energy: e,
                });
                if s.time - last_frame >= frame_dt.get() * (1.0 - 1e-9) {
                    frames.push((s.time, s.u.to_vec()));
                    last_frame = s.time;
                }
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
            snap_cross = crossed_at;
        }
        totals.0 += res.steps;
        totals.1 += res.rejected;
        totals.2 += res.cuts;
        totals.3 += res.newton_iterations;
        viscous_dissipated += res.viscous_dissipated;
        max_balance = max_balance.max(offset.balance.abs() + res.audit.max_balance);
        scale = scale.max(res.audit.scale().max(offset.external_work.abs()));
        offset = EnergyRecord {
            external_work: offset.external_work + res.audit.current.external_work,
            dissipated: offset.dissipated + res.audit.current.dissipated,
            balance: offset.balance + res.audit.current.balance,
            ..offset
        };
        u = res.u;
        v = res.v;
        t0 = res.time;
        if let Some(f) = res.failure {
            failure = Some(f.to_string());
            break;
        }
    }
    if frames.last().map(|f| f.0) != Some(t0) {
        frames.push((t0, u.clone()));
    }

    // final state: static equilibrium at zero pressure from the end of the run
    let mut uf = u.clone();
    let mut lam = 0.0;
    let nopts = NewtonOptions {
        max_iter: 50,
        ..NewtonOptions::default()
    };
    let settled = newton_solve(&mut model, &mut uf, &mut lam, None, &nopts).is_ok();
    let final_apex = if settled {
        -uf[3 * apex + 2]
    } else {
        -u[3 * apex + 2]
    };
    let final_state = if final_apex > h { "inverted" } else { "ground" }.to_string();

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
        .or(snap_cross);
    let pressure_at = |tq: f64| {
        history
            .iter()
            .find(|s| s.time_s >= tq)
            .map(|s| s.pressure_kpa)
    };
    let snap_pressure = snap_time.and_then(pressure_at);
    let snap_back = if quasi {
        let c = crossings(&times, &apex_d, h);
        c.get(1).copied().and_then(pressure_at)
    } else {
        None
    };
    // ring-down after venting
    let ring_from = match vent_start {
        Some(tv) => tv + opts.vent_s,
        None => times.last().copied().unwrap_or(0.0) - 5.0 * period,
    };
    let (tr, xr): (Vec<f64>, Vec<f64>) = history
        .iter()
        .filter(|s| s.time_s >= ring_from)
        .map(|s| (s.time_s, s.apex_displacement_mm))
        .unzip();
    let (ring_f, ring_z) = if quasi {
        (None, None)
    } else {
        ringing(&tr, &xr, final_apex)
    };
    let peak_v = history
        .iter()
        .map(|s| s.apex_velocity_mm_s.abs())
        .fold(0.0, f64::max);
    let wall = start.elapsed().as_secs_f64();
    Ok(DynamicDomeResult {
        protocol: opts.protocol,
        final_state,
        final_apex_displacement_mm: final_apex,
        static_inversion_pressure_kpa: static_p,
        peak_pressure_kpa: peak,
        snap_time_s: snap_time,
        snap_duration_s: snap_duration,
        snap_pressure_kpa: snap_pressure,
        snap_back_pressure_kpa: snap_back,
        peak_apex_velocity_mm_s: peak_v,
        ringing_frequency_hz: ring_f,
        ringing_damping_ratio: ring_z,
        first_frequency_hz: f1,
        rayleigh,
        viscous_tau_s: opts.viscous_tau_s,
        viscous_dissipated_mj: viscous_dissipated,
        scheme: scheme.name(),
        energy_balance_error: max_balance / scale.max(f64::MIN_POSITIVE),
        external_work_mj: offset.external_work,
        dissipated_mj: offset.dissipated,
        steps: totals.0,
        rejected_steps: totals.1,
        step_cuts: totals.2,
        newton_iterations: totals.3,
        dofs: n,
        wall_s: wall,
        steps_per_second: totals.0 as f64 / wall.max(1e-9),
        failure,
        history,
        frames,
        mesh,
    })
}
