//! Bursting about a set point: some inlets get a pressure pulse (rise, hold, vent) from a
//! stable state at rest, the motion is integrated with inertia in the sheet's medium and the
//! state the sheet settles in is found ([`run_schedule`]). Any sheet design: the combined
//! actuator pulses its metastable row, the fin its metastable rows.
//!
//! The pulse's peak is usually referred to the *inversion pressure* of the pulsed domes about
//! the set point: the pressure maximum before the first event of the quasi-static inflation of
//! their inlets ([`first_inversion_events`]) at which one of them inverts. Not the first critical
//! point of the inlets' pressure path: about a curved set point that can be a locked dome
//! snapping back instead, and a pulse scaled by it inverts none of the pulsed domes.

use super::inflation::{first_inversion_events, InflationOptions};
use super::medium::Surroundings;
use super::schedule::{
    lowest_frequency, run_schedule, InletSchedule, ScheduleOptions, ScheduleRun, Watch,
};
use crate::sheet::Sheet;
use crate::StudyError;

/// The inversion pressure (kPa) of `targets` (domes on `inlets`) about the vented state `u`:
/// `None` if none of them inverts up to the inflation's highest pressure. The notes say which
/// domes of the set point the inlets' pressure snaps back before.
pub fn inversion_pressure(
    sheet: &mut Sheet,
    inlets: &[usize],
    u: &[f64],
    targets: &[usize],
    opts: &InflationOptions,
) -> Result<(Option<f64>, Vec<String>), StudyError> {
    let events = first_inversion_events(sheet, inlets, u, targets, opts)?;
    sheet.pressurise(&[])?;
    let mut notes = Vec::new();
    for e in &events {
        if e.inverted.iter().any(|d| targets.contains(d)) {
            return Ok((Some(e.pressure_kpa), notes));
        }
        if !e.reverted.is_empty() {
            notes.push(format!(
                "the pulsed inlets' pressure snaps dome(s) {:?} of the set point back at \
                 {:.2} kPa, before any pulsed dome inverts",
                e.reverted.iter().map(|d| d + 1).collect::<Vec<_>>(),
                e.pressure_kpa
            ));
        }
    }
    Ok((None, notes))
}

/// How a burst is pulsed and integrated, for any design: the pulse's peak (given, or a factor
/// on the pulsed domes' inversion pressure), its phases in periods of a time unit, the free
/// motion after it, the integration and when the rest state counts as the set point.
#[derive(Clone, Debug, PartialEq)]
pub struct BurstOptions {
    /// Peak pulse pressure (kPa); `None`: `pulse_factor` x the inversion pressure.
    pub pulse_pressure_kpa: Option<f64>,
    pub pulse_factor: f64,
    pub rise_periods: f64,
    pub hold_periods: f64,
    pub vent_periods: f64,
    /// Free motion after the vent, before the rest state is found by minimisation.
    pub ring_periods: f64,
    pub schedule: ScheduleOptions,
    /// Tip displacement within which the rest state counts as the set point (mm), besides
    /// every dome in its set-point state.
    pub return_tolerance_mm: f64,
}

impl Default for BurstOptions {
    fn default() -> Self {
        BurstOptions {
            pulse_pressure_kpa: None,
            pulse_factor: 1.5,
            rise_periods: 0.1,
            hold_periods: 0.5,
            vent_periods: 0.1,
            ring_periods: 1.5,
            // generalized-alpha damps the kHz ringing of snapped domes that the energy-consistent
            // scheme carries on, and takes 1.75x fewer steps for the same burst (2 x 1 strip,
            // mesh 2.4: 512 against 894 steps, amplitude within 0.05 %)
            schedule: ScheduleOptions {
                scheme: manta_dynamics::Scheme::GeneralizedAlpha { rho_inf: 0.8 },
                ..ScheduleOptions::default()
            },
            return_tolerance_mm: 0.1,
        }
    }
}

impl BurstOptions {
    pub fn validate(&self) -> Result<(), StudyError> {
        if let Some(p) = self.pulse_pressure_kpa {
            crate::checks::positive("pulse pressure", p, "kPa")?;
        }
        for (field, v) in [
            ("pulse factor", self.pulse_factor),
            ("rise periods", self.rise_periods),
            ("hold periods", self.hold_periods),
            ("vent periods", self.vent_periods),
            ("ring periods", self.ring_periods),
            ("return tolerance", self.return_tolerance_mm),
        ] {
            crate::checks::positive(field, v, "")?;
        }
        self.schedule.validate()
    }

