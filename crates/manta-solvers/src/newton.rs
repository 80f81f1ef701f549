//! Newton–Raphson solver, plain (fixed `λ`) or bordered by a [`StepConstraint`].
//!
//! Each iteration solves `K a = -r` (and `K b = q` when bordered, unless the constraint is on
//! `λ` alone and already holds: then `δλ = 0`), forms
//! `δu = a + δλ b` with `δλ` from the constraint (see [`crate::constraint`]), optionally
//! scales the step by the line search of [`crate::line_search`] and updates `(u, λ)`.
//! With low-rank tangent terms the solves use the Sherman–Morrison–Woodbury update
//! (`manta_linalg::solve_low_rank_updated`).
//!
//! **Convergence** at an iterate requires all of
//!
//! * force: `‖r_free‖ ≤ rtol · max(force_scale, ‖λ q‖, 1e-300)` or `‖r_free‖ ≤ atol`, or the
//!   last correction was below round-off (`‖δu‖ ≤ increment_tol ‖u‖`), or the residual sits at
//!   its round-off floor (two fresh corrections in a row each reduced it by less than half and
//!   it is below `floor_tol` times the force reference);
//! * energy: `|δu_k · r_{k-1}| ≤ etol · |δu_1 · r_0|` for the last correction `k`, or the
//!   force test already held before that correction (absolute floor: the correction was a
//!   refinement of an equilibrium), or no correction was needed at all;
//! * constraint (bordered only): `|g| ≤ constraint_tol · max(‖∂g/∂u‖‖u‖ + |∂g/∂λ||λ|, 1e-300)`.
//!
//! **Tangent reuse** (option `tangent_reuse = Some(rate)`, modified Newton): a correction is
//! made with the factorisation already held (of an earlier iterate, or of the last converged
//! point, which a path step keeps for its inertia) instead of a fresh tangent. If that
//! correction does not reduce `‖r_free‖` it is discarded (it counts as an iteration) and redone
//! with a fresh tangent; if it reduces it by less than `rate` it is kept and the next
//! correction takes a fresh tangent. So an iteration costs a residual and one or two solves
//! while the held tangent contracts well, and the solve falls back to full Newton where it
//! does not (near limit points, after large steps). The converged point's inertia is always
//! that of a fresh factorisation there.
//!
//! **Secant correction** of the held factorisation (option `secant_memory`, with tangent
//! reuse): every accepted correction `s` made with the factorisation held, and its residual
//! change at fixed load `y = Δr + q Δλ`, update a limited-memory Broyden inverse
//! ([`crate::secant`]) that the next corrections use instead of `M⁻¹` alone, so that the soft
//! modes on which `M` is stale stop holding the residual up. The pairs are dropped whenever a
//! fresh tangent is factorised.
//!
//! **Failure** (returned as [`SolveError::NotConverged`], never a panic): residual growing by
//! more than `divergence_factor` over `max(‖r_0‖, force reference)`, non-finite values, factorisation
//! failure, a problem evaluation error that the line search cannot avoid, or `max_iter`
//! iterations. The caller's state is not modified unless the solve converges.

use manta_linalg::Inertia;

use crate::constraint::{ConstraintValue, StepConstraint};
use crate::error::{linalg_text, SolveError};
use crate::line_search::{line_search, LineSearchOptions, LineSearchResult};
use crate::problem::{dot, free_norm, norm, Problem, Tangent};
use crate::secant::BroydenInverse;

