//! Anticipation of a fold (a limit point of `λ`) on a load-controlled path.
//!
//! Under load control the free tangent `K(u(λ), λ)` of a stable branch becomes singular where
//! the branch ends. At a regular fold its smallest eigenvalue `μ` (eigenvector `φ`) vanishes
//! like `√(λc − λ)`: `μ²` is linear in `λ`, `d(μ²)/dλ = 2 μ μ'`, so from one point
//!
//! ```text
//! λc − λ ≈ μ / (2 |μ'|),     μ' = d(φᵀKφ)/dλ along the path tangent (K⁻¹q, 1),
//! ```
//!
//! `μ'` from four residuals by the mixed central difference
//! `Σ s t φ·r(u + s ε K⁻¹q + t h φ, λ + s ε) / 4εh` (`s, t = ±1`; a rate at the point: the
//! full tangent predictor overshoots far along `φ` near a fold, where `K` no longer changes
//! linearly). On the normal form of a fold, `r = (λc − λ) − x²`, the estimate is exact.
//!
//! A path that knows `λc` need not find the end of its branch by failed, halved steps, each of
//! which costs a whole Newton budget: it steps a fraction of a trusted part of the way to
//! `λc`, re-estimates, and once `λc` is within the resolution tries one step just past it with
//! a small budget. If that step
//! converges there was no fold (or it lies further on) and the path goes on; if it fails the
//! branch ends there.
//!
//! `μ` comes from inverse iteration with the factorisation the corrector holds anyway (that of
//! its last fresh tangent, close to the converged point), warm-started from the previous
//! point's vector, so an estimate costs a few solves and no factorisation.

use crate::eigen::apply_full;
use crate::problem::{dot, Problem, Tangent};

/// The rate of `μ` is estimated once `μ` is below this fraction of its largest value on the
/// branch (or at the branch's first point).
const WATCHED_FALL: f64 = 0.9;

/// Central-difference step of `φᵀKφ`, relative to the largest displacement (at least 1 mm).
const DIFFERENCE_STEP: f64 = 1e-5;

/// Settings of the fold anticipation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldAnticipation {
    /// Fraction of the predicted distance to the fold that is trusted (default 0.5: on the
    /// dome cells `μ²` falls ever faster towards a fold and Newton's basin shrinks with `μ`,
    /// so load steps failed short of the first-order `λc`, by up to a half of the distance).
    pub trust: f64,
    /// Fraction of the distance to the predicted fold covered by one approaching step
    /// (default 0.7).
    pub approach: f64,
    /// Distance to the predicted fold, as a fraction of the nominal step, within which one
    /// step just past it (by the same distance) decides whether the branch ends (default
    /// 1/16).
    pub resolution: f64,
    /// Fresh tangents the deciding step may factorise (default 2).
    pub decide_factorizations: usize,
    /// Inverse iterations per point when warm-started (default 3; a cold start takes 3 more).
    pub iterations: usize,
}

impl Default for FoldAnticipation {
    fn default() -> Self {
        FoldAnticipation {
            trust: 0.5,
            approach: 0.7,
            resolution: 1.0 / 16.0,
            decide_factorizations: 2,
            iterations: 3,
        }
    }
}

/// What the next load step should be, given the predicted fold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum FoldPlan {
    /// No fold within the regular step.
    Regular,
    /// Step to this load (short of the predicted fold).
    Approach(f64),
    /// Step to this load (just past the predicted fold), with the small budget; a failure
    /// ends the branch.
    Decide(f64),
}

impl FoldPlan {
    /// The load the step goes to, where the plan is not the regular step.
    pub(crate) fn target(self) -> Option<f64> {
        match self {
            FoldPlan::Regular => None,
            FoldPlan::Approach(t) | FoldPlan::Decide(t) => Some(t),
        }
    }
}

/// The smallest eigenpair of the tangent at the last point of a load-controlled branch.
#[derive(Debug, Default)]
pub(crate) struct FoldWatch {
    vector: Vec<f64>,
    mu: Option<f64>,
    /// Largest `μ` of the branch so far, and the number of points with an estimate.
    largest: f64,
    estimates: usize,
}

impl FoldWatch {
    /// Estimates `μ` at the converged point from the held factorisation (none when it is not
    /// factorised or not positive definite).
    pub(crate) fn observe(
        &mut self,
        tangent: &Tangent,
        positive_definite: bool,
        fixed: Option<&[bool]>,
        iterations: usize,
    ) {
        self.mu = None;
        if tangent.is_factorized() && positive_definite {
            self.mu = smallest_eigenvalue(tangent, &mut self.vector, fixed, iterations)
                .filter(|&mu| mu > 0.0);
        }
        if let Some(mu) = self.mu {
            self.largest = self.largest.max(mu);
            self.estimates += 1;
        }
    }

