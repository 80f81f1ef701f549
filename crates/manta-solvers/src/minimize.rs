//! Energy minimisation at fixed load factor: a shifted (Levenberg–Marquardt) Newton method with
//! an inertia test, which converges to a local minimum of `Π(·, λ)` — a stable equilibrium —
//! never to a saddle.
//!
//! Every iteration solves `(K + μ D) δ = -r` with `D = max(|diag K|, floor)` and the smallest
//! tried shift `μ ∈ {0, μ0, 4 μ0, 16 μ0, ...}` whose factorisation has no negative pivot, so
//! `δ` is a descent direction (`r · δ < 0`). The step is accepted by an Armijo test on the
//! potential, `Π(u + s δ) ≤ Π(u) + c s r · δ` with `s` halved from 1; a full step lets the
//! next iteration start from `μ / 4` (Newton's quadratic convergence returns near a minimum,
//! where `K` is positive definite and `μ = 0`), a failed search multiplies `μ` by 4.
//! Converged when `‖r_free‖ ≤ rtol · force_scale` and the unshifted `K` has no negative pivot,
//! or when the unshifted `K` has no negative pivot and its Newton step is shorter than
//! `1e-10 ‖u‖` (the residual then sits at the floor set by cancelling internal forces, which a
//! load as small as a soft sheet's self-weight puts above `rtol · force_scale`).
//!
//! Negative curvature: where the unshifted tangent factorises with negative pivots, the
//! shifted step barely moves along the unstable modes (its component along one is
//! `−(r·φ)/(λ + μ)`, `λ < 0 < λ + μ`), so from near a saddle the plain iteration crawls (the
//! h = 6.5 dome at mesh 0.28: 2 negative pivots, the residual growing by 2 % per iteration,
//! still 1 negative pivot after 200 iterations). After such a step the potential is also
//! searched along the most negative curvature direction of that tangent
//! ([`crate::negative_curvature`]); at an equilibrium with negative pivots that search comes
//! first, and the error is reported only if it finds no fall. Where the tangent is positive
//! definite the iterates are those of the plain iteration.
//!
//! Reuse: after an iteration that took a full step, the next ones take `δ = −M⁻¹ r` with that
//! same factorisation `M = K + μD` (of an earlier iterate; still positive definite, so still a
//! descent direction) while each of them takes a full step and shrinks `‖r_free‖` by
//! `reuse_rate`; otherwise the next iteration assembles and shifts afresh. Where `M` is the
//! unshifted tangent (`μ = 0`: the basin of the minimum) `M⁻¹` is corrected by limited-memory
//! BFGS with the steps since it was factorised ([`crate::lbfgs`]; still positive definite),
//! and the reuse goes on while each step is a full one, at most `max_reuse` in a row: a reused
//! step costs a residual and a solve where a fresh one costs a tangent and a factorisation.
//! A shifted `M` keeps the plain reuse: its damped steps, corrected, crawl along snap-through
//! valleys (the h = 6.5 dome at mesh 0.4: 464 instead of 154 iterations for one jump).
//! Convergence is only ever declared after a fresh factorisation of the unshifted tangent.
//!
//! This is the jump of a displacement-controlled test (or a quasi-static release) to the next
//! stable state: Newton at fixed `λ` from a state past a limit point either diverges or lands
//! on whatever equilibrium is nearest, stable or not.

use std::sync::Arc;

use manta_linalg::{
    inertia_low_rank_updated, solve_low_rank_updated, LdltSolver, LinalgError, LowRankTerm,
    SparsityPattern, SymmetricMatrix,
};

use crate::error::SolveError;
use crate::lbfgs::Lbfgs;
use crate::negative_curvature::{search_negative_curvature, IndefiniteTangent, ENERGY_ROUND_OFF};
use crate::problem::{dot, free_norm, Problem};

/// A Newton step at a positive definite tangent shorter than this times `‖u‖` is below the
/// round-off of the state: the minimum is reached (see the module docs).
const ROUND_OFF_STEP: f64 = 1e-10;

