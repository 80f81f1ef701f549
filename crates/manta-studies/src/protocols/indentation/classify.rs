//! Classification of a dome from its indentation curve, in the words of the project:
//!
//! * **monostable**: the force rises monotonically, no limit point;
//! * **metastable**: a force maximum exists but there is no stable equilibrium at zero force on
//!   the inverted side;
//! * **bistable**: the force reaches `<= 0` after the peak and the inverted equilibrium at zero
//!   force is stable with the indenter released and every DOF free (zero negative pivots).
//!
//! The curve features are pure functions of the sampled curve; whether the released inverted
//! state is stable is decided by the study (it needs a solve) and passed in.

use serde::Serialize;

/// Features of a force–displacement curve `F(d)` sampled along the path (in path order).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct CurveFeatures {
    /// First local force maximum (the snap-through peak) `(d, F)`.
    pub peak: Option<(f64, f64)>,
    /// Smallest force after the peak `(d, F)`.
    pub minimum: Option<(f64, f64)>,
    /// Displacements where the force changes sign (linear interpolation), in path order.
    pub zero_crossings: Vec<f64>,
    /// Index of the path segment of the first zero crossing after the peak with rising force
    /// (the candidate inverted equilibrium), and its interpolation parameter.
    pub inverted_crossing: Option<(usize, f64)>,
    /// Index of the segment of the first falling zero crossing after the peak (the unstable
    /// equilibrium at the top of the energy barrier).
    pub barrier_crossing: Option<(usize, f64)>,
    /// Every zero crossing with rising force after the peak (candidate inverted states).
    pub rising_crossings: Vec<(usize, f64)>,
}

/// Locates peak, minimum and zero crossings. A sample counts as a local maximum when the force
/// falls afterwards by more than `tolerance` (relative to the peak), which ignores numerical
/// wiggles on monotone curves.
///
/// `breaks` lists curve indices `k` whose segment `k - 1 -> k` is not an equilibrium path (a
/// jump at fixed displacement): no zero crossing is interpolated across it.
pub fn curve_features(
    displacement: &[f64],
    force: &[f64],
    tolerance: f64,
    breaks: &[usize],
) -> CurveFeatures {
    let n = displacement.len().min(force.len());
    let mut out = CurveFeatures::default();
    if n < 2 {
        return out;
    }
    let fmax_abs = force[..n]
        .iter()
        .fold(0.0_f64, |m, f| m.max(f.abs()))
        .max(f64::MIN_POSITIVE);
    // first local maximum with a real drop after it
    let mut peak_index = None;
    let mut running = 0usize;
    for k in 1..n {
        if force[k] > force[running] {
            running = k;
        } else if force[running] - force[k] > tolerance * fmax_abs && force[running] > 0.0 {
            peak_index = Some(running);
            break;
        }
    }
    for k in 1..n {
        let (f0, f1) = (force[k - 1], force[k]);
        // the unloaded start (force zero up to round-off) is not a crossing
        if breaks.contains(&k) || (k == 1 && f0.abs() <= tolerance * fmax_abs) {
            continue;
        }
        if (f0 > 0.0 && f1 <= 0.0) || (f0 < 0.0 && f1 >= 0.0) {
            let s = if f1 == f0 { 0.0 } else { f0 / (f0 - f1) };
            let d = displacement[k - 1] + s * (displacement[k] - displacement[k - 1]);
            out.zero_crossings.push(d);
            if let Some(p) = peak_index {
                // falling or rising in the displacement (the path may run backwards in d)
                let slope = (f1 - f0) / (displacement[k] - displacement[k - 1]);
                if k > p {
                    if slope < 0.0 && out.barrier_crossing.is_none() {
                        out.barrier_crossing = Some((k - 1, s));
                    } else if slope > 0.0 {
                        out.rising_crossings.push((k - 1, s));
                        if out.inverted_crossing.is_none() {
                            out.inverted_crossing = Some((k - 1, s));
                        }
                    }
                }
            }
        }
    }
    if let Some(p) = peak_index {
        out.peak = Some(refine_extremum(displacement, force, p, breaks));
        // minimum after the peak, up to the inverted crossing if any
        let end = out
            .inverted_crossing
            .map(|(k, _)| k + 2)
            .unwrap_or(n)
            .min(n);
        let m = (p..end)
            .min_by(|&a, &b| force[a].total_cmp(&force[b]))
            .unwrap_or(p);
        out.minimum = Some(refine_extremum(displacement, force, m, breaks));
    }
    out
}

