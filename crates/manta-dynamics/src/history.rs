//! Scalar time histories `f(t)` for loads: piecewise-linear tables, ramps, steps, square waves
//! with rise time and duty cycle, and trapezoidal pulses. Every history knows its corner times
//! ([`History::breakpoints`]) so the integrator can land on them instead of stepping over a
//! sudden change.

use serde::{Deserialize, Serialize};

use crate::error::{check_non_negative, check_positive, DynamicsError};

/// A scalar function of time (s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum History {
    /// `f(t) = value`.
    Constant { value: f64 },
    /// Linear interpolation in a table of `(t, f)` with strictly increasing `t`; constant
    /// before the first and after the last point.
    Table { points: Vec<(f64, f64)> },
    /// `from` until `start`, linear to `to` over `duration`, then `to`.
    Ramp {
        start: f64,
        duration: f64,
        from: f64,
        to: f64,
    },
    /// `0` before `at`, `value` from `at` on (a jump: the integrator lands on `at`).
    Step { at: f64, value: f64 },
    /// Square wave between `low` and `high` with `frequency` (Hz), fraction `duty` of each
    /// period at `high` (measured at mid-rise/mid-fall), linear edges of duration `rise`,
    /// starting at `start` with a rising edge.
    Square {
        low: f64,
        high: f64,
        frequency: f64,
        duty: f64,
        rise: f64,
        start: f64,
    },
    /// Trapezoidal pulse: 0 until `start`, linear rise to `peak` over `rise`, held for `hold`,
    /// linear fall to 0 over `fall`, then 0.
    Pulse {
        start: f64,
        rise: f64,
        hold: f64,
        fall: f64,
        peak: f64,
    },
}