    /// The load of the fold ahead of `(u, λ)` (load vector `q`) in the direction of
    /// `target`, from the rate of `φᵀKφ` along the path tangent (see the module docs); `None`
    /// where it does not fall.
    pub(crate) fn fold_ahead<P: Problem + ?Sized>(
        &self,
        problem: &mut P,
        tangent: &Tangent,
        (u, lambda, q): (&[f64], f64, &[f64]),
        target: f64,
    ) -> Option<f64> {
        let mu = self.mu?;
        // Along a branch far from its end `μ` stays near its largest value; only a fallen one
        // (or the first point of a branch) is worth the four residuals of the rate.
        let fallen = mu < WATCHED_FALL * self.largest || self.estimates == 1;
        if !fallen || !tangent.is_factorized() || target == lambda {
            return None;
        }
        let direction = (target - lambda).signum();
        let mut b = q.to_vec();
        tangent.solve(&mut b).ok()?;
        // the same displacement step along φ and along the path tangent
        let h = DIFFERENCE_STEP * u.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let eps = h / b.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
        // the rate along the direction of travel
        let rate = direction * self.mixed_difference(problem, (u, lambda), &b, eps, h)?;
        if rate.is_nan() || rate >= 0.0 {
            return None;
        }
        let lc = lambda + direction * mu / (2.0 * rate.abs());
        lc.is_finite().then_some(lc)
    }

    /// `d(φᵀKφ)/dλ` along the path tangent `(b, 1)` by the mixed
    /// central difference `Σ s t φ·r(u + s eps b + t h φ, λ + s eps) / (4 eps h)`.
    fn mixed_difference<P: Problem + ?Sized>(
        &self,
        problem: &mut P,
        (u, lambda): (&[f64], f64),
        b: &[f64],
        eps: f64,
        h: f64,
    ) -> Option<f64> {
        let phi = &self.vector;
        let mut r = vec![0.0; u.len()];
        let mut sum = 0.0;
        for s in [1.0, -1.0] {
            for t in [1.0, -1.0] {
                let x: Vec<f64> = (0..u.len())
                    .map(|i| u[i] + s * eps * b[i] + t * h * phi[i])
                    .collect();
                problem.residual_only(&x, lambda + s * eps, &mut r).ok()?;
                sum += s * t * dot(phi, &r);
            }
        }
        let rate = sum / (4.0 * eps * h);
        rate.is_finite().then_some(rate)
    }
}

/// The plan for a step from `lambda` whose regular target is `target` (`nominal` the signed
/// nominal step), given the predicted fold `fold`.
pub(crate) fn plan(
    settings: &FoldAnticipation,
    lambda: f64,
    target: f64,
    nominal: f64,
    fold: Option<f64>,
) -> FoldPlan {
    let Some(lc) = fold else {
        return FoldPlan::Regular;
    };
    let sign = nominal.signum();
    let predicted = (lc - lambda) * sign;
    let trusted = settings.trust * predicted;
    let regular = (target - lambda) * sign;
    let resolution = settings.resolution * nominal.abs();
    if predicted <= 0.0 || trusted >= regular {
        FoldPlan::Regular
    } else if predicted <= resolution {
        FoldPlan::Decide(lc + sign * predicted.max(0.5 * resolution))
    } else {
        FoldPlan::Approach(lambda + sign * settings.approach * trusted)
    }
}

/// Rayleigh quotient of `iterations` steps of inverse iteration on the held factorisation,
/// started from `vector` (or a fixed start vector when it is empty); `vector` keeps the last
/// iterate. Fixed DOFs (identity rows) are kept at zero.
fn smallest_eigenvalue(
    tangent: &Tangent,
    vector: &mut Vec<f64>,
    fixed: Option<&[bool]>,
    iterations: usize,
) -> Option<f64> {
    let n = tangent.solver.n();
    let free = |i: usize| fixed.is_none_or(|f| !f[i]);
    let mut steps = iterations.max(1);
    if vector.len() != n {
        // deterministic start with components of all signs
        *vector = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        steps += 3;
    }
    let mut x = std::mem::take(vector);
    for _ in 0..steps {
        normalise_free(&mut x, &free)?;
        tangent.solve(&mut x).ok()?;
    }
    normalise_free(&mut x, &free)?;
    let mut kx = vec![0.0; n];
    apply_full(tangent, &x, &mut kx);
    let mu = dot(&x, &kx);
    *vector = x;
    mu.is_finite().then_some(mu)
}