/// Newton settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Maximum number of corrections (default 30).
    pub max_iter: usize,
    /// Relative force tolerance (default 1e-8).
    pub rtol: f64,
    /// Relative energy tolerance (default 1e-16, relative to the first correction).
    pub etol: f64,
    /// Absolute force floor (default 0: purely relative).
    pub atol: f64,
    /// Relative constraint tolerance (default 1e-10).
    pub constraint_tol: f64,
    /// Divergence: residual growing by more than this factor over the initial residual
    /// (default 1e6).
    pub divergence_factor: f64,
    /// Round-off floor: a correction smaller than `increment_tol * ‖u‖` (and `|δλ| ≤
    /// increment_tol |λ|`) after the first iteration counts as converged in force, because
    /// the residual then sits at the floor set by cancelling internal forces (default 1e-10).
    pub increment_tol: f64,
    /// Line search settings.
    pub line_search: LineSearchOptions,
    /// Factorise the tangent at the converged point and report its inertia (default true).
    pub compute_inertia: bool,
    /// Reuse of the held factorisation (modified Newton), see the module docs: `Some(rate)`
    /// corrects with the tangent already factorised (at an earlier iterate or the last
    /// converged point) as long as each such correction shrinks the residual by the factor
    /// `rate` or better; `None` factorises a fresh tangent at every iterate (default
    /// `Some(0.25)`).
    pub tangent_reuse: Option<f64>,
    /// Report the inertia of the last tangent factorised afresh during this solve (at an
    /// iterate of the last correction cycle, as commercial codes report negative pivots)
    /// instead of factorising again at the converged point; a solve that factorised nothing
    /// still factorises at the converged point (default false). The converged point itself
    /// can then have another inertia (a saddle reached within the last cycle): certify the
    /// end states that matter with [`crate::stability_certificate`].
    pub inertia_from_last_factorization: bool,
    /// Fail once this many tangents have been factorised without convergence (default
    /// unbounded): a step that needs more is past a limit point, and each further attempt
    /// costs a factorisation.
    pub max_factorizations: usize,
    /// Round-off acceptance: a residual that two fresh corrections in a row reduced by less
    /// than half, and that is at most `floor_tol · max(force_scale, ‖λ q‖)`, is at the floor
    /// set by the cancellation of large internal forces and counts as converged (default 1e-6;
    /// 0 switches it off). A stiff membrane (E t = 6.3e5 N/mm on a slit annular plate) has a
    /// floor of about 5e-8 N, above `rtol` times its 1 N load.
    pub floor_tol: f64,
    /// Pairs of the Broyden correction of a held factorisation (see the module docs; default
    /// 0: corrections with the held factorisation alone). Used only with `tangent_reuse`.
    /// It pays where a held factorisation is stale on a few soft modes (a sheet of domes
    /// inflated step by step: on a row of five domes at mesh 1.6, 3x fewer rise points, 1.8x
    /// fewer factorisations, 1.5x less wall time); on the indentation of one dome it cost 4 %
    /// more factorisations.
    pub secant_memory: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iter: 30,
            rtol: 1e-8,
            etol: 1e-16,
            atol: 0.0,
            constraint_tol: 1e-10,
            divergence_factor: 1e6,
            increment_tol: 1e-10,
            line_search: LineSearchOptions::default(),
            compute_inertia: true,
            tangent_reuse: None,
            inertia_from_last_factorization: false,
            max_factorizations: usize::MAX,
            floor_tol: 1e-6,
            secant_memory: 0,
        }
    }
}

/// Result of a converged Newton solve.
#[derive(Debug, Clone)]
pub struct NewtonReport {
    /// Number of corrections performed (including corrections with a reused tangent that
    /// were discarded).
    pub iterations: usize,
    /// Tangents assembled and factorised for corrections (the converged point's inertia
    /// factorisation not included).
    pub factorizations: usize,
    /// `‖r_free‖` at the initial guess and after each correction.
    pub residual_history: Vec<f64>,
    /// `|δu_k · r_{k-1}|` of each correction.
    pub energy_history: Vec<f64>,
    /// Inertia of the full tangent `K + Σ c g gᵀ` at the converged point (None if
    /// `compute_inertia` is off or the converged tangent could not be factorised, e.g. exactly
    /// singular).
    pub inertia: Option<Inertia>,
    /// Whether any correction was scaled by the line search.
    pub line_search_used: bool,
    /// Converged load factor.
    pub lambda: f64,
    /// Final `‖r_free‖`.
    pub residual_norm: f64,
    /// Total potential at the converged point, if the problem provides one.
    pub energy: Option<f64>,
}

/// `[a b c]` in exponent notation, for trace messages.
fn exp_list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:.3e}")).collect();
    format!("[{}]", items.join(" "))
}

