//! Overdamped snap: the gradient flow `M u̇ = −r(u, λ)` at a fixed load, from a state that is
//! no longer an equilibrium (a limit point just passed) to the stable state it comes to rest
//! in.
//!
//! Why: past a limit point several stable states can lie below the start, and which one an
//! energy minimisation reaches depends on its steps (shifts, line searches, reuse): on a
//! three-dome fin, lowering the minimiser's shift by 2 instead of 4 after a full step gave
//! another certified stable shape. The flow's path depends only on the metric `M` and
//! converges as its step tolerance goes to zero; so does its landing (away from the basins'
//! boundaries). With `M` the lumped mass it is the snap of a structure whose motion is
//! resisted by mass-proportional damping, in the limit where that damping dominates inertia.
//! Only the ratios of `M` matter: a common factor rescales time, not the path.
//!
//! Implicit Euler: a step of size `τ` from `u_n` solves `M (z − u_n)/τ + r(z, λ) = 0`, the
//! stationarity of the proximal potential `Φ(z) = Π(z, λ) + (z − u_n)ᵀ M (z − u_n) / (2τ)`, by Newton
//! with the matrix `K(z) + M/τ` (chord corrections on one factorisation while they contract
//! by 4). The step is rejected and `τ` halved where that matrix has a negative pivot (`Φ`
//! is then not locally convex and Newton could leave the flow), where Newton does not
//! converge, or where `Φ(z) > Π(u_n)`. The local error estimate is `½ |z − z_pred|_M`, with
//! the predictor `z_pred = u_n + τ v_n` extrapolating the last velocity (`v_n = −M⁻¹ r(u_n)`
//! for an implicit Euler step, so the predictor is the explicit Euler step), so that the
//! difference is `τ² ü` to leading order and half of it the implicit Euler local error
//! `τ² ü / 2`; a step whose estimate exceeds
//! the tolerance is rejected, and `τ` is scaled by `0.8 √(tol / err)`, within [0.2, 2]. A
//! fresh Newton correction longer than twice the one before counts as divergence. After a
//! rejection the next accepted step does not grow `τ`; where the controller asks for a
//! scaling within [0.85, 1.6], `τ` stays, and the next step starts its chord corrections on
//! the held factorisation of `K + M/τ` (refactorised at once where they do not contract).
//! `|x|_M = √(Σ M_i x_i² / Σ M_i)` over the free DOFs: a mass-weighted RMS of the
//! displacement components, in the problem's length unit.
//!
//! Rest: where `‖r_free‖ ≤ rest_rtol · force_scale`, the unshifted tangent is factorised, and
//! the flow has come to rest when it is positive definite, its Newton step `δ` is shorter than
//! the tolerance, and that step contracts the residual tenfold (`|r(u − δ)| ≤ 0.1 |r(u)|`, the
//! quadratic convergence of Newton on a minimum). Near the ghost of a fold the residual is
//! small and the Newton step can be short as well, but Newton there only halves the residual
//! (`r ≈ −(a s² + ε)` in the fold's coordinate `s`), so the ghost is not taken for rest. The
//! caller polishes the minimum ([`crate::minimize_energy`]) and certifies it.

use std::sync::Arc;

use crate::error::SolveError;
use crate::problem::{free_norm, Problem, Tangent};

/// Settings of [`flow_to_rest`].
#[derive(Debug, Clone, PartialEq)]
pub struct FlowOptions {
    /// The diagonal metric `M` (lumped mass per DOF; > 0 on the free DOFs).
    pub metric: Arc<Vec<f64>>,
    /// Local error per step, `|·|_M` (length unit of the problem).
    pub tolerance: f64,
    /// Largest number of accepted and rejected steps (default 2000).
    pub max_steps: usize,
    /// Newton corrections per step (default 8).
    pub newton_max_iter: usize,
    /// Residual, relative to the problem's force scale, below which rest is tested (default
    /// 1e-3).
    pub rest_rtol: f64,
}

