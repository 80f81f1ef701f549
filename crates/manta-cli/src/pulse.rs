//! The burst flags shared by `manta actuator` and `manta fin burst` (→ [`BurstOptions`]).

use manta_studies::protocols::BurstOptions;

use crate::dome::set;
use crate::dome_dynamic::{scheme_of, SchemeArg};

/// How the metastable domes are pulsed and the motion integrated.
#[derive(clap::Args, Clone, Debug)]
pub struct PulseArgs {
    /// Peak pulse pressure (kPa) [default: pulse factor x the metastable domes' inversion
    /// pressure about the set point].
    #[arg(long, allow_hyphen_values = true)]
    pulse_pressure: Option<f64>,
    /// Peak pulse pressure over the metastable domes' inversion pressure (where the first of
    /// them snaps through under quasi-static inflation about the set point).
    #[arg(long, allow_hyphen_values = true)]
    pulse_factor: Option<f64>,
    /// Damping ratio at the design's lowest frequency f1 and at 10 f1.
    #[arg(long, allow_hyphen_values = true)]
    damping_ratio: Option<f64>,
    /// Time integrator [default: generalized-alpha, rho_inf 0.8].
    #[arg(long, value_enum)]
    scheme: Option<SchemeArg>,
    /// Spectral radius at infinite frequency of generalized-alpha (0: strongest damping of high
    /// frequencies, 1: none).
    #[arg(long, allow_hyphen_values = true)]
    rho_inf: Option<f64>,
    /// Allowed local displacement error of a time step (mm).
    #[arg(long, allow_hyphen_values = true)]
    adaptive_tolerance: Option<f64>,
    /// Pulse rise, in periods 1/f1 of the design about the set point.
    #[arg(long, allow_hyphen_values = true)]
    rise_periods: Option<f64>,
    /// Pulse hold, in periods 1/f1.
    #[arg(long, allow_hyphen_values = true)]
    hold_periods: Option<f64>,
    /// Pulse vent, in periods 1/f1.
    #[arg(long, allow_hyphen_values = true)]
    vent_periods: Option<f64>,
    /// Free motion after the vent, in periods 1/f1.
    #[arg(long, allow_hyphen_values = true)]
    ring_periods: Option<f64>,
}

impl PulseArgs {
    /// The given flags over `o`.
    pub fn apply(&self, o: &mut BurstOptions) {
        o.pulse_pressure_kpa = self.pulse_pressure.or(o.pulse_pressure_kpa);
        set(&mut o.pulse_factor, self.pulse_factor);
        set(&mut o.schedule.damping_ratio, self.damping_ratio);
        set(
            &mut o.schedule.adaptive_tolerance_mm,
            self.adaptive_tolerance,
        );
        o.schedule.scheme = scheme_of(self.scheme, self.rho_inf, o.schedule.scheme);
        set(&mut o.rise_periods, self.rise_periods);
        set(&mut o.hold_periods, self.hold_periods);
        set(&mut o.vent_periods, self.vent_periods);
        set(&mut o.ring_periods, self.ring_periods);
    }
}
