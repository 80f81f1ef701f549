//! What a pulse test's history says: the snap (time, duration, pressure), the quasi-static
//! snap-back and the ring-down (frequency, damping).

use super::phases::{PhaseTotals, PulsePlan, PulseSetup};
use super::{DynamicDomeOptions, PulseSubject, Sample};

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

/// What the history says about the snap and the ring-down.
pub(super) struct SnapFeatures {
    pub(super) snap_time: Option<f64>,
    pub(super) snap_duration: Option<f64>,
    pub(super) snap_pressure: Option<f64>,
    pub(super) snap_back: Option<f64>,
    pub(super) peak_velocity: f64,
    pub(super) ring_frequency: Option<f64>,
    pub(super) ring_damping: Option<f64>,
}

impl SnapFeatures {
    /// Snap time (the apex passes `h`), duration (from `h/2` to `3h/2`) and pressure; the
    /// quasi-static snap-back pressure (the second passage of `h`); the ring-down about the
    /// final apex displacement after venting (or over the last 5 periods).
    pub(super) fn of(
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