impl FlowOptions {
    /// The flow in the metric `metric` with the local error `tolerance`, the other settings at
    /// their defaults.
    pub fn new(metric: Vec<f64>, tolerance: f64) -> Self {
        FlowOptions {
            metric: Arc::new(metric),
            tolerance,
            max_steps: 2000,
            newton_max_iter: 8,
            rest_rtol: 1e-3,
        }
    }
}

/// What [`flow_to_rest`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowReport {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Newton corrections, rejected steps included.
    pub iterations: usize,
    /// Numeric factorisations (rest tests included).
    pub factorizations: usize,
    /// `|u_rest − u_start|_M`.
    pub travel: f64,
    /// Potential at rest.
    pub energy: f64,
}

/// Why a step was not taken.
enum Rejection {
    /// `K + M/τ` has a negative pivot or could not be factorised.
    NotConvex,
    /// Newton did not converge or the potential could not be evaluated.
    NoSolution(String),
    /// `Φ(z) > Π(u_n)`.
    EnergyRose,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::NotConvex => write!(f, "K + M/τ is not positive definite"),
            Rejection::NoSolution(why) => write!(f, "{why}"),
            Rejection::EnergyRose => write!(f, "the proximal potential rose"),
        }
    }
}

/// An accepted implicit Euler solution.
struct StepEnd {
    z: Vec<f64>,
    energy: f64,
    r: Vec<f64>,
}

struct Flow<'a, P: Problem + ?Sized> {
    problem: &'a mut P,
    lambda: f64,
    opts: &'a FlowOptions,
    /// `M_i` on free DOFs, 0 on fixed ones.
    m: Vec<f64>,
    m_sum: f64,
    /// `‖r_free‖` of a converged equilibrium, `1e-8 · force_scale` (as [`crate::MinimizeOptions`]).
    converged_residual: f64,
    diag_pos: Vec<usize>,
    tangent: Tangent,
    /// `τ` of the positive definite `K + M/τ` the tangent holds (of an earlier iterate),
    /// reused by the next step of the same `τ`.
    held_tau: Option<f64>,
    fixed: Option<Vec<bool>>,
    report: FlowReport,
}

fn failure(lambda: f64, report: &FlowReport, residual_norm: f64, reason: String) -> SolveError {
    SolveError::NotConverged {
        step: None,
        iteration: report.steps + report.rejected,
        lambda,
        residual_norm,
        reason: format!("overdamped snap: {reason}"),
    }
}

