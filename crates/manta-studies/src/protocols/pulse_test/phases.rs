//! The phases of a pulse test: its setup (mass, lowest mode, peak), its plan (scheme,
//! damping, pressure histories), their time integration one after another, and the settled
//! end state.

use manta_dynamics::{
    integrate, natural_frequencies, AdaptiveOptions, DynamicOptions, EnergyRecord, History,
    LoadFactorLoading, Mass, ModeOptions, Observation, Rayleigh, Scheme, StepRecord,
};
use manta_solvers::{newton_solve, NewtonOptions, Problem};

use super::{
    static_inversion_pressure, DynamicDomeOptions, MassKind, Protocol, PulseSubject, Sample,
};
use crate::StudyError;

/// What the time integration needs before it starts: mass, lowest mode and peak pressure.
pub(super) struct PulseSetup {
    pub(super) mass: Mass,
    /// Lowest flat-state frequency (Hz) and its period (s).
    pub(super) f1: f64,
    pub(super) period: f64,
    /// Static inversion pressure (kPa) when the peak is derived from it.
    pub(super) static_p: Option<f64>,
    pub(super) peak: f64,
}

/// Time-stepping settings of the run: scheme, damping and step control.
pub(super) struct PulsePlan {
    pub(super) quasi: bool,
    pub(super) scheme: Scheme,
    pub(super) rayleigh: Rayleigh,
    pub(super) base: DynamicOptions,
}

/// Sums over the phases of a run: step counts, energies and the last state.
pub(super) struct PhaseTotals {
    pub(super) steps: usize,
    pub(super) rejected: usize,
    pub(super) cuts: usize,
    pub(super) newton_iterations: usize,
    pub(super) viscous_dissipated: f64,
    /// Energy balance offsets carried from one phase to the next.
    pub(super) offset: EnergyRecord,
    pub(super) max_balance: f64,
    pub(super) scale: f64,
    pub(super) u: Vec<f64>,
    v: Vec<f64>,
    pub(super) time: f64,
    pub(super) failure: Option<String>,
    /// When the rise's apex first passed `h` (s), and when venting began (s).
    pub(super) snap_cross: Option<f64>,
    pub(super) vent_start: Option<f64>,
}

/// The history and the animation frames of a run, recorded by the integrator's observer.
pub(super) struct Recorder {
    pub(super) history: Vec<Sample>,
    pub(super) frames: Vec<(f64, Vec<f64>)>,
    frame_dt: f64,
    last_frame: f64,
}

impl PulseSetup {
    /// The mass matrix, the lowest flat-state mode and the peak pressure (given, or
    /// `pulse_factor` times the static inversion pressure).
    pub(super) fn new(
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
            None => static_inversion_pressure(subject.height, model, subject.apex, 2000.0)?,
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
    pub(super) fn new(opts: &DynamicDomeOptions, setup: &PulseSetup) -> Result<Self, StudyError> {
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
            // the one slow phase's end
            self.phases(opts, setup)[0].1
        } else {
            opts.rise_s + opts.max_hold_s + opts.vent_s + opts.ring_periods * setup.period
        }
    }
}

impl Recorder {
    pub(super) fn new(opts: &DynamicDomeOptions, setup: &PulseSetup, plan: &PulsePlan) -> Self {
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
pub(super) fn integrate_phases(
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
pub(super) fn settled_apex(subject: &mut PulseSubject, u: &[f64]) -> f64 {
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