/// Newton solve from the initial guess `(u, λ)`, which is also the reference state
/// `(u0, λ0)` handed to the constraint. Without a constraint `λ` stays fixed.
/// On success `u` and `lambda` are overwritten with the converged state.
pub fn newton_solve<P: Problem + ?Sized>(
    problem: &mut P,
    u: &mut [f64],
    lambda: &mut f64,
    constraint: Option<&mut dyn StepConstraint<P>>,
    opts: &NewtonOptions,
) -> Result<NewtonReport, SolveError> {
    let u0 = u.to_vec();
    let l0 = *lambda;
    newton_corrector(problem, &u0, l0, u, lambda, constraint, opts)
}

/// Newton corrector: reference (last converged) state `(u0, λ0)` for the constraint and an
/// initial guess `(u, λ)` (e.g. a predictor). On success `u` and `lambda` are overwritten.
pub fn newton_corrector<P: Problem + ?Sized>(
    problem: &mut P,
    u0: &[f64],
    lambda0: f64,
    u: &mut [f64],
    lambda: &mut f64,
    constraint: Option<&mut dyn StepConstraint<P>>,
    opts: &NewtonOptions,
) -> Result<NewtonReport, SolveError> {
    let n = problem.num_dofs();
    for (what, len) in [("reference state", u0.len()), ("initial guess", u.len())] {
        if len != n {
            return Err(SolveError::NotConverged {
                step: None,
                iteration: 0,
                lambda: *lambda,
                residual_norm: f64::NAN,
                reason: format!("the {what} has {len} entries but the problem has {n} dofs"),
            });
        }
    }
    let mut tangent = Tangent::new(problem.pattern())?;
    let out = newton_core(
        problem,
        &mut tangent,
        u0,
        lambda0,
        u,
        *lambda,
        constraint,
        opts,
        None,
    )?;
    u.copy_from_slice(&out.u);
    *lambda = out.lambda;
    Ok(out.report)
}

/// Converged state of [`newton_core`]; the tangent passed in is left factorised at it when
/// `report.inertia` is `Some`.
pub(crate) struct NewtonOutcome {
    pub u: Vec<f64>,
    pub lambda: f64,
    pub q: Vec<f64>,
    pub report: NewtonReport,
    /// Whether the solve could reuse tangents (`tangent_reuse` set).
    pub reused_tangent: bool,
}

struct Eval {
    r: Vec<f64>,
    q: Vec<f64>,
    energy: Option<f64>,
}

fn not_converged(
    step: Option<usize>,
    iteration: usize,
    lambda: f64,
    residual_norm: f64,
    reason: String,
) -> SolveError {
    SolveError::NotConverged {
        step,
        iteration,
        lambda,
        residual_norm,
        reason,
    }
}

/// The (bordered) Newton iteration from `(u_init, λ_init)`, with the constraint's reference
/// state `(u0, λ0)`; the tangent passed in may hold a factorisation to reuse and is left as
/// [`NewtonOutcome`] says.
#[allow(clippy::too_many_arguments)]
pub(crate) fn newton_core<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    u0: &[f64],
    lambda0: f64,
    u_init: &[f64],
    lambda_init: f64,
    constraint: Option<&mut dyn StepConstraint<P>>,
    opts: &NewtonOptions,
    step: Option<usize>,
) -> Result<NewtonOutcome, SolveError> {
    let n = problem.num_dofs();
    let fixed: Option<Vec<bool>> = problem.fixed_dofs().map(|f| f.to_vec());
    let force_scale = problem.force_scale();
    let u = u_init.to_vec();
    let lambda = lambda_init;
    let mut r = vec![0.0; n];
    let mut q = vec![0.0; n];
    let energy = problem.residual(&u, lambda, &mut r, &mut q)?;
    if let Some(i) = r.iter().chain(q.iter()).position(|v| !v.is_finite()) {
        return Err(not_converged(
            step,
            0,
            lambda,
            f64::NAN,
            format!("the residual or load vector is not finite at the initial guess (entry {i})"),
        ));
    }
    let rnorm = free_norm(&r, fixed.as_deref());
    let secant_memory = if opts.tangent_reuse.is_some() {
        opts.secant_memory
    } else {
        0
    };
    let solve = NewtonSolve {
        problem,
        tangent,
        constraint,
        u0,
        lambda0,
        opts,
        step,
        fixed,
        force_scale,
        u,
        lambda,
        r,
        q,
        energy,
        rnorm,
        r0norm: rnorm,
        history: vec![rnorm],
        fresh_history: vec![false],
        energy_history: Vec::new(),
        e1: None,
        energy_ok: true, // no correction yet
        line_search_used: false,
        roundoff_floor: false,
        a: vec![0.0; n],
        b: vec![0.0; n],
        du: vec![0.0; n],
        factorizations: 0,
        refresh: false,
        secant: BroydenInverse::new(secant_memory),
    };
    solve.iterate()
}