impl<'a, P: Problem + ?Sized> Flow<'a, P> {
    fn new(problem: &'a mut P, lambda: f64, opts: &'a FlowOptions) -> Result<Self, String> {
        let n = problem.num_dofs();
        if opts.metric.len() != n {
            return Err(format!(
                "the metric has {} entries for {n} unknowns",
                opts.metric.len()
            ));
        }
        if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
            return Err(format!(
                "tolerance {} is not finite and > 0",
                opts.tolerance
            ));
        }
        let fixed: Option<Vec<bool>> = problem.fixed_dofs().map(<[bool]>::to_vec);
        let is_fixed = |i: usize| fixed.as_ref().is_some_and(|f| f[i]);
        let m: Vec<f64> = (0..n)
            .map(|i| if is_fixed(i) { 0.0 } else { opts.metric[i] })
            .collect();
        let valid = |v: f64| v.is_finite() && v > 0.0;
        if let Some(i) = (0..n).find(|&i| !is_fixed(i) && !valid(m[i])) {
            return Err(format!("metric entry {i} is {}, not finite and > 0", m[i]));
        }
        let problem_scale = problem.force_scale().max(1e-300);
        let pattern = problem.pattern();
        let diag_pos = (0..n)
            .map(|i| pattern.position(i, i).expect("diagonal in the pattern"))
            .collect();
        let tangent = Tangent::new(pattern).map_err(|e| e.to_string())?;
        let m_sum = m.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        Ok(Flow {
            problem,
            lambda,
            opts,
            m,
            m_sum,
            converged_residual: 1e-8 * problem_scale,
            diag_pos,
            tangent,
            held_tau: None,
            fixed,
            report: FlowReport {
                steps: 0,
                rejected: 0,
                iterations: 0,
                factorizations: 0,
                travel: 0.0,
                energy: f64::NAN,
            },
        })
    }

    /// `|x|_M`.
    fn m_norm(&self, x: &[f64]) -> f64 {
        (self.m.iter().zip(x).map(|(m, v)| m * v * v).sum::<f64>() / self.m_sum).sqrt()
    }

    /// The potential at `z` (residual into `r`).
    fn evaluate(&mut self, z: &[f64], r: &mut [f64]) -> Result<f64, String> {
        match self.problem.residual_only(z, self.lambda, r) {
            Ok(Some(e)) if e.is_finite() && r.iter().all(|v| v.is_finite()) => Ok(e),
            Ok(Some(_)) => Err("non-finite potential or residual".into()),
            Ok(None) => Err("the problem has no potential (the flow needs one)".into()),
            Err(e) => Err(e.to_string()),
        }
    }

    /// Factorises `K(z) + shift` (shift: `(position, M_i/τ)`); false where it is not positive
    /// definite.
    fn factorize(&mut self, z: &[f64], shift: &[(usize, f64)]) -> bool {
        self.report.factorizations += 1;
        if self
            .tangent
            .assemble_plus_diagonal(self.problem, z, self.lambda, shift)
            .is_err()
        {
            return false;
        }
        self.tangent.inertia().is_ok_and(|i| i.negative == 0)
    }

    /// Newton (chord while contracting) on `M (z − u_n)/τ + r(z) = 0` from `z`.
    fn solve_step(&mut self, u_n: &[f64], mut z: Vec<f64>, tau: f64) -> Result<StepEnd, Rejection> {
        let shift: Vec<(usize, f64)> = (0..u_n.len())
            .filter(|&i| self.m[i] > 0.0)
            .map(|i| (self.diag_pos[i], self.m[i] / tau))
            .collect();
        let mut r = vec![0.0; z.len()];
        let reused = self.held_tau == Some(tau);
        let (mut fresh, mut last) = (!reused, f64::INFINITY);
        for _ in 0..self.opts.newton_max_iter {
            self.report.iterations += 1;
            self.evaluate(&z, &mut r).map_err(Rejection::NoSolution)?;
            if fresh {
                self.held_tau = None;
                if !self.factorize(&z, &shift) {
                    return Err(Rejection::NotConvex);
                }
                self.held_tau = Some(tau);
            }
            let mut delta: Vec<f64> = (0..z.len())
                .map(|i| self.m[i] * (z[i] - u_n[i]) / tau + r[i])
                .collect();
            self.tangent
                .solve(&mut delta)
                .map_err(|e| Rejection::NoSolution(e.to_string()))?;
            z.iter_mut().zip(&delta).for_each(|(a, d)| *a -= d);
            let size = self.m_norm(&delta);
            if size <= 1e-3 * self.opts.tolerance {
                let energy = self.evaluate(&z, &mut r).map_err(Rejection::NoSolution)?;
                return Ok(StepEnd { z, energy, r });
            }
            if fresh && size > 2.0 * last {
                return Err(Rejection::NoSolution("Newton diverged".into()));
            }
            fresh = size > 0.25 * last;
            last = size;
        }
        Err(Rejection::NoSolution(format!(
            "Newton did not converge in {} corrections",
            self.opts.newton_max_iter
        )))
    }

    /// One implicit Euler step of size `τ` from `u_n` (potential `energy`) with the predictor.
    fn step(
        &mut self,
        u_n: &[f64],
        energy: f64,
        predictor: &[f64],
        tau: f64,
    ) -> Result<StepEnd, Rejection> {
        let end = self.solve_step(u_n, predictor.to_vec(), tau)?;
        let moved: f64 = (0..u_n.len())
            .map(|i| self.m[i] * (end.z[i] - u_n[i]).powi(2))
            .sum();
        let proximal = end.energy + moved / (2.0 * tau);
        if proximal > energy + 1e-11 * energy.abs().max(1e-300) {
            return Err(Rejection::EnergyRose);
        }
        Ok(end)
    }

    /// Whether `z` (residual `r`) has come to rest: the unshifted tangent is positive definite,
    /// its Newton step `δ` is shorter than the tolerance, and the residual at `z − δ` is below
    /// [`REST_CONTRACTION`] of the one at `z` (Newton converging quadratically on a minimum:
    /// near the ghost of a fold the step is short too, but the residual only halves) or below
    /// the minimiser's convergence test (where round-off stops the contraction).
    fn at_rest(&mut self, z: &[f64], r: &[f64]) -> bool {
        self.held_tau = None;
        if !self.factorize(z, &[]) {
            return false;
        }
        let mut newton = r.to_vec();
        if self.tangent.solve(&mut newton).is_err() || self.m_norm(&newton) > self.opts.tolerance {
            return false;
        }
        let next: Vec<f64> = z.iter().zip(&newton).map(|(a, d)| a - d).collect();
        let mut r_next = vec![0.0; z.len()];
        if self.evaluate(&next, &mut r_next).is_err() {
            return false;
        }
        let fixed = self.fixed.as_deref();
        let after = free_norm(&r_next, fixed);
        after <= REST_CONTRACTION * free_norm(r, fixed) || after <= self.converged_residual
    }
}

