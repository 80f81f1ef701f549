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

use manta_linalg::{inertia_low_rank_updated, solve_low_rank_updated, LdltSolver, SymmetricMatrix};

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
    let pattern = problem.pattern();
    let mut solver = LdltSolver::new(&pattern)?;
    solver.set_parallel(false);
    let mut unshifted = LdltSolver::new(&pattern)?;
    unshifted.set_parallel(false);
    let mut k = SymmetricMatrix::zeros(pattern.clone());
    let diag: Vec<usize> = (0..n)
        .map(|i| pattern.position(i, i).expect("diagonal in the pattern"))
        .collect();
    let fixed: Option<Vec<bool>> = problem.fixed_dofs().map(<[bool]>::to_vec);
    let is_free = |i: usize| fixed.as_ref().is_none_or(|f| !f[i]);
    let tol = opts.rtol * problem.force_scale().max(1e-300);
    let mut r = vec![0.0; n];
    let mut q = vec![0.0; n];
    let mut evaluate = |problem: &mut P, x: &[f64], r: &mut [f64]| -> Option<f64> {
        match problem.residual(x, lambda, r, &mut q) {
            Ok(Some(e)) if e.is_finite() && r.iter().all(|v| v.is_finite()) => Some(e),
            _ => None,
        }
    };
    let Some(mut energy) = evaluate(problem, u, &mut r) else {
        return Err(failure(
            0,
            lambda,
            f64::NAN,
            "the problem has no finite potential at the initial guess (energy minimisation needs one)"
                .into(),
        ));
    };
    let mut mu = 0.0_f64;
    let mut max_mu: f64 = 0.0;
    let mut factorizations = 0;
    let mut negative_curvature_steps = 0;
    let mut low_rank = Vec::new();
    let mut trial_r = vec![0.0; n];
    // `solver` holds the positive definite shifted tangent of an earlier iterate that took a
    // full step: its steps are descent directions, reused while they keep contracting.
    let mut held = false;
    let mut pairs = Lbfgs::new(opts.memory);
    let mut reused_in_a_row = 0;
    // Whether the held factorisation is of the unshifted tangent (then its steps are corrected
    // by the pairs; a shifted one damps them and keeps the plain reuse).
    let mut held_unshifted = false;
    for it in 0..opts.max_iter {
        let rnorm = free_norm(&r, fixed.as_deref());
        log::trace!(
            "minimise: iteration {it}, residual {rnorm:.3e}, energy {energy:.9e}, held {held}, \
             shift {mu:.3e}, factorisations {factorizations}"
        );
        if held && rnorm > tol {
            let delta = pairs.direction(&r, |x| {
                if low_rank.is_empty() {
                    solver.solve_in_place(x)
                } else {
                    solve_low_rank_updated(&solver, &low_rank, x)
                }
            })?;
            let step = armijo_step(u, &delta, &r, energy, opts, &mut trial_r, &mut |x, rx| {
                evaluate(problem, x, rx)
            });
            held = false;
            if let Some((s, e)) = step {
                let contracted = free_norm(&trial_r, fixed.as_deref()) <= opts.reuse_rate * rnorm;
                // at the round-off floor of the potential only a fresh tangent can end
                let fell = energy - e > ENERGY_ROUND_OFF * energy.abs().max(1e-300);
                let taken = advance(u, &delta, s, &mut r, &mut trial_r);
                energy = e;
                reused_in_a_row += 1;
                held = s == 1.0
                    && if opts.memory > 0 && held_unshifted {
                        pairs.push(taken.0, taken.1);
                        fell && reused_in_a_row < opts.max_reuse
                    } else {
                        contracted
                    };
            }
            continue;
        }
        pairs.clear();
        reused_in_a_row = 0;
        k.values.iter_mut().for_each(|v| *v = 0.0);
        low_rank.clear();
        problem
            .tangent(u, lambda, &mut k.values, &mut low_rank)
            .map_err(|e| failure(it, lambda, rnorm, format!("tangent: {e}")))?;
        let scale = {
            let (s, c) = (0..n)
                .filter(|&i| is_free(i))
                .fold((0.0, 0usize), |(s, c), i| {
                    (s + k.values[diag[i]].abs(), c + 1)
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
                    k.values[diag[i]].abs().max(1e-8 * scale)
                } else {
                    scale
                }
            })
            .collect();
        let mu0 = opts.initial_shift * scale;
        // The smallest shift with a positive definite factorisation; at an equilibrium only the
        // unshifted tangent tells whether it is a minimum.
        let base = k.values.clone();
        let mut shift = if rnorm <= tol { 0.0 } else { mu };
        // Negative pivots of the unshifted tangent when it factorised indefinite (then its
        // factorisation is kept in `unshifted` for the negative-curvature estimate).
        let mut negative_pivots = 0;
        loop {
            for i in 0..n {
                k.values[diag[i]] = base[diag[i]] + shift * d[i] / scale;
            }
            factorizations += 1;
            let negative = if solver.factorize(&k.values).is_err() {
                None
            } else if low_rank.is_empty() {
                solver.inertia().map(|i| i.negative)
            } else {
                inertia_low_rank_updated(&solver, &low_rank)
                    .ok()
                    .map(|i| i.negative)
            };
            if negative == Some(0) {
                break;
            }
            if let Some(count) = negative.filter(|_| shift == 0.0) {
                negative_pivots = count;
                std::mem::swap(&mut solver, &mut unshifted);
            }
            shift = if shift == 0.0 { mu0 } else { 4.0 * shift };
            if shift > 1e12 * scale {
                return Err(failure(
                    it,
                    lambda,
                    rnorm,
                    "no diagonal shift made the tangent positive definite".into(),
                ));
            }
        }
        max_mu = max_mu.max(shift / scale);
        let negative_curvature = opts.negative_curvature && negative_pivots > 0;
        let unshifted_k = SymmetricMatrix {
            pattern: pattern.clone(),
            values: base,
        };
        let tangent = IndefiniteTangent {
            matrix: &unshifted_k,
            solver: &unshifted,
            low_rank: &low_rank,
            metric: &d,
            fixed: fixed.as_deref(),
            negative_pivots,
        };
        if rnorm <= tol && shift > 0.0 {
            // An equilibrium with negative pivots: a saddle, left along its unstable mode.
            if negative_curvature
                && escape(&tangent, u, &mut energy, &mut r, 0.0, &mut |x, rx| {
                    evaluate(problem, x, rx)
                })
            {
                negative_curvature_steps += 1;
                mu = shift;
                continue;
            }
            return Err(failure(
                it,
                lambda,
                rnorm,
                "converged to an equilibrium that is not a minimum (negative pivots)".into(),
            ));
        }
        let mut delta: Vec<f64> = r.iter().map(|v| -v).collect();
        let solved = if low_rank.is_empty() {
            solver.solve_in_place(&mut delta)
        } else {
            solve_low_rank_updated(&solver, &low_rank, &mut delta)
        };
        // A minimum: the unshifted tangent is positive definite and either the residual is
        // within the tolerance, or the Newton step is below the round-off of the state (the
        // residual at its floor: a load far smaller than the internal forces, e.g.
        // self-weight alone, puts that floor above rtol times the force scale). The Newton
        // step then polishes a minimum reached by the linearly converging reused steps (kept
        // if it lowers the residual).
        let below_round_off =
            solved.is_ok() && dot(&delta, &delta).sqrt() <= ROUND_OFF_STEP * dot(u, u).sqrt();
        if shift == 0.0 && (rnorm <= tol || below_round_off) {
            let mut rnorm = rnorm;
            if solved.is_ok() {
                take_if_lower(
                    u,
                    &delta,
                    (&mut energy, &mut rnorm),
                    fixed.as_deref(),
                    |x| evaluate(problem, x, &mut trial_r).map(|e| (e, trial_r.clone())),
                );
            }
            return Ok(MinimizeReport {
                iterations: it,
                factorizations,
                energy,
                residual_norm: rnorm,
                max_relative_shift: max_mu,
                negative_curvature_steps,
            });
        }
        solved?;
        let step = armijo_step(u, &delta, &r, energy, opts, &mut trial_r, &mut |x, rx| {
            evaluate(problem, x, rx)
        });
        let accepted = step.is_some();
        let s = match step {
            Some((s, e)) => {
                let taken = advance(u, &delta, s, &mut r, &mut trial_r);
                if shift == 0.0 {
                    pairs.push(taken.0, taken.1);
                }
                energy = e;
                s
            }
            None => 0.5f64.powi(opts.max_backtracks as i32 + 1),
        };
        held = accepted && s == 1.0 && opts.reuse_rate > 0.0;
        held_unshifted = shift == 0.0;
        let step_length = s * dot(&delta, &delta).sqrt();
        if negative_curvature
            && escape(
                &tangent,
                u,
                &mut energy,
                &mut r,
                step_length,
                &mut |x, rx| evaluate(problem, x, rx),
            )
        {
            negative_curvature_steps += 1;
            mu = shift;
            held = false;
            continue;
        }
        mu = if accepted && s == 1.0 {
            if shift / 4.0 < mu0 {
                0.0
            } else {
                shift / 4.0
            }
        } else if accepted {
            shift
        } else {
            4.0 * shift.max(mu0)
        };
    }
    let rnorm = free_norm(&r, fixed.as_deref());
    Err(failure(
        opts.max_iter,
        lambda,
        rnorm,
        format!(
            "energy minimisation did not converge in {} iterations",
            opts.max_iter
        ),
    ))
}