/// A running Newton solve of [`newton_core`]: the problem, the current iterate and the
/// history the convergence tests look back on.
struct NewtonSolve<'a, 'c, P: Problem + ?Sized> {
    problem: &'a mut P,
    tangent: &'a mut Tangent,
    constraint: Option<&'a mut (dyn StepConstraint<P> + 'c)>,
    u0: &'a [f64],
    lambda0: f64,
    opts: &'a NewtonOptions,
    step: Option<usize>,
    fixed: Option<Vec<bool>>,
    force_scale: f64,
    u: Vec<f64>,
    lambda: f64,
    r: Vec<f64>,
    q: Vec<f64>,
    energy: Option<f64>,
    /// `‖r_free‖` at the iterate, and at the initial guess.
    rnorm: f64,
    r0norm: f64,
    history: Vec<f64>,
    /// Whether the correction that led to each history entry used a fresh tangent.
    fresh_history: Vec<bool>,
    energy_history: Vec<f64>,
    /// `|δu_1 · r_0|` of the first accepted correction.
    e1: Option<f64>,
    energy_ok: bool,
    line_search_used: bool,
    /// The last correction changed the state only at round-off level: the residual is at the
    /// floor set by cancellation of large internal forces and cannot drop further.
    roundoff_floor: bool,
    /// `a = -M⁻¹ r`, `b = M⁻¹ q` and the correction `δu = a + δλ b`.
    a: Vec<f64>,
    b: Vec<f64>,
    du: Vec<f64>,
    factorizations: usize,
    /// The held factorisation did not contract the last correction enough: refresh it.
    refresh: bool,
    secant: BroydenInverse,
}

/// The convergence tests at an iterate (see the module docs).
struct Tests {
    /// Force tolerance `rtol · max(force_scale, ‖λ q‖, 1e-300)`.
    force_tol: f64,
    force_ok: bool,
    constraint_ok: bool,
    /// The constraint at the iterate (bordered solves only).
    cval: Option<ConstraintValue>,
}

/// A correction `(δu, δλ)` (`δu` held in `NewtonSolve::du`).
struct Correction {
    dl: f64,
    /// `δu · r` at the iterate.
    phi0: f64,
    /// Made with the held factorisation (not a fresh tangent).
    reused: bool,
}

impl<P: Problem + ?Sized> NewtonSolve<'_, '_, P> {
    /// Tests the iterate, then corrects it, until convergence or failure.
    fn iterate(mut self) -> Result<NewtonOutcome, SolveError> {
        let opts = self.opts;
        for iter in 0..=opts.max_iter {
            let tests = self.tests(iter)?;
            if tests.force_ok && tests.constraint_ok && self.energy_ok {
                return Ok(self.converged(iter));
            }
            if iter == opts.max_iter {
                log::trace!(
                    "newton: not converged in {iter} corrections, {} factorisations, \
                     residuals {}",
                    self.factorizations,
                    exp_list(&self.history)
                );
                return Err(self.fail(
                    iter,
                    format!(
                        "maximum number of iterations ({}) reached without convergence",
                        opts.max_iter
                    ),
                ));
            }
            let reused = self.prepare_tangent(iter)?;
            let correction = self.correction(iter, &tests, reused)?;
            if let Some((ls, trial_rnorm)) = self.search(iter, &correction)? {
                self.accept(iter, &correction, ls, trial_rnorm, &tests)?;
            }
        }
        Err(self.fail(
            opts.max_iter,
            "maximum number of iterations reached without convergence".into(),
        ))
    }