/// Residual ratio over the Newton step that the rest test asks for.
const REST_CONTRACTION: f64 = 0.1;

/// The step size `τ` and how it changes (see the module docs).
struct StepSize {
    tau: f64,
    floor: f64,
    /// The last attempt was rejected: the next accepted step does not grow `τ`.
    after_rejection: bool,
}

impl StepSize {
    fn new(tau: f64) -> Self {
        StepSize {
            tau,
            floor: tau * 1e-12,
            after_rejection: false,
        }
    }

    /// Scales `τ` after a step with error estimate `err` was accepted.
    fn accepted(&mut self, err: f64, tolerance: f64) {
        let factor = error_factor(err, tolerance);
        let most = if self.after_rejection { 1.0 } else { 2.0 };
        if !(KEEP_STEP.0..=KEEP_STEP.1).contains(&factor) {
            self.tau *= factor.clamp(0.2, most);
        }
        self.after_rejection = false;
    }

    /// Scales `τ` by `factor` after a rejection; false where it collapsed below the floor.
    fn rejected(&mut self, factor: f64) -> bool {
        self.tau *= factor;
        self.after_rejection = true;
        self.tau >= self.floor
    }
}

/// Scalings of `τ` the controller asks for that keep `τ` as it is, so that the next step
/// reuses the factorisation of `K + M/τ`.
const KEEP_STEP: (f64, f64) = (0.85, 1.6);

/// `0.8 √(tol / err)`: the step scaling that aims the next error at 0.64 of the tolerance.
fn error_factor(err: f64, tolerance: f64) -> f64 {
    0.8 * (tolerance / err.max(1e-300)).sqrt()
}

/// Where the flow is, beside its state: the potential, the residual and its free norm, and
/// the velocity of the last step.
struct Motion {
    energy: f64,
    r: Vec<f64>,
    rnorm: f64,
    velocity: Vec<f64>,
}

