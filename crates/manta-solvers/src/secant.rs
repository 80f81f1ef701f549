//! Limited-memory "good" Broyden correction of a held factorisation, for modified Newton.
//!
//! A correction made with a factorisation `M` of an earlier tangent contracts the error only
//! linearly, at the rate of the modes where `M` and the current Jacobian differ most (the soft
//! modes of a sheet whose geometric stiffness changed since `M` was factorised). After each
//! correction `s` with residual change `y` (at fixed load, `y = Δr + q Δλ`), Broyden's update
//! of the inverse
//!
//! `H_{k+1} = H_k + (s - H_k y) sᵀ H_k / (sᵀ H_k y)`,   `H_0 = M⁻¹`,
//!
//! makes `H_{k+1} y = s` (the secant condition) and leaves `H` unchanged on vectors orthogonal
//! to `H_kᵀ s`, so the modes the held factorisation gets wrong are corrected one by one while
//! the others keep their `M⁻¹` response. Stored as `H_k = M⁻¹ + Σ_i p_i z_iᵀ` with
//! `p_i = (s_i - H_i y_i) / (z_iᵀ y_i)` and `z_i = H_iᵀ s_i = M⁻¹ s_i + Σ_{j<i} z_j (p_j · s_i)`
//! (`M` symmetric). Applying `H` costs one solve with `M` and `2k` dot products; a new pair
//! one solve with two right-hand sides. A pair whose denominator `z·y` is below
//! `1e-12 ‖s‖‖H y‖` (no curvature seen along `s`) is not stored.

use crate::problem::{dot, norm};

/// Applies `M⁻¹` to two vectors in place, in one pass over the factor.
pub(crate) type SolvePair<'a, E> = dyn FnMut(&mut [f64], &mut [f64]) -> Result<(), E> + 'a;

/// The rank-one terms `p_i z_iᵀ` added to `M⁻¹`.
#[derive(Debug, Default)]
pub(crate) struct BroydenInverse {
    p: Vec<Vec<f64>>,
    z: Vec<Vec<f64>>,
    capacity: usize,
}

impl BroydenInverse {
    /// An empty correction that stores at most `capacity` pairs (0: never corrects).
    pub(crate) fn new(capacity: usize) -> Self {
        BroydenInverse {
            p: Vec::new(),
            z: Vec::new(),
            capacity,
        }
    }

    /// Forgets every pair (the factorisation `M` changed).
    pub(crate) fn clear(&mut self) {
        self.p.clear();
        self.z.clear();
    }

    /// Number of stored pairs.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.p.len()
    }

    /// Whether no more pairs can be stored (always, at capacity 0).
    pub(crate) fn is_full(&self) -> bool {
        self.p.len() >= self.capacity
    }

    /// `v ← H v = M⁻¹ v + Σ p_i (z_i · v)`, with `solve` applying `M⁻¹` in place.
    pub(crate) fn apply<E>(
        &self,
        solve: &mut dyn FnMut(&mut [f64]) -> Result<(), E>,
        v: &mut [f64],
    ) -> Result<(), E> {
        let coefficients = dots(&self.z, v);
        solve(v)?;
        add_combination(v, &self.p, &coefficients);
        Ok(())
    }

    /// `a ← H a`, `b ← H b` with one call of `solve_pair` (applying `M⁻¹` to both in place).
    pub(crate) fn apply_pair<E>(
        &self,
        solve_pair: &mut SolvePair<'_, E>,
        a: &mut [f64],
        b: &mut [f64],
    ) -> Result<(), E> {
        let (ca, cb) = (dots(&self.z, a), dots(&self.z, b));
        solve_pair(a, b)?;
        add_combination(a, &self.p, &ca);
        add_combination(b, &self.p, &cb);
        Ok(())
    }

    /// Adds the pair `(s, y)`; returns whether it was stored (not full, finite, with curvature
    /// along `s`). `solve_pair` applies `M⁻¹` to two vectors in place: `H y` and `z = Hᵀ s =
    /// M⁻¹ s + Σ z_i (p_i · s)` share one call.
    pub(crate) fn update<E>(
        &mut self,
        solve_pair: &mut SolvePair<'_, E>,
        s: &[f64],
        y: &[f64],
    ) -> Result<bool, E> {
        if self.is_full() {
            return Ok(false);
        }
        let (mut hy, mut z) = (y.to_vec(), s.to_vec());
        let (along_z, along_p) = (dots(&self.z, y), dots(&self.p, s));
        solve_pair(&mut hy, &mut z)?;
        add_combination(&mut hy, &self.p, &along_z);
        add_combination(&mut z, &self.z, &along_p);
        let denominator = dot(&z, y);
        let floor = 1e-12 * norm(s) * norm(&hy);
        if !(denominator.is_finite() && denominator.abs() > floor) {
            return Ok(false);
        }
        let p: Vec<f64> = s
            .iter()
            .zip(&hy)
            .map(|(si, hi)| (si - hi) / denominator)
            .collect();
        if p.iter().chain(&z).any(|v| !v.is_finite()) {
            return Ok(false);
        }
        self.p.push(p);
        self.z.push(z);
        Ok(true)
    }
}

