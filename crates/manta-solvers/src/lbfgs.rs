//! Limited-memory BFGS correction of a held factorisation (the energy minimiser's cheap
//! steps).
//!
//! With `H₀ = M⁻¹` the inverse of a positive definite matrix `M` (a shifted tangent factorised
//! at an earlier iterate) and the last pairs `sᵢ = u_{i+1} − u_i`, `yᵢ = r_{i+1} − r_i`
//! (`r = ∂Π/∂u`) with `yᵢ · sᵢ > 0`, the two-loop recursion applies the BFGS inverse
//! `H = Vᵀ H₀ V + ρ s sᵀ` (`ρ = 1 / y·s`, `V = I − ρ y sᵀ`, nested over the pairs) to `r`:
//!
//! ```text
//! q = r;            for i newest → oldest: αᵢ = ρᵢ sᵢ·q,  q -= αᵢ yᵢ
//! z = M⁻¹ q;        for i oldest → newest: βᵢ = ρᵢ yᵢ·z,  z += (αᵢ − βᵢ) sᵢ
//! ```
//!
//! `H` stays positive definite, so `δ = −H r` is a descent direction, and it satisfies the
//! secant equations of the pairs: where the tangent has moved away from `M` (along a snap-
//! through valley) the pairs carry the change, for the price of a residual per step instead of a
//! factorisation. Pairs with `y·s ≤ 0` (negative curvature between the iterates) are not kept:
//! BFGS needs positive curvature.

use std::collections::VecDeque;

use crate::problem::dot;

/// Relative curvature below which a pair is not kept: `y·s ≤ CURVATURE · ‖y‖ ‖s‖`.
const CURVATURE: f64 = 1e-10;

/// The last pairs of the iteration.
#[derive(Debug, Default)]
pub(crate) struct Lbfgs {
    memory: usize,
    /// `(s, y, ρ = 1 / y·s)`, oldest first.
    pairs: VecDeque<(Vec<f64>, Vec<f64>, f64)>,
}

impl Lbfgs {
    pub(crate) fn new(memory: usize) -> Self {
        Lbfgs {
            memory,
            pairs: VecDeque::new(),
        }
    }

    /// Forgets the pairs (a new `M`).
    pub(crate) fn clear(&mut self) {
        self.pairs.clear();
    }

    /// Records the step `s` and the change `y` of the gradient over it; returns whether the
    /// pair was kept (positive curvature).
    pub(crate) fn push(&mut self, s: Vec<f64>, y: Vec<f64>) -> bool {
        if self.memory == 0 {
            return false;
        }
        let ys = dot(&y, &s);
        let scale = dot(&y, &y).sqrt() * dot(&s, &s).sqrt();
        if ys.is_nan() || ys <= CURVATURE * scale || !ys.is_finite() {
            return false;
        }
        if self.pairs.len() == self.memory {
            self.pairs.pop_front();
        }
        self.pairs.push_back((s, y, 1.0 / ys));
        true
    }

    /// `−H r` (see the module docs); `solve` applies `M⁻¹` in place.
    pub(crate) fn direction<E>(
        &self,
        r: &[f64],
        solve: impl FnOnce(&mut [f64]) -> Result<(), E>,
    ) -> Result<Vec<f64>, E> {
        let mut q = r.to_vec();
        let mut alphas = Vec::with_capacity(self.pairs.len());
        for (s, y, rho) in self.pairs.iter().rev() {
            let alpha = rho * dot(s, &q);
            q.iter_mut().zip(y).for_each(|(qi, yi)| *qi -= alpha * yi);
            alphas.push(alpha);
        }
        solve(&mut q)?;
        for ((s, y, rho), alpha) in self.pairs.iter().zip(alphas.iter().rev()) {
            let beta = rho * dot(y, &q);
            q.iter_mut()
                .zip(s)
                .for_each(|(qi, si)| *qi += (alpha - beta) * si);
        }
        q.iter_mut().for_each(|v| *v = -*v);
        Ok(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `M = diag(m)`.
    fn diagonal_solve(m: &[f64]) -> impl Fn(&mut [f64]) -> Result<(), ()> + '_ {
        move |x: &mut [f64]| {
            x.iter_mut().zip(m).for_each(|(xi, mi)| *xi /= mi);
            Ok(())
        }
    }

    #[test]
    fn without_pairs_the_direction_is_the_preconditioned_gradient() {
        let lb = Lbfgs::new(4);
        let m = [2.0, 4.0];
        let d = lb.direction(&[1.0, -2.0], diagonal_solve(&m)).unwrap();
        assert_eq!(d, vec![-0.5, 0.5]);
    }

    #[test]
    fn conjugate_pairs_on_a_quadratic_give_its_newton_step() {
        // A = [[3, 1], [1, 2]] (the true Hessian), M = identity
        let a = |x: &[f64]| vec![3.0 * x[0] + x[1], x[0] + 2.0 * x[1]];
        let mut lb = Lbfgs::new(4);
        // s₂ is A-conjugate to s₁ (s₂ · A s₁ = 0), so BFGS keeps both secant equations
        for s in [vec![1.0, 0.0], vec![1.0, -3.0]] {
            let y = a(&s);
            assert!(lb.push(s, y));
        }
        // H y = s for the newest pair: the direction of r = y is -s
        let y = a(&[1.0, -3.0]);
        let d = lb.direction(&y, diagonal_solve(&[1.0, 1.0])).unwrap();
        assert!(
            (d[0] + 1.0).abs() < 1e-12 && (d[1] - 3.0).abs() < 1e-12,
            "{d:?}"
        );
        // two conjugate pairs on a 2-D quadratic: H = A⁻¹ exactly, the Newton step
        let r = [1.0, 1.0];
        let d = lb.direction(&r, diagonal_solve(&[1.0, 1.0])).unwrap();
        let newton = [-(2.0 - 1.0) / 5.0, -(3.0 - 1.0) / 5.0];
        assert!((d[0] - newton[0]).abs() < 1e-12 && (d[1] - newton[1]).abs() < 1e-12);
    }

    #[test]
    fn negative_curvature_pairs_are_not_kept_and_the_memory_is_bounded() {
        let mut lb = Lbfgs::new(2);
        assert!(!lb.push(vec![1.0, 0.0], vec![-1.0, 0.0]));
        for k in 0..5 {
            assert!(lb.push(vec![1.0, k as f64], vec![2.0, k as f64]));
        }
        assert_eq!(lb.pairs.len(), 2);
        assert_eq!(lb.pairs[0].0, vec![1.0, 3.0]);
        assert!(!Lbfgs::new(0).push(vec![1.0], vec![1.0]));
    }
}