    /// Failure at `iteration` with the current load factor and residual norm.
    fn fail(&self, iteration: usize, reason: String) -> SolveError {
        not_converged(self.step, iteration, self.lambda, self.rnorm, reason)
    }

    /// The force test (tolerance, round-off, residual floor) and the constraint test.
    fn tests(&mut self, iter: usize) -> Result<Tests, SolveError> {
        let opts = self.opts;
        let (rnorm, lambda) = (self.rnorm, self.lambda);
        let lq = lambda.abs() * norm(&self.q);
        let force_tol = opts.rtol * self.force_scale.max(lq).max(1e-300);
        let history = &self.history;
        let k = history.len();
        let at_floor = k >= 3
            && self.fresh_history[k - 1]
            && self.fresh_history[k - 2]
            && history[k - 1] > 0.5 * history[k - 2]
            && history[k - 2] > 0.5 * history[k - 3]
            && rnorm <= opts.floor_tol * self.force_scale.max(lq).max(1e-300);
        let force_ok = rnorm <= force_tol || rnorm <= opts.atol || self.roundoff_floor || at_floor;
        let cval: Option<ConstraintValue> = match self.constraint.as_deref_mut() {
            Some(c) => Some(
                c.evaluate(self.problem, &self.u, lambda, self.u0, self.lambda0)
                    .map_err(|e| {
                        not_converged(
                            self.step,
                            iter,
                            lambda,
                            rnorm,
                            format!("constraint evaluation failed: {e}"),
                        )
                    })?,
            ),
            None => None,
        };
        let constraint_ok = match &cval {
            None => true,
            Some(c) => {
                let scale = if c.d_du.is_empty() {
                    0.0
                } else {
                    norm(&c.d_du)
                } * norm(&self.u)
                    + c.d_dlambda.abs() * lambda.abs();
                c.value.is_finite() && c.value.abs() <= opts.constraint_tol * scale.max(1e-300)
            }
        };
        Ok(Tests {
            force_tol,
            force_ok,
            constraint_ok,
            cval,
        })
    }

    /// The converged state after `iter` corrections, with the inertia of the tangent there
    /// (or of the last one factorised, with `inertia_from_last_factorization`).
    fn converged(self, iter: usize) -> NewtonOutcome {
        let (opts, factorizations) = (self.opts, self.factorizations);
        log::trace!(
            "newton: converged in {iter} corrections, {factorizations} factorisations, \
             residuals {}",
            exp_list(&self.history)
        );
        let mut report = NewtonReport {
            iterations: iter,
            factorizations,
            residual_history: self.history,
            energy_history: self.energy_history,
            inertia: None,
            line_search_used: self.line_search_used,
            lambda: self.lambda,
            residual_norm: self.rnorm,
            energy: self.energy,
        };
        let tangent = self.tangent;
        if opts.compute_inertia {
            if opts.inertia_from_last_factorization && factorizations > 0 && tangent.is_factorized()
            {
                report.inertia = tangent.inertia().ok();
            } else {
                match tangent.assemble(self.problem, &self.u, self.lambda) {
                    Ok(()) => report.inertia = tangent.inertia().ok(),
                    Err(_) => tangent.invalidate(),
                }
            }
        } else {
            tangent.invalidate();
        }
        NewtonOutcome {
            u: self.u,
            lambda: self.lambda,
            q: self.q,
            report,
            reused_tangent: opts.tangent_reuse.is_some(),
        }
    }

    /// Whether the next correction reuses the held factorisation; otherwise assembles and
    /// factorises a fresh tangent (dropping the secant pairs), within `max_factorizations`.
    fn prepare_tangent(&mut self, iter: usize) -> Result<bool, SolveError> {
        let opts = self.opts;
        let reused = opts.tangent_reuse.is_some() && self.tangent.is_factorized() && !self.refresh;
        if !reused && self.factorizations >= opts.max_factorizations {
            return Err(self.fail(
                iter,
                format!(
                    "{} tangents factorised without convergence (the largest number allowed)",
                    self.factorizations
                ),
            ));
        }
        if !reused {
            self.secant.clear();
            if let Err(e) = self.tangent.assemble(self.problem, &self.u, self.lambda) {
                return Err(self.fail(iter, e.to_string()));
            }
            self.factorizations += 1;
        }
        Ok(reused)
    }

