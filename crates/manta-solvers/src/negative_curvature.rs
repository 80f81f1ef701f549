//! A direction of negative curvature of an indefinite tangent, and the search of the potential
//! along it: the step that takes an energy minimisation away from a saddle.
//!
//! Where the shifted Newton step of [`crate::minimize_energy`] needs a shift `μ` to make
//! `K + μD` positive definite, its component along an unstable mode `φ` (`Kφ = λDφ`, `λ < 0`,
//! `φᵀDφ = 1`) is `−(r·φ) / (λ + μ)`: with `μ` far above `|λ|` (the smallest tried shift is a
//! fixed fraction of the mean `|diag K|`, and a dome's unstable mode is spread over many stiff
//! DOFs) the iterate leaves a saddle by a few per cent per iteration.
//!
//! Direction: the eigenpairs of `Kφ = λDφ` nearest zero are estimated by block shift-invert
//! iteration with Rayleigh–Ritz on the factorisation of the unshifted `K`, the first rung of
//! the shift ladder, kept when it shows negative pivots
//! ([`manta_linalg::eigenvalues_near_zero_of`], deterministic pseudo-random start block, so no
//! mode is missed because a seed is orthogonal to it). The unstable modes of a near-saddle are
//! the eigenvalues nearest zero, so they converge first; an inverse iteration on `K + μD`
//! instead cannot tell `λ + μ` from the many stable modes with `0 < λ ≪ μ` (h = 6.5 dome at
//! mesh 0.28: Ritz values within 1.6 % of `μ`, unconverged, after 8 iterations). A negative
//! Ritz value's direction is accepted only if its curvature, by a product with the operator,
//! `κ = φᵀKφ`, is negative.
//!
//! Search: along `d = −sign(r·φ) φ / ‖φ‖` (so `r·d ≤ 0`), the potential `Π(u + αd)` is sampled
//! at `α = α0, 2α0, 4α0, …` while it falls and its slope `r(u + αd)·d` stays negative (past the
//! first minimum along the ray the search stops, so it does not cross a barrier to a farther
//! well), and the lowest sample is taken. `α0` is the larger of the shifted step's length and
//! the step whose predicted fall `|κ| α²/2` is `10⁻¹⁰ |Π|`, above the round-off of the
//! potential (a sum of large cancelling terms), and at least `10⁻⁸ max(‖u‖, 1)`; if `α0`
//! already rises, it is halved up to four times. A fall counts only beyond that round-off.
//! (After Moré and Sorensen's use of directions of negative curvature; theirs is a
//! backtracking curvilinear search.)

use manta_linalg::{
    eigenvalues_near_zero_of, solve_low_rank_updated, LdltSolver, LowRankTerm, SymmetricMatrix,
};

use crate::problem::dot;

/// Ritz pairs asked for beyond the negative pivots (a positive eigenvalue can lie nearer zero
/// than the negative ones; a dome's modes come in pairs).
const EXTRA_MODES: usize = 2;
/// Most Ritz pairs asked for.
const MAX_MODES: usize = 8;
/// Block inverse iterations.
const ITERATIONS: usize = 8;
/// Doublings of the search step.
const MAX_DOUBLINGS: usize = 40;
/// Halvings of the first step when it already rises.
const MAX_HALVINGS: usize = 4;
/// Relative round-off of the potential: a smaller fall is noise.
pub(crate) const ENERGY_ROUND_OFF: f64 = 1e-11;

/// The unshifted tangent `K` (plus its low-rank terms) of one iteration, factorised with
/// negative pivots.
pub(crate) struct IndefiniteTangent<'a> {
    /// Values of `K` (sparse part).
    pub matrix: &'a SymmetricMatrix,
    /// Its (indefinite) factorisation.
    pub solver: &'a LdltSolver,
    /// Low-rank terms `c g gᵀ` of the tangent.
    pub low_rank: &'a [LowRankTerm],
    /// The metric `D` (diagonal) of the eigenproblem `Kφ = λDφ`.
    pub metric: &'a [f64],
    /// Fixed DOFs (identity rows), kept out of the direction.
    pub fixed: Option<&'a [bool]>,
    /// Negative pivots of the factorisation (the number of negative eigenvalues).
    pub negative_pivots: usize,
}