/// `w_i · v` for every `w_i` of `vectors`.
fn dots(vectors: &[Vec<f64>], v: &[f64]) -> Vec<f64> {
    vectors.iter().map(|w| dot(w, v)).collect()
}

/// `v += Σ c_i w_i`.
fn add_combination(v: &mut [f64], vectors: &[Vec<f64>], coefficients: &[f64]) {
    for (w, &c) in vectors.iter().zip(coefficients) {
        v.iter_mut().zip(w).for_each(|(x, wi)| *x += c * wi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `M = diag(m)` solved in place.
    fn diagonal(m: &[f64]) -> impl FnMut(&mut [f64]) -> Result<(), ()> + '_ {
        move |v: &mut [f64]| {
            v.iter_mut().zip(m).for_each(|(x, d)| *x /= d);
            Ok(())
        }
    }

    /// `M = diag(m)` solved in place for two vectors.
    fn pair(m: &[f64]) -> impl FnMut(&mut [f64], &mut [f64]) -> Result<(), ()> + '_ {
        move |a: &mut [f64], b: &mut [f64]| {
            let mut solve = diagonal(m);
            solve(a)?;
            solve(b)
        }
    }

    fn matvec(a: &[[f64; 3]; 3], x: &[f64]) -> Vec<f64> {
        (0..3)
            .map(|i| (0..3).map(|j| a[i][j] * x[j]).sum())
            .collect()
    }

    #[test]
    fn every_stored_pair_satisfies_the_secant_condition() {
        let m = [2.0, 3.0, 5.0];
        let mut solve = diagonal(&m);
        let mut h = BroydenInverse::new(4);
        let pairs = [
            ([1.0, 0.5, -0.2], [2.5, 1.0, 0.3]),
            ([0.1, -1.0, 0.4], [0.0, -2.0, 3.0]),
        ];
        for (s, y) in &pairs {
            assert!(h.update(&mut pair(&m), s, y).unwrap());
        }
        // the last pair holds exactly; Broyden keeps H y = s for the newest pair only
        let (s, y) = pairs[1];
        let mut v = y.to_vec();
        h.apply(&mut solve, &mut v).unwrap();
        let err = v
            .iter()
            .zip(s)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-14, "H y - s = {err:e}");
        // both vectors of a pair get what each gets alone
        let (mut a, mut b) = (vec![0.3, -1.0, 2.0], vec![1.5, 0.2, -0.4]);
        let (mut a1, mut b1) = (a.clone(), b.clone());
        h.apply_pair(&mut pair(&m), &mut a, &mut b).unwrap();
        h.apply(&mut solve, &mut a1).unwrap();
        h.apply(&mut solve, &mut b1).unwrap();
        assert_eq!((a, b), (a1, b1));
    }

    #[test]
    fn the_correction_solves_a_linear_system_that_the_held_factorisation_gets_wrong() {
        // true Jacobian A; held M = diag(A) (off by its off-diagonal coupling)
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.7], [0.5, -0.7, 2.0]];
        let m = [4.0, 3.0, 2.0];
        let b = [1.0, -2.0, 0.5];
        let mut solve = diagonal(&m);
        let iterate = |capacity: usize, solve: &mut dyn FnMut(&mut [f64]) -> Result<(), ()>| {
            let mut h = BroydenInverse::new(capacity);
            let mut x = vec![0.0; 3];
            let residual = |x: &[f64]| -> Vec<f64> {
                matvec(&a, x)
                    .iter()
                    .zip(b)
                    .map(|(ax, bi)| ax - bi)
                    .collect()
            };
            let mut r = residual(&x);
            let mut history = vec![norm(&r)];
            for _ in 0..6 {
                let mut s: Vec<f64> = r.iter().map(|v| -v).collect();
                h.apply(solve, &mut s).unwrap();
                x.iter_mut().zip(&s).for_each(|(xi, si)| *xi += si);
                let r_new = residual(&x);
                let y: Vec<f64> = r_new.iter().zip(&r).map(|(n, o)| n - o).collect();
                h.update(&mut pair(&m), &s, &y).unwrap();
                r = r_new;
                history.push(norm(&r));
            }
            history
        };
        let plain = iterate(0, &mut solve);
        let broyden = iterate(8, &mut solve);
        // Broyden's method on a linear system in 3 unknowns terminates in at most 2 x 3 steps
        assert!(broyden[6] < 1e-12 * broyden[0], "Broyden: {broyden:?}");
        assert!(plain[6] > 1e-4 * plain[0], "plain: {plain:?}");
    }

    #[test]
    fn a_pair_without_curvature_or_beyond_capacity_is_not_stored() {
        let m = [1.0, 1.0];
        let mut h = BroydenInverse::new(1);
        // z·y = s·y = 0 with M = I
        assert!(!h.update(&mut pair(&m), &[1.0, 0.0], &[0.0, 1.0]).unwrap());
        assert_eq!(h.len(), 0);
        assert!(h.update(&mut pair(&m), &[1.0, 0.0], &[2.0, 0.0]).unwrap());
        assert!(!h.update(&mut pair(&m), &[0.0, 1.0], &[0.0, 3.0]).unwrap());
        assert_eq!(h.len(), 1);
        h.clear();
        assert_eq!(h.len(), 0);
    }
}
