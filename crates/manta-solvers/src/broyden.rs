//! Broyden's "good" method on a held factorisation, in Kelley's compact form: one solve per
//! correction, no extra solves for the update.
//!
//! Modified Newton with a factorisation `M` of an earlier Jacobian contracts the error only
//! linearly, at the rate of the few modes where `M` and the current Jacobian differ. Broyden's
//! update `B_{n+1} = B_n + (y_n - B_n s_n) s_nᵀ / (s_nᵀ s_n)` (`B_0 = M`, full steps
//! `x_{n+1} = x_n + s_n`, so `y_n - B_n s_n = F_{n+1}`) has, by Sherman–Morrison, the inverse
//!
//! `H_{n+1} = (I + s_{n+1} s_nᵀ / ‖s_n‖²) H_n`,
//!
//! with the next step `s_{n+1} = -H_{n+1} F_{n+1} = z / (1 - s_n · z / ‖s_n‖²)` and
//! `z = -H_n F_{n+1} = Π_{j<n} (I + s_{j+1} s_jᵀ / ‖s_j‖²) (-M⁻¹ F_{n+1})` (the product applied
//! from `j = 0` up). Only the steps are stored (Kelley, *Iterative Methods for Linear and
//! Nonlinear Equations*, SIAM 1995, §7.3, algorithm `brsol`). On a linear problem the method
//! terminates in at most `2n` steps (Gay 1979); in practice the few stale modes of a held
//! factorisation are corrected in a few steps.
//!
//! The caller must take every step whole, and [`BroydenSteps::clear`] the history whenever the
//! factorisation, the equations (a new time step) or the iterate (a step taken back) change.

use crate::problem::dot;

/// The steps `s_0 .. s_n` of the current Broyden sequence.
#[derive(Debug, Default)]
pub struct BroydenSteps {
    steps: Vec<Vec<f64>>,
    norms2: Vec<f64>,
    capacity: usize,
}

impl BroydenSteps {
    /// A history of at most `capacity` steps; at capacity 0 or 1 [`Self::next_step`] leaves
    /// every step as `M⁻¹` gives it (plain modified Newton: the first step of a sequence is
    /// `M⁻¹`'s own, so `capacity - 1` steps are corrected before a restart).
    pub fn new(capacity: usize) -> Self {
        BroydenSteps {
            steps: Vec::new(),
            norms2: Vec::new(),
            capacity,
        }
    }

    /// Forgets the sequence: the next step starts a new one.
    pub fn clear(&mut self) {
        self.steps.clear();
        self.norms2.clear();
    }

    /// Number of steps of the current sequence.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Turns `z = -M⁻¹ F(x_{n+1})` (at the iterate reached by the last step) into the Broyden
    /// step `s_{n+1}` in place and records it. A full history, or a denominator
    /// `1 - s_n · z / ‖s_n‖²` below `1e-8` in size (the update would be singular), restarts
    /// the sequence with `z` itself.
    pub fn next_step(&mut self, z: &mut [f64]) {
        if self.capacity == 0 {
            return;
        }
        if self.steps.len() >= self.capacity {
            self.clear();
        }
        if let Some(last) = self.steps.len().checked_sub(1) {
            let plain = z.to_vec();
            for j in 0..last {
                let c = dot(&self.steps[j], z) / self.norms2[j];
                axpy(c, &self.steps[j + 1], z);
            }
            let denominator = 1.0 - dot(&self.steps[last], z) / self.norms2[last];
            if denominator.abs() > 1e-8 && denominator.is_finite() {
                z.iter_mut().for_each(|v| *v /= denominator);
            } else {
                self.clear();
                z.copy_from_slice(&plain);
            }
        }
        let n2 = dot(z, z);
        if n2 > 0.0 && n2.is_finite() {
            self.steps.push(z.to_vec());
            self.norms2.push(n2);
        } else {
            self.clear();
        }
    }
}

fn axpy(c: f64, x: &[f64], y: &mut [f64]) {
    y.iter_mut().zip(x).for_each(|(yi, xi)| *yi += c * xi);
}

#[cfg(test)]
mod tests {
    use super::*;

    type Mat = Vec<Vec<f64>>;

    fn matvec(a: &Mat, x: &[f64]) -> Vec<f64> {
        a.iter().map(|row| dot(row, x)).collect()
    }

    /// `x` solving `a x = b` (small dense test systems).
    fn dense_solve(a: &Mat, b: &[f64]) -> Vec<f64> {
        let flat: Vec<f64> = a.iter().flatten().copied().collect();
        let mut x = b.to_vec();
        manta_linalg::dense::lu_solve(&flat, b.len(), &mut x, 1e-14).expect("regular test matrix");
        x
    }