/// Settings of [`minimize_energy`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimizeOptions {
    /// Maximum number of accepted or rejected iterations (default 200).
    pub max_iter: usize,
    /// Relative force tolerance, `‖r_free‖ ≤ rtol · force_scale` (default 1e-8).
    pub rtol: f64,
    /// First non-zero shift `μ0`, relative to the mean `|diag K|` (default 1e-4).
    pub initial_shift: f64,
    /// Armijo constant `c` (default 1e-4).
    pub armijo: f64,
    /// Halvings of the step per iteration before the shift is raised (default 8).
    pub max_backtracks: usize,
    /// Search along directions of negative curvature where the tangent is indefinite
    /// (default true; off gives the plain shifted iteration).
    pub negative_curvature: bool,
    /// Reuse of the factorisation: after an iteration that took a full step, the next steps
    /// are made with the same positive definite (shifted) factorisation as long as each takes
    /// a full step and shrinks the residual by this factor (default 0.5; 0: a fresh tangent
    /// and shift ladder at every iteration).
    pub reuse_rate: f64,
    /// Pairs of the limited-memory BFGS correction of reused factorisations (default 8; see
    /// [`crate::lbfgs`]). With pairs a reused factorisation is kept while its corrected steps
    /// are full steps, at most `max_reuse` in a row, whether or not the residual contracts
    /// (along a snap-through valley the potential falls while the residual grows); 0 keeps
    /// the plain reuse above.
    pub memory: usize,
    /// Most reused (corrected) steps in a row before a fresh tangent (default 8; with
    /// `memory` > 0 only).
    pub max_reuse: usize,
}

impl Default for MinimizeOptions {
    fn default() -> Self {
        MinimizeOptions {
            max_iter: 200,
            rtol: 1e-8,
            initial_shift: 1e-4,
            armijo: 1e-4,
            max_backtracks: 8,
            negative_curvature: true,
            reuse_rate: 0.5,
            memory: 8,
            max_reuse: 8,
        }
    }
}

/// What [`minimize_energy`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct MinimizeReport {
    /// Iterations (each one factorisation or more).
    pub iterations: usize,
    /// Numeric factorisations.
    pub factorizations: usize,
    /// Potential at the minimum.
    pub energy: f64,
    /// Final `‖r_free‖`.
    pub residual_norm: f64,
    /// Largest shift `μ` used, relative to the mean `|diag K|`.
    pub max_relative_shift: f64,
    /// Steps taken along directions of negative curvature.
    pub negative_curvature_steps: usize,
}

fn failure(iteration: usize, lambda: f64, residual_norm: f64, reason: String) -> SolveError {
    SolveError::NotConverged {
        step: None,
        iteration,
        lambda,
        residual_norm,
        reason,
    }
}

/// One search along the most negative curvature of `tangent` from `u`; on a fall `u`, `energy`
/// and `r` move to the lowest sample.
fn escape<F>(
    tangent: &IndefiniteTangent<'_>,
    u: &mut [f64],
    energy: &mut f64,
    r: &mut Vec<f64>,
    first_step: f64,
    evaluate: &mut F,
) -> bool
where
    F: FnMut(&[f64], &mut [f64]) -> Option<f64>,
{
    let Some((direction, curvature)) = tangent.negative_curvature_direction() else {
        return false;
    };
    let Some(sample) =
        search_negative_curvature(u, *energy, r, &direction, curvature, first_step, evaluate)
    else {
        return false;
    };
    u.copy_from_slice(&sample.u);
    *energy = sample.energy;
    *r = sample.residual;
    true
}