    /// The correction `δu = a + δλ b` (`a = -M⁻¹ r`, `b = M⁻¹ q`, `M⁻¹` with the secant
    /// pairs) with `δλ` from the constraint; `δλ = 0` without one.
    fn correction(
        &mut self,
        iter: usize,
        tests: &Tests,
        reused: bool,
    ) -> Result<Correction, SolveError> {
        let (step, lambda, rnorm) = (self.step, self.lambda, self.rnorm);
        let linear_failure = |e: manta_linalg::LinalgError| {
            not_converged(step, iter, lambda, rnorm, linalg_text(&e))
        };
        let tangent = &*self.tangent;
        // A constraint on λ alone (load control) fixes δλ = -g / (∂g/∂λ) without `K⁻¹q`,
        // which is then only needed where δλ ≠ 0 (mostly the first correction of a step).
        let cval = &tests.cval;
        let lambda_only = cval
            .as_ref()
            .is_some_and(|cv| cv.d_du.is_empty() && cv.d_dlambda != 0.0 && cv.value == 0.0);
        let bordered = !lambda_only && self.constraint.is_some() && cval.is_some();
        self.a.iter_mut().zip(&self.r).for_each(|(x, y)| *x = -y);
        if bordered {
            self.b.copy_from_slice(&self.q);
            let mut held_solve_pair = |a: &mut [f64], b: &mut [f64]| tangent.solve_pair(a, b);
            self.secant
                .apply_pair(&mut held_solve_pair, &mut self.a, &mut self.b)
                .map_err(linear_failure)?;
        } else {
            let mut held_solve = |v: &mut [f64]| tangent.solve(v);
            self.secant
                .apply(&mut held_solve, &mut self.a)
                .map_err(linear_failure)?;
        }
        let mut dl = 0.0;
        if let (true, Some(c), Some(cv)) = (bordered, self.constraint.as_deref_mut(), cval) {
            let (a, b) = (&self.a, &self.b);
            dl = match c.solve_increment(&self.u, lambda, self.u0, self.lambda0, a, b) {
                Some(d) => d,
                None => {
                    let denom = cv.du_dot(b) + cv.d_dlambda;
                    let num = cv.value + cv.du_dot(a);
                    let d = -num / denom;
                    if denom == 0.0 || !d.is_finite() {
                        return Err(self.fail(
                            iter,
                            "the step constraint is tangent to the equilibrium path (singular \
                             bordered system)"
                                .into(),
                        ));
                    }
                    d
                }
            };
            if !dl.is_finite() {
                return Err(self.fail(iter, "non-finite load correction".into()));
            }
            for i in 0..self.du.len() {
                self.du[i] = self.a[i] + dl * self.b[i];
            }
        } else {
            self.du.copy_from_slice(&self.a);
        }
        let phi0 = dot(&self.du, &self.r);
        Ok(Correction { dl, phi0, reused })
    }
}