/// The extremum of the parabola through the samples `k - 1, k, k + 1` when sample `k` is a
/// discrete extremum between them on one equilibrium branch (displacement strictly monotone,
/// no jump): removes the step-size quantisation of the peak (error O(step^2) in the force
/// instead of O(step)). Otherwise the sample itself.
fn refine_extremum(d: &[f64], f: &[f64], k: usize, breaks: &[usize]) -> (f64, f64) {
    let sample = (d[k], f[k]);
    if k == 0 || k + 1 >= d.len().min(f.len()) || breaks.contains(&k) || breaks.contains(&(k + 1)) {
        return sample;
    }
    let (x0, x1, x2) = (d[k - 1], d[k], d[k + 1]);
    let (y0, y1, y2) = (f[k - 1], f[k], f[k + 1]);
    let extremum = (y1 >= y0 && y1 >= y2) || (y1 <= y0 && y1 <= y2);
    if !(extremum && ((x0 < x1 && x1 < x2) || (x0 > x1 && x1 > x2))) {
        return sample;
    }
    // Newton divided differences: F = y0 + a (x - x0) + b (x - x0)(x - x1)
    let a = (y1 - y0) / (x1 - x0);
    let b = ((y2 - y1) / (x2 - x1) - a) / (x2 - x0);
    if b == 0.0 || !b.is_finite() {
        return sample;
    }
    let x = 0.5 * (x0 + x1) - a / (2.0 * b);
    if (x - x0) * (x - x2) > 0.0 || x.is_nan() {
        return sample;
    }
    (x, y0 + a * (x - x0) + b * (x - x0) * (x - x1))
}

/// Stability class of a dome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Classification {
    Monostable,
    Metastable,
    Bistable,
    /// The path stopped before the final depth and found no stable inverted state: the
    /// missing part could hold a zero-force state or a force maximum, so no class is claimed.
    Inconclusive,
}

impl Classification {
    pub fn as_str(&self) -> &'static str {
        match self {
            Classification::Monostable => "monostable",
            Classification::Metastable => "metastable",
            Classification::Bistable => "bistable",
            Classification::Inconclusive => "inconclusive",
        }
    }
}