/// Armijo backtracking along `delta` from `u` (`r`, `energy` there): the first `s = 1, 1/2,
/// ...` (at most `max_backtracks` halvings) with `Π(u + s δ) ≤ Π(u) + c s r·δ`, or, where the
/// predicted decrease is below the round-off of the potential (a sum of large cancelling
/// terms, near the minimum), with a smaller residual. Returns `s` and the potential there;
/// `trial_r` holds the residual there.
fn armijo_step<F>(
    u: &[f64],
    delta: &[f64],
    r: &[f64],
    energy: f64,
    opts: &MinimizeOptions,
    trial_r: &mut [f64],
    evaluate: &mut F,
) -> Option<(f64, f64)>
where
    F: FnMut(&[f64], &mut [f64]) -> Option<f64>,
{
    let slope = dot(r, delta);
    let rnorm = dot(r, r).sqrt();
    let mut s = 1.0;
    for _ in 0..=opts.max_backtracks {
        let trial: Vec<f64> = u.iter().zip(delta).map(|(a, b)| a + s * b).collect();
        if let Some(e) = evaluate(&trial, trial_r) {
            let at_round_off = (s * slope).abs() <= ENERGY_ROUND_OFF * energy.abs().max(1e-300);
            let descends = e <= energy + opts.armijo * s * slope;
            if descends || (at_round_off && dot(trial_r, trial_r).sqrt() < rnorm) {
                return Some((s, e));
            }
        }
        s *= 0.5;
    }
    None
}

/// Moves `u` by the full step `delta` if that lowers the free residual norm, updating the
/// energy and the norm (a last Newton step at a minimum, kept only where it helps).
fn take_if_lower(
    u: &mut [f64],
    delta: &[f64],
    (energy, rnorm): (&mut f64, &mut f64),
    fixed: Option<&[bool]>,
    mut evaluate: impl FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
) {
    let trial: Vec<f64> = u.iter().zip(delta).map(|(a, b)| a + b).collect();
    if let Some((e, r)) = evaluate(&trial) {
        let norm = free_norm(&r, fixed);
        if norm < *rnorm {
            u.copy_from_slice(&trial);
            (*energy, *rnorm) = (e, norm);
        }
    }
}

/// Moves `u` by `s δ` to the trial state whose residual is `trial_r` (swapped into `r`);
/// returns the step and the change of the residual over it (an L-BFGS pair).
fn advance(
    u: &mut [f64],
    delta: &[f64],
    s: f64,
    r: &mut Vec<f64>,
    trial_r: &mut Vec<f64>,
) -> (Vec<f64>, Vec<f64>) {
    let step: Vec<f64> = delta.iter().map(|d| s * d).collect();
    u.iter_mut().zip(&step).for_each(|(a, b)| *a += b);
    let change: Vec<f64> = trial_r.iter().zip(r.iter()).map(|(a, b)| a - b).collect();
    std::mem::swap(r, trial_r);
    (step, change)
}

/// Minimises `Π(·, λ)` from `u` (overwritten with the minimum on success).
///
/// # Errors
/// [`SolveError::NotConverged`] (iteration, residual) if the problem has no potential, the
/// iteration budget runs out (negative-curvature steps count as part of their iteration), no
/// shift makes the tangent positive definite, or an equilibrium with negative pivots is
/// reached from which no direction of negative curvature lowers the potential; `u` is then
/// left at the lowest-energy state reached.
pub fn minimize_energy<P: Problem + ?Sized>(
    problem: &mut P,
    u: &mut [f64],
    lambda: f64,
    opts: &MinimizeOptions,
) -> Result<MinimizeReport, SolveError> {
    let n = problem.num_dofs();
    if u.len() != n {
        return Err(failure(
            0,
            lambda,
            f64::NAN,
            format!(
                "the initial guess has {} entries but the problem has {n} dofs",
                u.len()
            ),
        ));
    }
    Minimizer::new(problem, u, lambda, opts)?.run()
}

/// The potential `Π(·, λ)` at the fixed load factor, with its gradient `r`.
struct Potential<'a, P: Problem + ?Sized> {
    problem: &'a mut P,
    lambda: f64,
}

impl<P: Problem + ?Sized> Potential<'_, P> {
    /// `Π(x)`, with `r(x)` in `r`; None where the problem has no potential or either is not
    /// finite.
    fn at(&mut self, x: &[f64], r: &mut [f64]) -> Option<f64> {
        match self.problem.residual_only(x, self.lambda, r) {
            Ok(Some(e)) if e.is_finite() && r.iter().all(|v| v.is_finite()) => Some(e),
            _ => None,
        }
    }
}

/// The iterate `u` with its potential and residual (and the residual of the last trial).
struct Iterate<'a, P: Problem + ?Sized> {
    potential: Potential<'a, P>,
    u: &'a mut [f64],
    energy: f64,
    r: Vec<f64>,
    trial_r: Vec<f64>,
}

