//! When a step's Newton iteration may stop: its remaining displacement error is a small
//! fraction of the local error the step-size control allows (Hairer & Wanner, *Solving
//! Ordinary Differential Equations II*, IV.8).
//!
//! With corrections `δ_k` of a linearly converging iteration (modified Newton on a held
//! factorisation) and their contraction `θ = ‖δ_k‖ / ‖δ_{k-1}‖ < 1`, the distance of the
//! iterate `u_{k+1} = u_k + δ_k` to the solution is at most `θ/(1 − θ) ‖δ_k‖` (the geometric
//! tail of the remaining corrections). The iteration is *settled* when that bound is at most
//! `κ · tol`, with `tol` the step controller's displacement tolerance (max norm, mm) and `κ`
//! small (0.01: the iteration error is a hundredth of the truncation error allowed). A
//! Newton correction made with a fresh tangent converges faster than linearly, so the same
//! bound over-estimates its error: the test stays on the safe side.
//!
//! A small displacement error is not a small force error where steps are short (the inertia
//! `M / (β h²)` multiplies it): the integrator also asks that the last correction reduced the
//! step residual and that the settled iterate's imbalance leave at most 1e-6 of the step's
//! work out of its energy identity (`balanced_along`); the energy-consistent scheme, whose
//! identity holds at the solution only, does not settle.

/// The settled test of one step's iteration (module docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Settle {
    /// `κ · tol` (mm); 0: never settled (only the force test ends the iteration).
    bound: f64,
    /// `‖δ_{k-1}‖_∞` of the last kept correction.
    previous: Option<f64>,
}

impl Settle {
    pub(crate) fn new(bound: f64) -> Self {
        Settle {
            bound,
            previous: None,
        }
    }

    /// Whether the iterate after the correction `step` (free DOFs only) is settled.
    pub(crate) fn after(&mut self, step: &[f64], fixed: &[bool]) -> bool {
        let size = step
            .iter()
            .zip(fixed)
            .filter(|(_, &f)| !f)
            .fold(0.0f64, |m, (d, _)| m.max(d.abs()));
        let previous = self.previous.replace(size);
        let Some(previous) = previous.filter(|&p| p > 0.0) else {
            return false;
        };
        let theta = size / previous;
        self.bound > 0.0 && theta < 1.0 && theta / (1.0 - theta) * size <= self.bound
    }

    /// A correction was taken back: the contraction of the next one is not measured
    /// against it.
    pub(crate) fn forget(&mut self) {
        self.previous = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometric_corrections_settle_when_their_tail_is_below_the_bound() {
        // δ_k = 2^-k: the tail after δ_k is δ_k (θ = 1/2), so with bound 1e-3 the first
        // settled correction is the first with δ_k <= 1e-3, k = 10.
        let fixed = [false, true];
        let mut settle = Settle::new(1e-3);
        let first = (0..20)
            .find(|&k| settle.after(&[0.5f64.powi(k), 7.0], &fixed))
            .expect("settles");
        assert_eq!(first, 10);
    }

    #[test]
    fn growing_corrections_and_a_zero_bound_never_settle() {
        let fixed = [false];
        let mut growing = Settle::new(1.0);
        assert!(!(0..10).any(|k| growing.after(&[1e-9 * 2f64.powi(k)], &fixed)));
        let mut off = Settle::new(0.0);
        assert!(!(0..10).any(|k| off.after(&[0.5f64.powi(k)], &fixed)));
    }

    #[test]
    fn a_forgotten_correction_is_not_compared_with() {
        let fixed = [false];
        let mut settle = Settle::new(1.0);
        assert!(!settle.after(&[1.0], &fixed));
        settle.forget();
        // without forget, 1e-3 after 1.0 would settle (tail 1e-6)
        assert!(!settle.after(&[1e-3], &fixed));
        assert!(settle.after(&[1e-6], &fixed));
    }
}