    /// The pulse's peak (kPa): the given pressure, or `pulse_factor` x the inversion pressure
    /// `inversion` (an error when none of the pulsed domes inverts).
    pub fn peak_kpa(&self, inversion: Option<f64>) -> Result<f64, StudyError> {
        match (self.pulse_pressure_kpa, inversion) {
            (Some(p), _) => Ok(p),
            (None, Some(p)) => Ok(self.pulse_factor * p),
            (None, None) => Err(StudyError::solve(
                "burst",
                "no pulsed dome inverts under inflation up to the highest pressure: give the \
                 pulse pressure",
            )),
        }
    }

    /// The pulse to `peak` kPa with these phases, counted in periods of `time_unit_hz`
    /// (`None`: the lowest mode in the medium).
    pub fn pulse(&self, peak_kpa: f64, time_unit_hz: Option<f64>) -> Pulse {
        Pulse {
            peak_kpa,
            time_unit_hz,
            rise_periods: self.rise_periods,
            hold_periods: self.hold_periods,
            vent_periods: self.vent_periods,
            ring_periods: self.ring_periods,
        }
    }
}

/// A pulse: its peak (kPa) and its phases in periods `T = 1/f` of a time unit `f`: the
/// sheet's lowest mode about the set point in its medium, or a frequency given (e.g. that in
/// air, so that a burst in water gets the same valve timing). The free motion after the vent
/// always counts in periods of the lowest mode in the medium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pulse {
    pub peak_kpa: f64,
    /// `f` of the pulse's phases (Hz); `None`: the lowest mode in the medium.
    pub time_unit_hz: Option<f64>,
    pub rise_periods: f64,
    pub hold_periods: f64,
    pub vent_periods: f64,
    /// Free motion after the vent.
    pub ring_periods: f64,
}

/// What a burst gives.
#[derive(Debug)]
pub struct Burst {
    pub first_frequency_hz: f64,
    /// How long the pressure rises, holds and vents (s).
    pub durations_s: [f64; 3],
    /// The end of the run (s).
    pub end_s: f64,
    pub run: ScheduleRun,
}

/// Pulses `inlets` (all with the same history) from the set point `start` and integrates to
/// the end of the ring-down; `told(t, end)` hears the time reached.
pub fn pulse_burst(
    sheet: &mut Sheet,
    start: &[f64],
    inlets: &[usize],
    pulse: &Pulse,
    (opts, surroundings): (&ScheduleOptions, &Surroundings),
    probes: &dyn Fn(&[f64]) -> Vec<f64>,
    told: &dyn Fn(f64, f64),
) -> Result<Burst, StudyError> {
    let f1 = lowest_frequency(sheet, start, surroundings)?;
    let t1 = 1.0 / f1;
    let unit = match pulse.time_unit_hz {
        Some(f) => {
            crate::checks::positive("pulse time unit", f, "Hz")?;
            1.0 / f
        }
        None => t1,
    };
    let (rise, hold, vent) = (
        pulse.rise_periods * unit,
        pulse.hold_periods * unit,
        pulse.vent_periods * unit,
    );
    let end = rise + hold + vent + pulse.ring_periods * t1;
    let schedules: Vec<InletSchedule> = inlets
        .iter()
        .map(|&inlet| InletSchedule::pulse(inlet, 0.0, pulse.peak_kpa, rise, hold, vent))
        .collect();
    let progress = |t: f64| told(t, end);
    let watch = Watch {
        probes,
        progress: &progress,
    };
    let run = run_schedule(
        sheet,
        start,
        (f1, end),
        &schedules,
        (opts, surroundings),
        &watch,
    )?;
    Ok(Burst {
        first_frequency_hz: f1,
        durations_s: [rise, hold, vent],
        end_s: end,
        run,
    })
}

/// Peak-to-peak range of a signal (0 for none).
pub fn peak_to_peak(values: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
        (a.min(t), b.max(t))
    });
    if hi >= lo {
        hi - lo
    } else {
        0.0
    }
}