impl<P: Problem + ?Sized> Iterate<'_, P> {
    /// [`escape`] from the iterate along the most negative curvature of `tangent`.
    fn escape(&mut self, tangent: &IndefiniteTangent<'_>, first_step: f64) -> bool {
        let potential = &mut self.potential;
        escape(
            tangent,
            self.u,
            &mut self.energy,
            &mut self.r,
            first_step,
            &mut |x, rx| potential.at(x, rx),
        )
    }

    /// [`armijo_step`] from the iterate along `delta` (the trial residual in `trial_r`).
    fn armijo(&mut self, delta: &[f64], opts: &MinimizeOptions) -> Option<(f64, f64)> {
        let potential = &mut self.potential;
        armijo_step(
            self.u,
            delta,
            &self.r,
            self.energy,
            opts,
            &mut self.trial_r,
            &mut |x, rx| potential.at(x, rx),
        )
    }

    /// [`advance`]s the iterate by `s δ` to the last trial state.
    fn advance(&mut self, delta: &[f64], s: f64) -> (Vec<f64>, Vec<f64>) {
        advance(self.u, delta, s, &mut self.r, &mut self.trial_r)
    }
}

/// The tangent `K` (with its low-rank terms) and the factorisations of `K + μ D`.
struct ShiftedTangent {
    pattern: Arc<SparsityPattern>,
    k: SymmetricMatrix,
    low_rank: Vec<LowRankTerm>,
    /// Positions of the diagonal entries in `k.values`.
    diag: Vec<usize>,
    /// The last positive definite (shifted) factorisation.
    solver: LdltSolver,
    /// The unshifted tangent's factorisation where it was indefinite.
    unshifted: LdltSolver,
}

impl ShiftedTangent {
    /// `x ← M⁻¹ x` with the factorisation held in `solver` (and the low-rank terms).
    fn solve(&self, x: &mut [f64]) -> Result<(), LinalgError> {
        if self.low_rank.is_empty() {
            self.solver.solve_in_place(x)
        } else {
            solve_low_rank_updated(&self.solver, &self.low_rank, x)
        }
    }

    /// Factorises `K + shift D / scale` (`base` = values of `K`) into `solver`; the number
    /// of its negative pivots, None if the factorisation failed.
    fn factorize_shifted(&mut self, base: &[f64], metric: &Metric, shift: f64) -> Option<usize> {
        let diag = &self.diag;
        for i in 0..diag.len() {
            self.k.values[diag[i]] = base[diag[i]] + shift * metric.d[i] / metric.scale;
        }
        if self.solver.factorize(&self.k.values).is_err() {
            None
        } else if self.low_rank.is_empty() {
            self.solver.inertia().map(|i| i.negative)
        } else {
            inertia_low_rank_updated(&self.solver, &self.low_rank)
                .ok()
                .map(|i| i.negative)
        }
    }
}

/// The shift metric `D = max(|diag K|, 1e-8 scale)` (fixed DOFs: `scale`), with `scale` the
/// mean `|diag K|` of the free DOFs.
struct Metric {
    d: Vec<f64>,
    scale: f64,
}

/// The shifted Newton iteration of [`minimize_energy`].
struct Minimizer<'a, P: Problem + ?Sized> {
    iterate: Iterate<'a, P>,
    tangent: ShiftedTangent,
    opts: &'a MinimizeOptions,
    fixed: Option<Vec<bool>>,
    /// Force tolerance `rtol · force_scale`.
    tol: f64,
    /// Shift the next fresh iteration starts its ladder from.
    mu: f64,
    max_mu: f64,
    factorizations: usize,
    negative_curvature_steps: usize,
    /// `solver` holds the positive definite shifted tangent of an earlier iterate that took a
    /// full step: its steps are descent directions, reused while they keep contracting.
    held: bool,
    pairs: Lbfgs,
    reused_in_a_row: usize,
    /// Whether the held factorisation is of the unshifted tangent (then its steps are
    /// corrected by the pairs; a shifted one damps them and keeps the plain reuse).
    held_unshifted: bool,
}