    /// `F(x) = A x + 0.1 (x_0^3, ..., x_{n-1}^3) - b`, a mildly nonlinear test system.
    fn residual(a: &Mat, b: &[f64], x: &[f64]) -> Vec<f64> {
        matvec(a, x)
            .iter()
            .zip(x)
            .zip(b)
            .map(|((ax, xi), bi)| ax + 0.1 * xi.powi(3) - bi)
            .collect()
    }

    fn system() -> (Mat, Mat, Vec<f64>) {
        // A: a stiff diagonal with couplings that M (its diagonal) leaves out
        let a: Mat = vec![
            vec![4.0, 1.5, 0.0, 0.8],
            vec![1.5, 3.0, 1.2, 0.0],
            vec![0.0, 1.2, 5.0, 1.9],
            vec![0.8, 0.0, 1.9, 2.5],
        ];
        let m: Mat = (0..4)
            .map(|i| (0..4).map(|j| if i == j { a[i][i] } else { 0.0 }).collect())
            .collect();
        (a, m, vec![1.0, -2.0, 0.5, 3.0])
    }

    /// Iterations of modified Newton with `M` (and `capacity` Broyden steps) to `|F| < 1e-12`.
    fn iterations(capacity: usize, budget: usize) -> Option<usize> {
        let (a, m, b) = system();
        let mut history = BroydenSteps::new(capacity);
        let mut x = vec![0.0; 4];
        for it in 0..budget {
            let f = residual(&a, &b, &x);
            if dot(&f, &f).sqrt() < 1e-12 {
                return Some(it);
            }
            let mut z: Vec<f64> = dense_solve(&m, &f).iter().map(|v| -v).collect();
            history.next_step(&mut z);
            axpy(1.0, &z, &mut x);
        }
        None
    }

    #[test]
    fn the_steps_are_those_of_the_explicit_broyden_update() {
        let (a, m, b) = system();
        let mut history = BroydenSteps::new(10);
        let mut bk = m.clone();
        let mut x = vec![0.2, -0.1, 0.0, 0.3];
        let mut worst = 0.0f64;
        for _ in 0..5 {
            let f = residual(&a, &b, &x);
            let mut z: Vec<f64> = dense_solve(&m, &f).iter().map(|v| -v).collect();
            history.next_step(&mut z);
            // explicit: s = -B_k^-1 F, then B_{k+1} = B_k + F(x + s) s^T / (s . s)
            let s: Vec<f64> = dense_solve(&bk, &f).iter().map(|v| -v).collect();
            let scale = dot(&s, &s).sqrt();
            for (zi, si) in z.iter().zip(&s) {
                worst = worst.max((zi - si).abs() / scale);
            }
            axpy(1.0, &s, &mut x);
            let f1 = residual(&a, &b, &x);
            let ss = dot(&s, &s);
            for (i, row) in bk.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v += f1[i] * s[j] / ss;
                }
            }
        }
        assert!(worst < 1e-10, "compact against explicit update: {worst:e}");
    }

    #[test]
    fn broyden_converges_where_modified_newton_crawls() {
        let plain = iterations(0, 200).expect("modified Newton converges, slowly");
        let broyden = iterations(10, 200).expect("Broyden converges");
        println!("to 1e-12: modified Newton {plain} iterations, Broyden {broyden}");
        assert!(broyden <= 20, "Broyden took {broyden} iterations");
        assert!(plain >= 5 * broyden, "plain {plain} vs Broyden {broyden}");
    }

    #[test]
    fn a_full_history_or_a_singular_update_restarts_and_capacity_zero_changes_nothing() {
        let mut history = BroydenSteps::new(2);
        let mut z = vec![1.0, 0.0];
        history.next_step(&mut z);
        let mut z = vec![0.5, 0.5];
        history.next_step(&mut z);
        assert_eq!(history.len(), 2);
        let mut z = vec![0.1, 0.2];
        history.next_step(&mut z);
        assert_eq!(history.len(), 1);
        assert_eq!(z, vec![0.1, 0.2]);
        // a step that repeats the last one makes the update singular: restart with it
        let mut singular = BroydenSteps::new(4);
        let mut z = vec![1.0, 0.0];
        singular.next_step(&mut z);
        let mut z = vec![1.0, 0.0];
        singular.next_step(&mut z);
        assert_eq!(singular.len(), 1);
        assert_eq!(z, vec![1.0, 0.0]);
        let mut off = BroydenSteps::new(0);
        let mut z = vec![3.0, 4.0];
        off.next_step(&mut z);
        assert!(off.is_empty() && z == vec![3.0, 4.0]);
    }
}
