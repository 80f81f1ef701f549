//! Pairs of fin states and their stroke ratios.

use serde::Serialize;

use crate::fin::{FinResult, FinState};
use crate::StudyError;

/// The manta's outboard/inboard stroke ratio (the paper's 1.7 ± 0.6).
pub const MANTA_RATIO: (f64, f64) = (1.7, 0.6);

/// Options of the pairing.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotOptions {
    /// Smallest tip displacement (mm, absolute) that counts as an amplitude (default 0.1 mm).
    pub min_amplitude_mm: f64,
}

impl Default for RobotOptions {
    fn default() -> Self {
        RobotOptions {
            min_amplitude_mm: 0.1,
        }
    }
}

impl RobotOptions {
    pub fn validate(&self) -> Result<(), StudyError> {
        if !(self.min_amplitude_mm.is_finite() && self.min_amplitude_mm > 0.0) {
            return Err(StudyError::invalid(
                "min amplitude",
                self.min_amplitude_mm,
                "a finite value > 0 mm",
            ));
        }
        Ok(())
    }
}

/// The left fin in one state, the right fin in another.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotPair {
    /// Active bistable rows of each fin, 1-based from the leading edge.
    pub left_active_rows: Vec<usize>,
    pub right_active_rows: Vec<usize>,
    /// Vertical tip displacements (mm).
    pub a_left_mm: f64,
    pub a_right_mm: f64,
    /// `A_L / A_R`, where both amplitudes count.
    pub ratio: Option<f64>,
    /// The ratio lies within the manta's 1.7 ± 0.6.
    pub manta_like: bool,
}

/// The fin study and the pairs of its states.
pub struct RobotResult {
    pub fin: FinResult,
    pub pairs: Vec<RobotPair>,
    /// Index into `pairs` of the largest ratio.
    pub max_pair: Option<usize>,
    /// States left out of the pairs (failed or not stable), with why.
    pub left_out: Vec<String>,
}

/// Why a state cannot be a set point of the robot, if it cannot.
fn unusable(s: &FinState) -> Option<String> {
    if !s.failures.is_empty() {
        Some(format!(
            "rows {:?}: {}",
            s.active_rows,
            s.failures.join("; ")
        ))
    } else if !s.stable {
        Some(format!(
            "rows {:?}: not stable ({} negative pivots)",
            s.active_rows, s.negative_pivots
        ))
    } else {
        None
    }
}

/// The pairs of `states`: every ordered pair (left, right) of the usable ones, the index of
/// the largest ratio, and the states left out with why.
pub fn pair_states(
    states: &[FinState],
    opts: &RobotOptions,
) -> (Vec<RobotPair>, Option<usize>, Vec<String>) {
    let left_out: Vec<String> = states.iter().filter_map(unusable).collect();
    let usable: Vec<&FinState> = states.iter().filter(|s| unusable(s).is_none()).collect();
    let counts = |a: f64| a.abs() >= opts.min_amplitude_mm;
    let (centre, spread) = MANTA_RATIO;
    let pairs: Vec<RobotPair> = usable
        .iter()
        .flat_map(|l| usable.iter().map(move |r| (*l, *r)))
        .map(|(l, r)| {
            let ratio = (counts(l.tip_mm) && counts(r.tip_mm)).then(|| l.tip_mm / r.tip_mm);
            RobotPair {
                left_active_rows: l.active_rows.clone(),
                right_active_rows: r.active_rows.clone(),
                a_left_mm: l.tip_mm,
                a_right_mm: r.tip_mm,
                ratio,
                manta_like: ratio.is_some_and(|q| (q - centre).abs() <= spread),
            }
        })
        .collect();
    let max_pair = pairs
        .iter()
        .enumerate()
        .filter_map(|(k, p)| p.ratio.map(|q| (k, q)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k);
    (pairs, max_pair, left_out)
}

/// The robot of the fin study's states (see [`pair_states`]).
pub fn robot_pairs(fin: FinResult, opts: &RobotOptions) -> Result<RobotResult, StudyError> {
    opts.validate()?;
    let (pairs, max_pair, left_out) = pair_states(&fin.states, opts);
    Ok(RobotResult {
        fin,
        pairs,
        max_pair,
        left_out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(rows: &[usize], tip: f64, stable: bool) -> FinState {
        FinState {
            active_rows: rows.to_vec(),
            inversions: vec![],
            inverted: vec![],
            as_intended: true,
            not_inverted: vec![],
            dragged_over: vec![],
            p1_mm: 0.0,
            p2_mm: tip,
            tip_mm: tip,
            strain_energy_mj: 0.0,
            stable,
            negative_pivots: usize::from(!stable),
            failures: vec![],
            notes: vec![],
            wall_s: 0.0,
            u: vec![],
        }
    }

    #[test]
    fn ratios_of_every_pair_where_both_fins_move() {
        let states = [
            state(&[], 0.0, true),
            state(&[1], 10.0, true),
            state(&[1, 2], 47.0, true),
            state(&[2], 17.0, true),
            state(&[1, 2, 3], 90.0, false),
        ];
        let (pairs, max, left_out) = pair_states(&states, &RobotOptions::default());
        // the unstable state is left out: 4 x 4 ordered pairs
        assert_eq!(pairs.len(), 16);
        assert_eq!(left_out.len(), 1);
        assert!(left_out[0].contains("[1, 2, 3]"), "{left_out:?}");
        // a flat fin has no amplitude: no ratio with it on either side
        let with_flat = pairs
            .iter()
            .filter(|p| p.left_active_rows.is_empty() || p.right_active_rows.is_empty());
        assert!(with_flat.clone().count() == 7 && with_flat.clone().all(|p| p.ratio.is_none()));
        let best = &pairs[max.unwrap()];
        assert_eq!(
            (
                best.left_active_rows.clone(),
                best.right_active_rows.clone()
            ),
            (vec![1, 2], vec![1])
        );
        assert!((best.ratio.unwrap() - 4.7).abs() < 1e-12);
        // 17 / 10 = 1.7 is manta-like, 47 / 17 = 2.76 is not
        let find = |l: &[usize], r: &[usize]| {
            pairs
                .iter()
                .find(|p| p.left_active_rows == l && p.right_active_rows == r)
                .unwrap()
        };
        assert!(find(&[2], &[1]).manta_like);
        assert!(!find(&[1, 2], &[2]).manta_like);
    }
}