impl<'a, P: Problem + ?Sized> Minimizer<'a, P> {
    /// Sets up the solvers and evaluates the potential at the initial guess `u`.
    fn new(
        problem: &'a mut P,
        u: &'a mut [f64],
        lambda: f64,
        opts: &'a MinimizeOptions,
    ) -> Result<Self, SolveError> {
        let n = u.len();
        let pattern = problem.pattern();
        let mut solver = LdltSolver::new(&pattern)?;
        solver.set_parallel(false);
        let mut unshifted = LdltSolver::new(&pattern)?;
        unshifted.set_parallel(false);
        let k = SymmetricMatrix::zeros(pattern.clone());
        let diag: Vec<usize> = (0..n)
            .map(|i| pattern.position(i, i).expect("diagonal in the pattern"))
            .collect();
        let fixed: Option<Vec<bool>> = problem.fixed_dofs().map(<[bool]>::to_vec);
        let tol = opts.rtol * problem.force_scale().max(1e-300);
        let mut r = vec![0.0; n];
        let mut potential = Potential { problem, lambda };
        let Some(energy) = potential.at(u, &mut r) else {
            return Err(failure(
                0,
                lambda,
                f64::NAN,
                "the problem has no finite potential at the initial guess (energy minimisation needs one)"
                    .into(),
            ));
        };
        Ok(Self {
            iterate: Iterate {
                potential,
                u,
                energy,
                r,
                trial_r: vec![0.0; n],
            },
            tangent: ShiftedTangent {
                pattern,
                k,
                low_rank: Vec::new(),
                diag,
                solver,
                unshifted,
            },
            opts,
            fixed,
            tol,
            mu: 0.0,
            max_mu: 0.0,
            factorizations: 0,
            negative_curvature_steps: 0,
            held: false,
            pairs: Lbfgs::new(opts.memory),
            reused_in_a_row: 0,
            held_unshifted: false,
        })
    }

    fn fail(&self, iteration: usize, residual_norm: f64, reason: String) -> SolveError {
        failure(
            iteration,
            self.iterate.potential.lambda,
            residual_norm,
            reason,
        )
    }

    /// Iterates, with the held factorisation while it serves, else with a fresh shifted
    /// tangent, until a minimum or the iteration budget.
    fn run(mut self) -> Result<MinimizeReport, SolveError> {
        for it in 0..self.opts.max_iter {
            let rnorm = free_norm(&self.iterate.r, self.fixed.as_deref());
            log::trace!(
                "minimise: iteration {it}, residual {rnorm:.3e}, energy {:.9e}, held {}, \
                 shift {:.3e}, factorisations {}",
                self.iterate.energy,
                self.held,
                self.mu,
                self.factorizations
            );
            if self.held && rnorm > self.tol {
                self.reused_step(rnorm)?;
                continue;
            }
            if let Some(report) = self.fresh_iteration(it, rnorm)? {
                return Ok(report);
            }
        }
        let rnorm = free_norm(&self.iterate.r, self.fixed.as_deref());
        Err(self.fail(
            self.opts.max_iter,
            rnorm,
            format!(
                "energy minimisation did not converge in {} iterations",
                self.opts.max_iter
            ),
        ))
    }

    /// A step with the held factorisation (corrected by the L-BFGS pairs), kept held while
    /// its steps are full ones that contract (or, corrected, lower the potential; at most
    /// `max_reuse` in a row).
    fn reused_step(&mut self, rnorm: f64) -> Result<(), SolveError> {
        let opts = self.opts;
        let tangent = &self.tangent;
        let delta = self
            .pairs
            .direction(&self.iterate.r, |x| tangent.solve(x))?;
        let step = self.iterate.armijo(&delta, opts);
        self.held = false;
        if let Some((s, e)) = step {
            let fixed = self.fixed.as_deref();
            let contracted = free_norm(&self.iterate.trial_r, fixed) <= opts.reuse_rate * rnorm;
            // at the round-off floor of the potential only a fresh tangent can end
            let energy = self.iterate.energy;
            let fell = energy - e > ENERGY_ROUND_OFF * energy.abs().max(1e-300);
            let taken = self.iterate.advance(&delta, s);
            self.iterate.energy = e;
            self.reused_in_a_row += 1;
            self.held = s == 1.0
                && if opts.memory > 0 && self.held_unshifted {
                    self.pairs.push(taken.0, taken.1);
                    fell && self.reused_in_a_row < opts.max_reuse
                } else {
                    contracted
                };
        }
        Ok(())
    }