/// The class from the curve and the certified stability of the released inverted state
/// (`None` when there is no zero-force state on the inverted side). `path_completed`: the
/// path reached the final depth; an incomplete path can only prove bistability.
pub fn classify(
    features: &CurveFeatures,
    inverted_state_stable: Option<bool>,
    path_completed: bool,
) -> Classification {
    match (features.peak, inverted_state_stable) {
        (Some(_), Some(true)) if features.inverted_crossing.is_some() => Classification::Bistable,
        _ if !path_completed => Classification::Inconclusive,
        (None, _) => Classification::Monostable,
        _ => Classification::Metastable,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let d: Vec<f64> = (0..=200).map(|k| k as f64 * 0.05).collect();
        let v = d.iter().map(|&x| f(x)).collect();
        (d, v)
    }

    #[test]
    fn round_off_force_at_the_start_is_not_a_zero_crossing() {
        let (d, mut f) = sample(|x| x * (x - 3.0) * (x - 7.0));
        f[0] = -2.3e-15;
        let c = curve_features(&d, &f, 1e-3, &[]);
        assert_eq!(c.zero_crossings.len(), 2, "{:?}", c.zero_crossings);
    }

    #[test]
    fn monotone_curve_is_monostable() {
        let (d, f) = sample(|x| x + 0.1 * x * x);
        let c = curve_features(&d, &f, 1e-3, &[]);
        assert!(c.peak.is_none() && c.zero_crossings.is_empty());
        assert_eq!(classify(&c, None, true), Classification::Monostable);
    }

    #[test]
    fn bistable_cubic_has_three_zero_crossings() {
        // F = x (x - 3)(x - 7): zeros at 0 (start), 3 (barrier) and 7 (inverted)
        let (d, f) = sample(|x| x * (x - 3.0) * (x - 7.0));
        let c = curve_features(&d, &f, 1e-3, &[]);
        let (dp, _) = c.peak.unwrap();
        assert!((dp - 1.30).abs() < 0.06, "peak at {dp}");
        assert_eq!(c.zero_crossings.len(), 2);
        assert!(
            (c.zero_crossings[0] - 3.0).abs() < 1e-9 && (c.zero_crossings[1] - 7.0).abs() < 1e-9
        );
        let (dm, fm) = c.minimum.unwrap();
        assert!(fm < 0.0 && dm > 3.0 && dm < 7.0);
        assert!(c.barrier_crossing.is_some() && c.inverted_crossing.is_some());
        assert_eq!(classify(&c, Some(true), true), Classification::Bistable);
        assert_eq!(classify(&c, Some(false), true), Classification::Metastable);
        // a path that stopped early proves bistability only
        assert_eq!(classify(&c, Some(true), false), Classification::Bistable);
        assert_eq!(
            classify(&c, Some(false), false),
            Classification::Inconclusive
        );
        assert_eq!(classify(&c, None, false), Classification::Inconclusive);
    }

    #[test]
    fn peak_and_minimum_are_refined_between_samples() {
        // F = x (x - 3)(x - 7) sampled every 0.25: the exact maximum is at
        // x = (20 - sqrt(148)) / 6, the minimum at (20 + sqrt(148)) / 6
        let f = |x: f64| x * (x - 3.0) * (x - 7.0);
        let d: Vec<f64> = (0..=36).map(|k| k as f64 * 0.25).collect();
        let v: Vec<f64> = d.iter().map(|&x| f(x)).collect();
        let c = curve_features(&d, &v, 1e-3, &[]);
        let xmax = (20.0 - 148f64.sqrt()) / 6.0;
        let xmin = (20.0 + 148f64.sqrt()) / 6.0;
        let (dp, fp) = c.peak.unwrap();
        let (dm, fm) = c.minimum.unwrap();
        // the samples alone are off by up to 0.125 in d
        assert!((dp - xmax).abs() < 0.01, "peak at {dp}, exact {xmax}");
        assert!((fp - f(xmax)).abs() < 1e-3 * f(xmax).abs(), "{fp}");
        assert!((dm - xmin).abs() < 0.01, "minimum at {dm}, exact {xmin}");
        assert!((fm - f(xmin)).abs() < 1e-3 * f(xmin).abs(), "{fm}");
        // next to a jump the sample is kept
        let c = curve_features(&d, &v, 1e-3, &[6]);
        assert_eq!(c.peak.unwrap().0, 1.25);
    }

    #[test]
    fn peak_without_zero_force_is_metastable() {
        let (d, f) = sample(|x| x * (x - 3.0) * (x - 7.0) + 40.0);
        let c = curve_features(&d, &f, 1e-3, &[]);
        assert!(c.peak.is_some() && c.inverted_crossing.is_none());
        assert_eq!(classify(&c, None, true), Classification::Metastable);
    }

    #[test]
    fn no_zero_crossing_is_interpolated_across_a_jump() {
        // rises to a peak, jumps from +1 to -1 at d = 2, then rises through zero at d = 3
        let d = [0.0, 1.0, 1.5, 2.0, 2.0, 2.5, 3.0, 3.5];
        let f = [0.0, 2.0, 1.5, 1.0, -1.0, -0.5, 0.0, 0.5];
        let with_jump = curve_features(&d, &f, 1e-3, &[4]);
        assert_eq!(with_jump.zero_crossings, vec![3.0]);
        assert!(with_jump.barrier_crossing.is_none() && with_jump.inverted_crossing.is_some());
        let continuous = curve_features(&d, &f, 1e-3, &[]);
        assert_eq!(continuous.zero_crossings.len(), 2);
    }
}