impl<P: Problem + ?Sized> Flow<'_, P> {
    /// One attempt of a step of `size.tau` from `u`: accepted (`u` and `motion` move on) or
    /// rejected (`size` cut); false where the step size collapsed.
    fn attempt(&mut self, u: &mut [f64], motion: &mut Motion, size: &mut StepSize) -> bool {
        let (tau, tolerance) = (size.tau, self.opts.tolerance);
        let predictor: Vec<f64> = u
            .iter()
            .zip(&motion.velocity)
            .map(|(a, v)| a + tau * v)
            .collect();
        let factor = match self.step(u, motion.energy, &predictor, tau) {
            Ok(end) => {
                let diff: Vec<f64> = end.z.iter().zip(&predictor).map(|(a, b)| a - b).collect();
                let err = 0.5 * self.m_norm(&diff);
                if err <= tolerance {
                    for ((v, z), a) in motion.velocity.iter_mut().zip(&end.z).zip(u.iter()) {
                        *v = (z - a) / tau;
                    }
                    u.copy_from_slice(&end.z);
                    (motion.energy, motion.r) = (end.energy, end.r);
                    motion.rnorm = free_norm(&motion.r, self.fixed.as_deref());
                    self.report.steps += 1;
                    log::trace!(
                        "overdamped snap: step {} of {tau:.3e}, error {err:.2e}, residual \
                         {:.3e}, energy {:.6e}",
                        self.report.steps,
                        motion.rnorm,
                        motion.energy
                    );
                    size.accepted(err, tolerance);
                    return true;
                }
                error_factor(err, tolerance).clamp(0.2, 1.0)
            }
            Err(rejection) => {
                log::trace!("overdamped snap: step of {tau:.3e} rejected: {rejection}");
                0.5
            }
        };
        self.report.rejected += 1;
        size.rejected(factor)
    }
}

/// Integrates the overdamped flow `M u̇ = −r(u, λ)` from `u` (overwritten with the state at
/// rest) until it comes to rest (see the module docs).
///
/// # Errors
/// [`SolveError::NotConverged`] where the options are invalid, the problem has no potential,
/// the step budget runs out or the step size collapses; `u` is then left at the last accepted
/// state.
pub fn flow_to_rest<P: Problem + ?Sized>(
    problem: &mut P,
    u: &mut [f64],
    lambda: f64,
    opts: &FlowOptions,
) -> Result<FlowReport, SolveError> {
    let start = u.to_vec();
    let force_tol = opts.rest_rtol * problem.force_scale().max(1e-300);
    let mut flow = Flow::new(problem, lambda, opts).map_err(|e| SolveError::NotConverged {
        step: None,
        iteration: 0,
        lambda,
        residual_norm: f64::NAN,
        reason: format!("overdamped snap: {e}"),
    })?;
    let fail = |flow: &Flow<'_, P>, rn: f64, why: String| failure(lambda, &flow.report, rn, why);
    let mut r = vec![0.0; u.len()];
    let energy = flow
        .evaluate(u, &mut r)
        .map_err(|e| fail(&flow, f64::NAN, e))?;
    let velocity: Vec<f64> = (0..u.len())
        .map(|i| {
            if flow.m[i] > 0.0 {
                -r[i] / flow.m[i]
            } else {
                0.0
            }
        })
        .collect();
    let speed = flow.m_norm(&velocity);
    let mut size = StepSize::new(if speed > 0.0 {
        opts.tolerance / speed
    } else {
        1.0
    });
    let rnorm = free_norm(&r, flow.fixed.as_deref());
    let mut motion = Motion {
        energy,
        r,
        rnorm,
        velocity,
    };
    let mut rest_test_below = f64::INFINITY;
    loop {
        if motion.rnorm <= force_tol && motion.rnorm < rest_test_below {
            if flow.at_rest(u, &motion.r) {
                flow.report.energy = motion.energy;
                let moved: Vec<f64> = u.iter().zip(&start).map(|(a, b)| a - b).collect();
                flow.report.travel = flow.m_norm(&moved);
                return Ok(flow.report);
            }
            log::trace!(
                "overdamped snap: not at rest at residual {:.3e}",
                motion.rnorm
            );
            rest_test_below = 0.1 * motion.rnorm;
        }
        if flow.report.steps + flow.report.rejected >= opts.max_steps {
            let why = format!("no rest within {} steps", opts.max_steps);
            return Err(fail(&flow, motion.rnorm, why));
        }
        if !flow.attempt(u, &mut motion, &mut size) {
            let why = format!("the step size collapsed to {:.3e}", size.tau);
            return Err(fail(&flow, motion.rnorm, why));
        }
    }
}