    /// Assembles the tangent at the iterate and its shift metric.
    fn assemble(&mut self, it: usize, rnorm: f64) -> Result<Metric, SolveError> {
        let t = &mut self.tangent;
        t.k.values.iter_mut().for_each(|v| *v = 0.0);
        t.low_rank.clear();
        let it_state = &mut self.iterate;
        let lambda = it_state.potential.lambda;
        it_state
            .potential
            .problem
            .tangent(it_state.u, lambda, &mut t.k.values, &mut t.low_rank)
            .map_err(|e| failure(it, lambda, rnorm, format!("tangent: {e}")))?;
        let is_free = |i: usize| self.fixed.as_ref().is_none_or(|f| !f[i]);
        let n = t.diag.len();
        let scale = {
            let (s, c) = (0..n)
                .filter(|&i| is_free(i))
                .fold((0.0, 0usize), |(s, c), i| {
                    (s + t.k.values[t.diag[i]].abs(), c + 1)
                });
            if c > 0 && s > 0.0 {
                s / c as f64
            } else {
                1.0
            }
        };
        // Fixed DOFs (identity rows, zero residual) take the same shift as an average free
        // DOF, so a large shift does not make their unit pivots look singular.
        let d: Vec<f64> = (0..n)
            .map(|i| {
                if is_free(i) {
                    t.k.values[t.diag[i]].abs().max(1e-8 * scale)
                } else {
                    scale
                }
            })
            .collect();
        Ok(Metric { d, scale })
    }

    /// The smallest shift of the ladder `{start, μ0, 4 μ0, 16 μ0, ...}` (`start` 0 at an
    /// equilibrium, where only the unshifted tangent tells whether it is a minimum) whose
    /// factorisation is positive definite. Returns it and the negative pivots of the unshifted
    /// tangent where it factorised indefinite (its factorisation then kept in `unshifted` for
    /// the negative-curvature estimate).
    fn shift_ladder(
        &mut self,
        it: usize,
        rnorm: f64,
        base: &[f64],
        metric: &Metric,
        mu0: f64,
    ) -> Result<(f64, usize), SolveError> {
        let mut shift = if rnorm <= self.tol { 0.0 } else { self.mu };
        let mut negative_pivots = 0;
        loop {
            self.factorizations += 1;
            let negative = self.tangent.factorize_shifted(base, metric, shift);
            if negative == Some(0) {
                return Ok((shift, negative_pivots));
            }
            if let Some(count) = negative.filter(|_| shift == 0.0) {
                negative_pivots = count;
                let t = &mut self.tangent;
                std::mem::swap(&mut t.solver, &mut t.unshifted);
            }
            shift = if shift == 0.0 { mu0 } else { 4.0 * shift };
            if shift > 1e12 * metric.scale {
                return Err(self.fail(
                    it,
                    rnorm,
                    "no diagonal shift made the tangent positive definite".into(),
                ));
            }
        }
    }
}