/// Zeroes the fixed entries of `x` and scales it to unit length (`None` if it vanishes).
fn normalise_free(x: &mut [f64], free: &impl Fn(usize) -> bool) -> Option<()> {
    (0..x.len()).filter(|&i| !free(i)).for_each(|i| x[i] = 0.0);
    let norm = dot(x, x).sqrt();
    if norm.is_nan() || norm <= 0.0 || !norm.is_finite() {
        return None;
    }
    x.iter_mut().for_each(|v| *v /= norm);
    Some(())
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use manta_linalg::{LowRankTerm, SparsityPattern};

    use super::*;
    use crate::error::ProblemError;

    /// The normal form of a fold, `r_x = (λc − λ) − x²` (stable branch `x = −√(λc − λ)`),
    /// beside a decoupled stiff spring `r_y = 20y`.
    struct Fold {
        lc: f64,
        pattern: Arc<SparsityPattern>,
    }

    impl Problem for Fold {
        fn num_dofs(&self) -> usize {
            2
        }
        fn pattern(&self) -> Arc<SparsityPattern> {
            self.pattern.clone()
        }
        fn residual(
            &mut self,
            u: &[f64],
            lambda: f64,
            r: &mut [f64],
            q: &mut [f64],
        ) -> Result<Option<f64>, ProblemError> {
            r[0] = (self.lc - lambda) - u[0] * u[0];
            r[1] = 20.0 * u[1];
            q.copy_from_slice(&[1.0, 0.0]);
            let pi = (self.lc - lambda) * u[0] - u[0].powi(3) / 3.0 + 10.0 * u[1] * u[1];
            Ok(Some(pi))
        }
        fn tangent(
            &mut self,
            u: &[f64],
            _lambda: f64,
            values: &mut [f64],
            _low_rank: &mut Vec<LowRankTerm>,
        ) -> Result<(), ProblemError> {
            let p = self.pattern.clone();
            values[p.position(0, 0).expect("diagonal")] += -2.0 * u[0];
            values[p.position(1, 1).expect("diagonal")] += 20.0;
            Ok(())
        }
    }

    #[test]
    fn the_fold_of_the_normal_form_is_predicted_exactly_from_one_point() {
        let mut problem = Fold {
            lc: 1.0,
            pattern: Arc::new(SparsityPattern::from_element_nodes(
                2,
                1,
                [[0usize, 1].as_slice()],
            )),
        };
        // at λ = 0.36: x = −0.8, μ = 1.6; the fold is 0.64 ahead
        let (lambda, u) = (0.36, [-0.8, 0.0]);
        let mut tangent = Tangent::new(problem.pattern()).unwrap();
        tangent.assemble(&mut problem, &u, lambda).unwrap();
        let mut watch = FoldWatch::default();
        watch.observe(&tangent, true, None, 3);
        assert!((watch.mu.unwrap() - 1.6).abs() < 1e-6, "mu {:?}", watch.mu);
        let lc = watch
            .fold_ahead(&mut problem, &tangent, (&u, lambda, &[1.0, 0.0]), 0.5)
            .unwrap();
        assert!((lc - 1.0).abs() < 1e-3, "predicted {lc}");
        // unloading (away from the fold) φᵀKφ rises: no fold ahead
        assert_eq!(
            watch.fold_ahead(&mut problem, &tangent, (&u, lambda, &[1.0, 0.0]), 0.2),
            None
        );
    }

    #[test]
    fn steps_approach_a_fold_within_the_step_and_decide_within_the_resolution() {
        let s = FoldAnticipation {
            trust: 1.0,
            ..FoldAnticipation::default()
        };
        // fold 0.5 ahead, regular step 1: approach 70 % of the way
        match plan(&s, 2.0, 3.0, 1.0, Some(2.5)) {
            FoldPlan::Approach(t) => assert!((t - 2.35).abs() < 1e-12, "target {t}"),
            other => panic!("expected an approach, got {other:?}"),
        }
        // fold 0.04 ahead (< 1/16 of the step): decide by a step 0.04 past it
        match plan(&s, 2.46, 3.46, 1.0, Some(2.5)) {
            FoldPlan::Decide(t) => assert!((t - 2.54).abs() < 1e-12, "target {t}"),
            other => panic!("expected a decision, got {other:?}"),
        }
        // a fold beyond the regular step, one behind the point, or none: the regular step
        assert_eq!(plan(&s, 0.5, 1.5, 1.0, Some(2.5)), FoldPlan::Regular);
        assert_eq!(plan(&s, 0.5, 1.5, 1.0, Some(0.2)), FoldPlan::Regular);
        assert_eq!(plan(&s, 0.5, 1.5, 1.0, None), FoldPlan::Regular);
        // decreasing load (nominal step negative): the mirror image
        match plan(&s, -2.0, -3.0, -1.0, Some(-2.5)) {
            FoldPlan::Approach(t) => assert!((t + 2.35).abs() < 1e-12, "target {t}"),
            other => panic!("expected an approach, got {other:?}"),
        }
        // the default trusts half the distance: a fold 0.5 ahead is approached by 0.7 x 0.25,
        // and one 2.5 steps ahead counts as within the step
        let default = FoldAnticipation::default();
        match plan(&default, 2.0, 3.0, 1.0, Some(2.5)) {
            FoldPlan::Approach(t) => assert!((t - 2.175).abs() < 1e-12, "target {t}"),
            other => panic!("expected an approach, got {other:?}"),
        }
        assert!(matches!(
            plan(&default, 0.0, 1.0, 1.0, Some(1.5)),
            FoldPlan::Approach(_)
        ));
    }
}