/// The ringing frequency (Hz) of a signal sampled at `times` after `from` (s): the peak of
/// its amplitude spectrum there (resampled uniformly at 1024 points, mean removed, Hann
/// window; the spectrum evaluated on a grid of `1/(16 T)` over the window length `T` from
/// `1/T` up, the peak refined by a parabola through its neighbours). A spectrum, not counted
/// crossings: a burst's ringing carries higher modes whose wiggles cross the mean many times
/// per period of the lowest. `None` with under one period's worth of samples (fewer than 8,
/// or a flat signal).
pub fn ringing_frequency(times: &[f64], values: &[f64], from: f64) -> Option<f64> {
    let tail: Vec<(f64, f64)> = times
        .iter()
        .zip(values)
        .filter(|(&t, _)| t >= from)
        .map(|(&t, &v)| (t, v))
        .collect();
    if tail.len() < 8 {
        return None;
    }
    let (t0, t1) = (tail[0].0, tail[tail.len() - 1].0);
    let length = t1 - t0;
    if length <= 0.0 {
        return None;
    }
    let n = 1024;
    let uniform = resample(&tail, t0, length, n);
    let mean = uniform.iter().sum::<f64>() / n as f64;
    let windowed: Vec<f64> = uniform
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let hann = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
            (v - mean) * hann
        })
        .collect();
    let dt = length / (n - 1) as f64;
    let df = 1.0 / (16.0 * length);
    let (lo, hi) = (1.0 / length, 0.5 / dt);
    let grid: Vec<f64> = (0..)
        .map(|k| lo + k as f64 * df)
        .take_while(|&f| f <= hi)
        .collect();
    let power: Vec<f64> = grid.iter().map(|&f| power_at(&windowed, dt, f)).collect();
    let (k, &peak) = power.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    if peak <= 0.0 {
        return None;
    }
    if k == 0 || k + 1 == power.len() {
        return Some(grid[k]);
    }
    let (a, b, c) = (power[k - 1], peak, power[k + 1]);
    let den = a - 2.0 * b + c;
    let shift = if den == 0.0 { 0.0 } else { 0.5 * (a - c) / den };
    Some(grid[k] + shift * df)
}

/// `n` values of the piecewise-linear signal `samples` at `t0 + k length / (n - 1)`.
fn resample(samples: &[(f64, f64)], t0: f64, length: f64, n: usize) -> Vec<f64> {
    let mut j = 0;
    (0..n)
        .map(|k| {
            let t = t0 + length * k as f64 / (n - 1) as f64;
            while j + 2 < samples.len() && samples[j + 1].0 < t {
                j += 1;
            }
            let ((ta, va), (tb, vb)) = (samples[j], samples[j + 1]);
            if tb > ta {
                va + (vb - va) * ((t - ta) / (tb - ta)).clamp(0.0, 1.0)
            } else {
                vb
            }
        })
        .collect()
}

/// `|Σ x_k e^{-2πi f k dt}|²`.
fn power_at(x: &[f64], dt: f64, f: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f * dt;
    let (re, im) = x.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, v)| {
        let a = w * k as f64;
        (re + v * a.cos(), im - v * a.sin())
    });
    re * re + im * im
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ringing_frequency_of_a_sine_with_a_strong_overtone() {
        let f = 7.0;
        // uneven steps, as an adaptive integrator gives
        let times: Vec<f64> = (0..3000)
            .map(|k| {
                let k = k as f64;
                k * 1e-3 + 2e-4 * (0.37 * k).sin()
            })
            .collect();
        let values: Vec<f64> = times
            .iter()
            .map(|t| {
                let w = 2.0 * std::f64::consts::PI * f * t;
                3.0 + w.sin() + 0.6 * (3.7 * w).sin()
            })
            .collect();
        // three and a half periods after t = 2.5 s
        let got = ringing_frequency(&times, &values, 2.5).unwrap();
        assert!((got - f).abs() < 0.03 * f, "{got}");
        assert_eq!(ringing_frequency(&times[..5], &values[..5], 0.0), None);
        let flat = vec![1.0; times.len()];
        assert_eq!(ringing_frequency(&times, &flat, 0.0), None);
        assert_eq!(peak_to_peak([1.0, -2.0, 0.5].into_iter()), 3.0);
        assert_eq!(peak_to_peak(std::iter::empty()), 0.0);
    }
}