fn lerp(t: f64, t0: f64, t1: f64, f0: f64, f1: f64) -> f64 {
    if t1 <= t0 {
        return f1;
    }
    f0 + (f1 - f0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
}

impl History {
    /// Checks the parameters; errors name the field and the allowed range.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let finite = |field: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(DynamicsError::invalid(field, v, "a finite number"))
            }
        };
        match self {
            History::Constant { value } => finite("value", *value),
            History::Table { points } => {
                if points.is_empty() {
                    return Err(DynamicsError::invalid(
                        "points",
                        "[]",
                        "at least one (t, f) pair",
                    ));
                }
                for (i, w) in points.iter().enumerate() {
                    finite("points.t", w.0)?;
                    finite("points.f", w.1)?;
                    if i > 0 && w.0 <= points[i - 1].0 {
                        return Err(DynamicsError::invalid(
                            "points.t",
                            w.0,
                            &format!("strictly increasing times (previous {})", points[i - 1].0),
                        ));
                    }
                }
                Ok(())
            }
            History::Ramp {
                start,
                duration,
                from,
                to,
            } => {
                finite("start", *start)?;
                check_non_negative("duration", *duration, "s")?;
                finite("from", *from)?;
                finite("to", *to)
            }
            History::Step { at, value } => {
                finite("at", *at)?;
                finite("value", *value)
            }
            History::Square {
                low,
                high,
                frequency,
                duty,
                rise,
                start,
            } => {
                finite("low", *low)?;
                finite("high", *high)?;
                check_positive("frequency", *frequency, "Hz")?;
                finite("start", *start)?;
                check_non_negative("rise", *rise, "s")?;
                if !(duty.is_finite() && *duty > 0.0 && *duty < 1.0) {
                    return Err(DynamicsError::invalid("duty", duty, "0 < duty < 1"));
                }
                let period = 1.0 / frequency;
                let longest = 2.0 * rise;
                if longest > duty.min(1.0 - duty) * period * 2.0 {
                    return Err(DynamicsError::invalid(
                        "rise",
                        rise,
                        &format!(
                            "at most min(duty, 1 - duty) / frequency = {:.3e} s",
                            duty.min(1.0 - duty) * period
                        ),
                    ));
                }
                Ok(())
            }
            History::Pulse {
                start,
                rise,
                hold,
                fall,
                peak,
            } => {
                finite("start", *start)?;
                check_non_negative("rise", *rise, "s")?;
                check_non_negative("hold", *hold, "s")?;
                check_non_negative("fall", *fall, "s")?;
                finite("peak", *peak)
            }
        }
    }

    /// `f(t)`.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            History::Constant { value } => *value,
            History::Table { points } => {
                let k = points.partition_point(|p| p.0 <= t);
                if k == 0 {
                    points[0].1
                } else if k == points.len() {
                    points[k - 1].1
                } else {
                    let (a, b) = (points[k - 1], points[k]);
                    lerp(t, a.0, b.0, a.1, b.1)
                }
            }
            History::Ramp {
                start,
                duration,
                from,
                to,
            } => {
                if t <= *start {
                    *from
                } else {
                    lerp(t, *start, start + duration, *from, *to)
                }
            }
            History::Step { at, value } => {
                if t >= *at {
                    *value
                } else {
                    0.0
                }
            }
            History::Square {
                low,
                high,
                frequency,
                duty,
                rise,
                start,
            } => {
                if t < *start {
                    return *low;
                }
                let period = 1.0 / frequency;
                let s = (t - start).rem_euclid(period);
                // edges centred so that the time at high (mid-rise to mid-fall) is duty * period
                let up_end = *rise;
                let down_start = duty * period;
                if s < up_end {
                    lerp(s, 0.0, *rise, *low, *high)
                } else if s < down_start {
                    *high
                } else if s < down_start + rise {
                    lerp(s, down_start, down_start + rise, *high, *low)
                } else {
                    *low
                }
            }
            History::Pulse {
                start,
                rise,
                hold,
                fall,
                peak,
            } => {
                let (t1, t2, t3) = (
                    start + rise,
                    start + rise + hold,
                    start + rise + hold + fall,
                );
                if t <= *start {
                    0.0
                } else if t < t1 {
                    lerp(t, *start, t1, 0.0, *peak)
                } else if t <= t2 {
                    *peak
                } else if t < t3 {
                    lerp(t, t2, t3, *peak, 0.0)
                } else {
                    0.0
                }
            }
        }
    }

    /// Corner times in `(t0, t1]` (where the history has a kink or jump), ascending.
    pub fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut out: Vec<f64> = match self {
            History::Constant { .. } => vec![],
            History::Table { points } => points.iter().map(|p| p.0).collect(),
            History::Ramp {
                start, duration, ..
            } => vec![*start, start + duration],
            History::Step { at, .. } => vec![*at],
            History::Square {
                frequency,
                duty,
                rise,
                start,
                ..
            } => {
                let period = 1.0 / frequency;
                let first = ((t0 - start) / period).floor().max(0.0) as u64;
                let last = ((t1 - start) / period).ceil().max(0.0) as u64;
                let mut v = Vec::new();
                for k in first..=last.min(first + 100_000) {
                    let base = start + k as f64 * period;
                    v.extend([
                        base,
                        base + rise,
                        base + duty * period,
                        base + duty * period + rise,
                    ]);
                }
                v
            }
            History::Pulse {
                start,
                rise,
                hold,
                fall,
                ..
            } => vec![
                *start,
                start + rise,
                start + rise + hold,
                start + rise + hold + fall,
            ],
        };
        out.retain(|&t| t > t0 && t <= t1);
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_and_table_values() {
        let p = History::Pulse {
            start: 1.0,
            rise: 1.0,
            hold: 2.0,
            fall: 1.0,
            peak: 4.0,
        };
        assert_eq!(p.value(0.5), 0.0);
        assert_eq!(p.value(1.5), 2.0);
        assert_eq!(p.value(3.0), 4.0);
        assert_eq!(p.value(4.25), 3.0);
        assert_eq!(p.value(9.0), 0.0);
        assert_eq!(p.breakpoints(0.0, 10.0), vec![1.0, 2.0, 4.0, 5.0]);
        let t = History::Table {
            points: vec![(0.0, 0.0), (1.0, 2.0), (3.0, -2.0)],
        };
        assert_eq!(t.value(-1.0), 0.0);
        assert_eq!(t.value(0.5), 1.0);
        assert_eq!(t.value(2.0), 0.0);
        assert_eq!(t.value(5.0), -2.0);
        assert!(History::Table {
            points: vec![(1.0, 0.0), (1.0, 1.0)]
        }
        .validate()
        .is_err());
    }

    #[test]
    fn square_wave_duty_and_rise() {
        let s = History::Square {
            low: 0.0,
            high: 1.0,
            frequency: 10.0,
            duty: 0.3,
            rise: 0.01,
            start: 0.0,
        };
        s.validate().unwrap();
        assert!((s.value(0.005) - 0.5).abs() < 1e-12);
        assert_eq!(s.value(0.02), 1.0);
        assert!((s.value(0.035) - 0.5).abs() < 1e-12);
        assert_eq!(s.value(0.08), 0.0);
        assert_eq!(s.value(0.12), 1.0); // second period
                                        // time average = duty * (high - low) (symmetric edges)
        let n = 100_000;
        let mean: f64 = (0..n).map(|k| s.value(k as f64 * 1e-5)).sum::<f64>() / n as f64;
        assert!((mean - 0.3).abs() < 1e-3, "mean {mean}");
        let bad = History::Square {
            low: 0.0,
            high: 1.0,
            frequency: 10.0,
            duty: 1.2,
            rise: 0.0,
            start: 0.0,
        };
        assert!(bad.validate().is_err());
    }
}