impl<P: Problem + ?Sized> Minimizer<'_, P> {
    /// An iteration with a fresh tangent: the shift ladder, then the escape from a saddle,
    /// the minimum test, or the shifted Newton step with its line search (and a search along
    /// negative curvature where the tangent is indefinite). Returns the report at a minimum.
    fn fresh_iteration(
        &mut self,
        it: usize,
        rnorm: f64,
    ) -> Result<Option<MinimizeReport>, SolveError> {
        let opts = self.opts;
        self.pairs.clear();
        self.reused_in_a_row = 0;
        let metric = self.assemble(it, rnorm)?;
        let scale = metric.scale;
        let mu0 = opts.initial_shift * scale;
        let base = self.tangent.k.values.clone();
        let (shift, negative_pivots) = self.shift_ladder(it, rnorm, &base, &metric, mu0)?;
        self.max_mu = self.max_mu.max(shift / scale);
        let negative_curvature = opts.negative_curvature && negative_pivots > 0;
        let unshifted_k = SymmetricMatrix {
            pattern: self.tangent.pattern.clone(),
            values: base,
        };
        let tangent = IndefiniteTangent {
            matrix: &unshifted_k,
            solver: &self.tangent.unshifted,
            low_rank: &self.tangent.low_rank,
            metric: &metric.d,
            fixed: self.fixed.as_deref(),
            negative_pivots,
        };
        if rnorm <= self.tol && shift > 0.0 {
            // An equilibrium with negative pivots: a saddle, left along its unstable mode.
            if negative_curvature && self.iterate.escape(&tangent, 0.0) {
                self.negative_curvature_steps += 1;
                self.mu = shift;
                return Ok(None);
            }
            return Err(self.fail(
                it,
                rnorm,
                "converged to an equilibrium that is not a minimum (negative pivots)".into(),
            ));
        }
        let mut delta: Vec<f64> = self.iterate.r.iter().map(|v| -v).collect();
        let solved = self.tangent.solve(&mut delta);
        // A minimum: the unshifted tangent is positive definite and either the residual is
        // within the tolerance, or the Newton step is below the round-off of the state (the
        // residual at its floor: a load far smaller than the internal forces, e.g.
        // self-weight alone, puts that floor above rtol times the force scale).
        let u = &*self.iterate.u;
        let below_round_off =
            solved.is_ok() && dot(&delta, &delta).sqrt() <= ROUND_OFF_STEP * dot(u, u).sqrt();
        if shift == 0.0 && (rnorm <= self.tol || below_round_off) {
            return Ok(Some(self.minimum(it, rnorm, &delta, solved.is_ok())));
        }
        solved?;
        let step = self.iterate.armijo(&delta, opts);
        let accepted = step.is_some();
        let s = match step {
            Some((s, e)) => {
                let taken = self.iterate.advance(&delta, s);
                if shift == 0.0 {
                    self.pairs.push(taken.0, taken.1);
                }
                self.iterate.energy = e;
                s
            }
            None => 0.5f64.powi(opts.max_backtracks as i32 + 1),
        };
        self.held = accepted && s == 1.0 && opts.reuse_rate > 0.0;
        self.held_unshifted = shift == 0.0;
        let step_length = s * dot(&delta, &delta).sqrt();
        if negative_curvature && self.iterate.escape(&tangent, step_length) {
            self.negative_curvature_steps += 1;
            self.mu = shift;
            self.held = false;
            return Ok(None);
        }
        self.mu = next_shift(shift, mu0, accepted, s);
        Ok(None)
    }

    /// The report at a minimum reached at iteration `it`; the Newton step `delta` there
    /// (if `solved`) polishes a minimum reached by the linearly converging reused steps and
    /// is kept if it lowers the residual.
    fn minimum(&mut self, it: usize, rnorm: f64, delta: &[f64], solved: bool) -> MinimizeReport {
        let mut rnorm = rnorm;
        let iterate = &mut self.iterate;
        if solved {
            let (potential, trial_r) = (&mut iterate.potential, &mut iterate.trial_r);
            take_if_lower(
                iterate.u,
                delta,
                (&mut iterate.energy, &mut rnorm),
                self.fixed.as_deref(),
                |x| potential.at(x, trial_r).map(|e| (e, trial_r.clone())),
            );
        }
        MinimizeReport {
            iterations: it,
            factorizations: self.factorizations,
            energy: iterate.energy,
            residual_norm: rnorm,
            max_relative_shift: self.max_mu,
            negative_curvature_steps: self.negative_curvature_steps,
        }
    }
}

/// The shift the next fresh iteration starts from: after a full step `shift / 4` (0 below
/// `μ0`: Newton's quadratic convergence returns near a minimum), after a shorter accepted
/// step `shift`, after a failed search `4 max(shift, μ0)`.
fn next_shift(shift: f64, mu0: f64, accepted: bool, s: f64) -> f64 {
    if accepted && s == 1.0 {
        if shift / 4.0 < mu0 {
            0.0
        } else {
            shift / 4.0
        }
    } else if accepted {
        shift
    } else {
        4.0 * shift.max(mu0)
    }
}