impl<P: Problem + ?Sized> NewtonSolve<'_, '_, P> {
    /// The step length along the correction (full step, then line search) and `‖r_free‖`
    /// there. None where the correction is discarded: a held factorisation's correction that
    /// cannot be evaluated or does not reduce the residual (it is redone with a fresh
    /// tangent).
    fn search(
        &mut self,
        iter: usize,
        correction: &Correction,
    ) -> Result<Option<(LineSearchResult<Eval>, f64)>, SolveError> {
        let opts = self.opts;
        let (n, dl) = (self.r.len(), correction.dl);
        let (problem, u, du, lambda) = (&mut *self.problem, &self.u, &self.du, self.lambda);
        let mut trial = |s: f64| -> Option<(f64, Eval)> {
            let ut: Vec<f64> = u.iter().zip(du).map(|(x, d)| x + s * d).collect();
            let lt = lambda + s * dl;
            let mut rt = vec![0.0; n];
            let mut qt = vec![0.0; n];
            let en = problem.residual(&ut, lt, &mut rt, &mut qt).ok()?;
            if rt.iter().chain(qt.iter()).any(|v| !v.is_finite()) {
                return None;
            }
            Some((
                dot(du, &rt),
                Eval {
                    r: rt,
                    q: qt,
                    energy: en,
                },
            ))
        };
        let full = trial(1.0);
        let Some(ls) = line_search(correction.phi0, full, &opts.line_search, &mut trial) else {
            if correction.reused {
                self.refresh = true;
                return Ok(None);
            }
            return Err(self.fail(
                iter,
                "the residual could not be evaluated along the Newton step (problem error or \
                 non-finite values, also after step reduction)"
                    .into(),
            ));
        };
        let trial_rnorm = free_norm(&ls.payload.r, self.fixed.as_deref());
        if correction.reused {
            let rate = trial_rnorm / self.rnorm;
            let max_rate = opts.tangent_reuse.unwrap_or(0.0);
            // A correction with the held tangent that does not reduce the residual is
            // discarded and redone with a fresh tangent; one that reduces it too slowly is
            // kept, and the next correction gets a fresh tangent.
            // (a NaN rate counts as no reduction)
            self.refresh = !matches!(
                rate.partial_cmp(&max_rate),
                Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
            );
            if rate.partial_cmp(&1.0) != Some(std::cmp::Ordering::Less) {
                return Ok(None);
            }
        } else {
            self.refresh = false;
        }
        Ok(Some((ls, trial_rnorm)))
    }

    /// Moves the iterate by `s (δu, δλ)` to the line search's trial state, updates the
    /// secant pairs and the histories, and checks for divergence.
    fn accept(
        &mut self,
        iter: usize,
        correction: &Correction,
        ls: LineSearchResult<Eval>,
        trial_rnorm: f64,
        tests: &Tests,
    ) -> Result<(), SolveError> {
        let opts = self.opts;
        let (dl, n) = (correction.dl, self.r.len());
        let e_k = correction.phi0.abs();
        self.energy_history.push(e_k);
        let e_first = *self.e1.get_or_insert(e_k);
        self.line_search_used |= ls.used;
        for i in 0..n {
            self.u[i] += ls.s * self.du[i];
        }
        self.lambda += ls.s * dl;
        let step = ls.s * norm(&self.du);
        self.roundoff_floor = iter > 0
            && step <= opts.increment_tol * norm(&self.u).max(1e-300)
            && (ls.s * dl).abs() <= opts.increment_tol * self.lambda.abs().max(1e-300);
        if !self.secant.is_full() {
            // y = K s: the residual change with the load change's share `-q Δλ` taken out
            // (q at the midpoint, as q varies with u under follower loads)
            let s_taken: Vec<f64> = self.du.iter().map(|d| ls.s * d).collect();
            let (r, q) = (&self.r, &self.q);
            let y: Vec<f64> = (0..n)
                .map(|i| ls.payload.r[i] - r[i] + 0.5 * (q[i] + ls.payload.q[i]) * ls.s * dl)
                .collect();
            let tangent = &*self.tangent;
            let mut held_solve_pair = |a: &mut [f64], b: &mut [f64]| tangent.solve_pair(a, b);
            let updated = self.secant.update(&mut held_solve_pair, &s_taken, &y);
            if let Err(e) = updated {
                return Err(self.fail(iter, linalg_text(&e)));
            }
        }
        self.r = ls.payload.r;
        self.q = ls.payload.q;
        self.energy = ls.payload.energy;
        self.rnorm = trial_rnorm;
        self.history.push(trial_rnorm);
        self.fresh_history.push(!correction.reused);
        let rnorm = self.rnorm;
        if !rnorm.is_finite() {
            return Err(self.fail(iter + 1, "non-finite residual".into()));
        }
        if rnorm > opts.divergence_factor * self.r0norm.max(tests.force_tol / opts.rtol.max(1e-300))
        {
            return Err(self.fail(
                iter + 1,
                format!(
                    "divergence: the residual grew by more than a factor {:.0e}",
                    opts.divergence_factor
                ),
            ));
        }
        self.energy_ok = e_k <= opts.etol * e_first || tests.force_ok || e_k == 0.0;
        Ok(())
    }
}