impl IndefiniteTangent<'_> {
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.matrix.mul_vec(x, y);
        for t in self.low_rank {
            let gx = dot(&t.vector, x);
            for (yi, gi) in y.iter_mut().zip(&t.vector) {
                *yi += t.coefficient * gx * gi;
            }
        }
    }

    /// Unit direction of the most negative curvature found and its curvature `dᵀKd < 0`, or
    /// `None` if no estimate shows negative curvature (also when the estimate fails: the
    /// search is an accelerator, the shifted iteration goes on without it).
    pub(crate) fn negative_curvature_direction(&self) -> Option<(Vec<f64>, f64)> {
        let n = self.metric.len();
        let diagonal = self.matrix.diagonal();
        let estimate = eigenvalues_near_zero_of(
            n,
            &diagonal,
            &|x, y| self.apply(x, y),
            &mut |block, columns| {
                if self.low_rank.is_empty() {
                    self.solver.solve_in_place_multi(block, columns)
                } else {
                    block
                        .chunks_mut(n)
                        .try_for_each(|c| solve_low_rank_updated(self.solver, self.low_rank, c))
                }
            },
            Some(self.metric),
            self.fixed,
            (self.negative_pivots + EXTRA_MODES).min(MAX_MODES),
            ITERATIONS,
        )
        .ok()?;
        let mut best: Option<(Vec<f64>, f64)> = None;
        let mut y = vec![0.0; n];
        for (phi, ritz) in estimate.vectors.iter().zip(&estimate.values) {
            if *ritz >= 0.0 {
                continue;
            }
            self.apply(phi, &mut y);
            let curvature = dot(phi, &y);
            let length2 = dot(phi, phi);
            if !(curvature < 0.0 && length2 > 0.0 && curvature.is_finite()) {
                continue;
            }
            let unit_curvature = curvature / length2;
            if best.as_ref().is_none_or(|b| unit_curvature < b.1) {
                let length = length2.sqrt();
                best = Some((phi.iter().map(|v| v / length).collect(), unit_curvature));
            }
        }
        best
    }
}

/// One state of the search: position, potential and residual.
pub(crate) struct Sample {
    pub u: Vec<f64>,
    pub energy: f64,
    pub residual: Vec<f64>,
}

/// Searches `Π` along the direction of negative curvature `direction` (unit, curvature
/// `curvature < 0`) from `u` with potential `energy` and residual `r` (module doc);
/// `first_step` is the length of the shifted step (0 at an equilibrium). Returns the lowest
/// sample if the potential fell beyond round-off.
pub(crate) fn search_negative_curvature<F>(
    u: &[f64],
    energy: f64,
    r: &[f64],
    direction: &[f64],
    curvature: f64,
    first_step: f64,
    evaluate: &mut F,
) -> Option<Sample>
where
    F: FnMut(&[f64], &mut [f64]) -> Option<f64>,
{
    let sign = if dot(r, direction) > 0.0 { -1.0 } else { 1.0 };
    let d: Vec<f64> = direction.iter().map(|v| sign * v).collect();
    let noise = ENERGY_ROUND_OFF * energy.abs().max(1e-300);
    let above_noise = (2.0 * 10.0 * noise / curvature.abs()).sqrt();
    // The floor serves a saddle with zero potential, where the round-off scale vanishes.
    let floor = 1e-8 * dot(u, u).sqrt().max(1.0);
    let mut alpha = first_step.max(above_noise).max(floor);
    if !(alpha.is_finite() && alpha > 0.0) {
        return None;
    }
    let mut residual = vec![0.0; u.len()];
    let mut best: Option<Sample> = None;
    let (mut halvings, mut doublings) = (0, 0);
    loop {
        let lowest = best.as_ref().map_or(energy, |b| b.energy);
        let trial: Vec<f64> = u.iter().zip(&d).map(|(a, b)| a + alpha * b).collect();
        // Some(still descending along the ray) if the sample is a new lowest point.
        let descending = match evaluate(&trial, &mut residual) {
            Some(e) if e < lowest - noise => {
                let descending = dot(&residual, &d) < 0.0;
                best = Some(Sample {
                    u: trial,
                    energy: e,
                    residual: residual.clone(),
                });
                Some(descending)
            }
            _ => None,
        };
        match descending {
            Some(true) if doublings < MAX_DOUBLINGS => {
                alpha *= 2.0;
                doublings += 1;
            }
            None if best.is_none() && halvings < MAX_HALVINGS => {
                alpha *= 0.5;
                halvings += 1;
            }
            _ => break,
        }
    }
    best
}
