//! The time-stepping driver: Newton on the step balance of the chosen [`Scheme`], effective
//! tangent `c_K K + c_M M + c_C C` factorised with [`LdltSolver`] (symbolic analysis once),
//! step-size control, and the energy audit after every accepted step.
//!
//! Non-convergence at the minimum step ends the run with [`DynamicResult::failure`] set; the
//! result keeps the last converged state.

use manta_linalg::{solve_low_rank_updated, LdltSolver, LowRankTerm, SymmetricMatrix};
use manta_model::{ShellModel, StructuralModel};
use manta_solvers::{BroydenSteps, Problem, ProblemError};
use serde::{Deserialize, Serialize};

use crate::adaptive::{local_error, AdaptiveOptions};
use crate::damping::{Damping, Rayleigh};
use crate::energy::{EnergyAudit, EnergyRecord};
use crate::error::{check_positive, DynamicsError};
use crate::loading::Loading;
use crate::mass::{Mass, MassSolver};
use crate::scheme::{Coefficients, Scheme};
use crate::settle::Settle;
use crate::viscous::{shell_kelvin_voigt, ViscousForce, ViscousSum};

/// A [`Problem`] that can split its potential into strain energy and load potential (for the
/// energy audit). The default gives no split (`U = Π`).
pub trait DynamicProblem: Problem {
    /// The strain energy (mJ) of `(u, lambda)` for the audit, if the problem can tell it (a
    /// structural model's [`StructuralModel::total_strain_energy`]).
    fn strain_energy_of(&self, _u: &[f64], _lambda: f64) -> Option<f64> {
        None
    }

    /// The potential `Π(u, λ)` alone, where the problem has a cheaper way to it than its
    /// residual (the energy audit needs it two or three times a step, the energy-consistent
    /// scheme at every iteration). It must be the residual's `Π` to round-off: the
    /// energy-consistent scheme's step equation uses it beside the residual. Default: `None`,
    /// the potential comes with the residual.
    fn potential_of(&self, _u: &[f64], _lambda: f64) -> Option<Result<f64, ProblemError>> {
        None
    }

    /// The Kelvin–Voigt viscosity of the problem's material with relaxation time `tau` (s),
    /// used when `DynamicOptions::viscous_tau > 0`. Default: not available (an error).
    fn kelvin_voigt(&self, tau: f64) -> Result<Box<dyn ViscousForce<Self>>, DynamicsError> {
        Err(DynamicsError::invalid(
            "viscous tau",
            tau,
            "0 (this problem has no viscous material model)",
        ))
    }
}

impl DynamicProblem for ShellModel {
    fn strain_energy_of(&self, u: &[f64], lambda: f64) -> Option<f64> {
        self.total_strain_energy(u, lambda).ok()
    }

    fn potential_of(&self, u: &[f64], lambda: f64) -> Option<Result<f64, ProblemError>> {
        Some(self.potential(u, lambda))
    }

    fn kelvin_voigt(&self, tau: f64) -> Result<Box<dyn ViscousForce<Self>>, DynamicsError> {
        shell_kelvin_voigt(self, tau)
    }
}

/// Options of a dynamic analysis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicOptions {
    pub scheme: Scheme,
    pub rayleigh: Rayleigh,
    /// Relaxation time `tau` (s) of the Kelvin–Voigt viscous material (objective; modal ratio
    /// `zeta = tau omega / 2` about an unstressed state); 0: none. See [`crate::viscous`].
    pub viscous_tau: f64,
    /// End time (s).
    pub end_time: f64,
    /// Initial (and, without `adaptive`, fixed) time step (s).
    pub step: f64,
    pub adaptive: Option<AdaptiveOptions>,
    /// Smallest step a divergence cut may reach (s).
    pub min_step: f64,
    pub max_steps: usize,
    pub newton_max_iter: usize,
    /// Relative force tolerance of the step balance.
    pub newton_tolerance: f64,
    /// Reuse of the effective-tangent factorisation (modified Newton across iterations and
    /// steps): `Some(rate)` keeps the last factorisation while each correction made with it
    /// shrinks the step residual by `rate` or better; a correction that does not shrink it is
    /// undone and redone with a fresh factorisation. `None`: a fresh factorisation for every
    /// correction.
    pub tangent_reuse: Option<f64>,
    /// Broyden steps kept on the held factorisation within one time step
    /// ([`manta_solvers::broyden`]): corrections made with a stale factorisation converge
    /// superlinearly instead of at its linear rate. 0 or 1: plain modified Newton (the first
    /// step of a sequence is the factorisation's own).
    pub broyden_memory: usize,
    /// With adaptive steps of the alpha family, a step's iteration also ends when it has
    /// settled (module `settle`): its estimated remaining displacement error is at most this
    /// fraction of the adaptive tolerance, its last correction reduced the step residual, and
    /// its imbalance does at most 1e-6 of the step's work. 0: the iteration ends as without
    /// it (the force test `newton_tolerance`, negligible or stagnating corrections). The
    /// energy-consistent scheme never settles: its energy identity holds at the solution only.
    pub newton_settle: f64,
}

impl Default for DynamicOptions {
    fn default() -> Self {
        DynamicOptions {
            scheme: Scheme::default(),
            rayleigh: Rayleigh::default(),
            viscous_tau: 0.0,
            end_time: 1.0,
            step: 1e-3,
            adaptive: None,
            min_step: 1e-12,
            max_steps: 1_000_000,
            newton_max_iter: 25,
            newton_tolerance: 1e-9,
            tangent_reuse: Some(0.5),
            broyden_memory: 8,
            newton_settle: 0.01,
        }
    }
}

impl DynamicOptions {
    pub fn validate(&self) -> Result<(), DynamicsError> {
        self.scheme.validate()?;
        self.rayleigh.validate()?;
        if !(self.viscous_tau.is_finite() && self.viscous_tau >= 0.0) {
            return Err(DynamicsError::invalid(
                "viscous tau",
                self.viscous_tau,
                "a finite value >= 0 s",
            ));
        }
        check_positive("end time", self.end_time, "s")?;
        check_positive("time step", self.step, "s")?;
        check_positive("min step", self.min_step, "s")?;
        if let Some(a) = &self.adaptive {
            a.validate()?;
        }
        if self.newton_max_iter == 0 {
            return Err(DynamicsError::invalid("newton max iterations", 0, ">= 1"));
        }
        if let Some(rate) = self.tangent_reuse {
            if !(rate > 0.0 && rate < 1.0) {
                return Err(DynamicsError::invalid(
                    "tangent reuse rate",
                    rate,
                    "0 < rate < 1",
                ));
            }
        }
        if !(self.newton_settle >= 0.0 && self.newton_settle < 1.0) {
            return Err(DynamicsError::invalid(
                "newton settle fraction",
                self.newton_settle,
                "0 <= fraction < 1 (of the adaptive tolerance)",
            ));
        }
        if !(self.newton_tolerance > 0.0 && self.newton_tolerance < 1.0) {
            return Err(DynamicsError::invalid(
                "newton tolerance",
                self.newton_tolerance,
                "0 < tol < 1",
            ));
        }
        Ok(())
    }
}

/// What the observer sees after every accepted step (and once for the initial state, with
/// `step = 0`).
pub struct StepRecord<'a> {
    pub step: usize,
    pub time: f64,
    pub dt: f64,
    pub lambda: f64,
    pub u: &'a [f64],
    pub v: &'a [f64],
    pub a: &'a [f64],
    pub energy: EnergyRecord,
    pub iterations: usize,
    /// Local error ratio of the step (`err / tolerance`; 0 without adaptive control).
    pub error_ratio: f64,
}

/// Observer verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Observation {
    Continue,
    Stop,
}

/// Outcome of [`integrate`].
#[derive(Debug)]
pub struct DynamicResult {
    pub time: f64,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    /// Accepted steps.
    pub steps: usize,
    /// Steps rejected by the error estimate.
    pub rejected: usize,
    /// Steps cut after a Newton divergence.
    pub cuts: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    pub audit: EnergyAudit,
    /// Part of `audit.current.dissipated` due to the viscous material (mJ).
    pub viscous_dissipated: f64,
    /// True when the observer stopped the run.
    pub stopped: bool,
    /// Why the run ended early (the state above is the last converged one).
    pub failure: Option<DynamicsError>,
}

/// The share of a step's work that a settled iteration's imbalance may leave out of the
/// step's energy identity ([`balanced_along`]).
const SETTLED_ENERGY_TOLERANCE: f64 = 1e-6;

/// Whether the step balance `rr` (free DOFs) leaves the step's energy identity out by at most
/// [`SETTLED_ENERGY_TOLERANCE`] of the work its forces do along the step's increment `d`:
/// `|rr · d| <= ε Σ_f |f · d|` over the inertial, damping, viscous and internal-minus-external
/// forces. The settled test bounds the displacement error only; where steps are short the
/// inertia `M / (β h²)` turns a small displacement error into a large force, and this is what
/// the energy audit would see (`rr · d` per step).
fn balanced_along(d: &[f64], rr: &[f64], forces: [&[f64]; 4], fixed: &[bool]) -> bool {
    let along = |f: &[f64]| {
        f.iter()
            .zip(d)
            .zip(fixed)
            .filter(|(_, &x)| !x)
            .map(|((a, b), _)| a * b)
            .sum::<f64>()
    };
    let work: f64 = forces.iter().map(|f| along(f).abs()).sum();
    along(rr).abs() <= SETTLED_ENERGY_TOLERANCE * work
}

/// `κ · tol` of the settled test (mm): without adaptive steps there is no tolerance to be a
/// fraction of, and only the force test ends an iteration.
fn settle_bound(opts: &DynamicOptions) -> f64 {
    opts.adaptive
        .map(|a| opts.newton_settle * a.tolerance)
        .unwrap_or(0.0)
}

struct Context<'a, P: ?Sized, L: ?Sized> {
    problem: &'a mut P,
    loading: &'a L,
    mass: &'a Mass,
    damping: Damping,
    viscous: Option<Box<dyn ViscousForce<P>>>,
    fixed: Vec<bool>,
    matrix: SymmetricMatrix,
    solver: LdltSolver,
    low_rank: Vec<LowRankTerm>,
    force_scale: f64,
    iterations: usize,
    factorizations: usize,
    /// Largest residual ratio a correction with the held factorisation may leave.
    reuse_rate: Option<f64>,
    /// The solver holds an effective-tangent factorisation (of an earlier iterate or step).
    held: bool,
    /// The held factorisation contracted badly: factorise afresh at the next correction.
    refresh: bool,
    /// Broyden steps on the held factorisation in the current time step.
    broyden: BroydenSteps,
}

/// What one Newton correction of a step did.
struct Correction {
    step: Vec<f64>,
    /// Made with the held factorisation (not a fresh one).
    reused: bool,
}

/// What became of the last Newton correction ([`Context::judge_last`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LastCorrection {
    /// Made with a fresh factorisation (or there was none).
    Fresh,
    /// Made with the held factorisation, and kept.
    Reused,
    /// Made with the held factorisation and taken back (it did not reduce the residual).
    Undone,
}

struct Converged {
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// `Π(u_{n+1}, t_{n+1})`
    potential: f64,
    lambda: f64,
    time_work: f64,
    dissipation: f64,
    viscous_dissipation: f64,
    error: f64,
    iterations: usize,
}

struct StepFailure {
    residual: f64,
    reason: String,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn free_norm(a: &[f64], fixed: &[bool]) -> f64 {
    a.iter()
        .zip(fixed)
        .filter(|(_, &f)| !f)
        .map(|(x, _)| x * x)
        .sum::<f64>()
        .sqrt()
}

impl<P: DynamicProblem + ?Sized, L: Loading<P> + ?Sized> Context<'_, P, L> {
    /// `(r(u, t), Π(u, t), λ(t))`.
    fn eval(&mut self, u: &[f64], t: f64) -> Result<(Vec<f64>, Option<f64>, f64), StepFailure> {
        let n = u.len();
        let lambda = self.loading.apply(self.problem, t);
        let mut r = vec![0.0; n];
        let mut q = vec![0.0; n];
        let pi = self
            .problem
            .residual(u, lambda, &mut r, &mut q)
            .map_err(|e| StepFailure {
                residual: f64::NAN,
                reason: format!("residual: {e}"),
            })?;
        for (ri, &f) in r.iter_mut().zip(&self.fixed) {
            if f {
                *ri = 0.0;
            }
        }
        if r.iter().any(|v| !v.is_finite()) {
            return Err(StepFailure {
                residual: f64::NAN,
                reason: "non-finite residual".into(),
            });
        }
        Ok((r, pi, lambda))
    }

    /// Viscous force `f_v(u, v)` at load factor `lambda` (fixed entries 0; zero without a
    /// viscous material).
    fn viscous_force(&self, u: &[f64], v: &[f64], lambda: f64) -> Result<Vec<f64>, StepFailure> {
        let Some(visc) = &self.viscous else {
            return Ok(vec![0.0; u.len()]);
        };
        let f = visc
            .force(&*self.problem, u, v, lambda)
            .map_err(|e| StepFailure {
                residual: f64::NAN,
                reason: format!("viscous force: {e}"),
            })?;
        Ok(self.masked(f))
    }

    fn potential(&mut self, u: &[f64], t: f64) -> Result<f64, StepFailure> {
        Ok(self.potential_if_any(u, t)?.unwrap_or(0.0))
    }

    /// `Π(u, λ(t))` by the problem's own way to it if it has one (no forces), else with its
    /// residual; `None` for a problem without a potential.
    fn potential_if_any(&mut self, u: &[f64], t: f64) -> Result<Option<f64>, StepFailure> {
        match self.own_potential(u, t)? {
            Some(pi) => Ok(Some(pi)),
            None => Ok(self.eval(u, t)?.1),
        }
    }

    /// `Π(u, λ(t))` by the problem's own way to it ([`DynamicProblem::potential_of`]);
    /// `None` where it has none (the caller takes the residual's).
    fn own_potential(&mut self, u: &[f64], t: f64) -> Result<Option<f64>, StepFailure> {
        let lambda = self.loading.apply(self.problem, t);
        let Some(pi) = self.problem.potential_of(u, lambda) else {
            return Ok(None);
        };
        let pi = pi.map_err(|e| StepFailure {
            residual: f64::NAN,
            reason: format!("potential: {e}"),
        })?;
        if !pi.is_finite() {
            return Err(StepFailure {
                residual: f64::NAN,
                reason: "non-finite potential".into(),
            });
        }
        Ok(Some(pi))
    }

    /// One Newton correction `δ = -A⁻¹ rhs` of the step balance with the effective tangent
    /// `A = c_k K(u, λ(t)) + c_m M + c_c C` (plus `c_k ∂f_v/∂u + c_c ∂f_v/∂v` of a viscous
    /// material at `(u, v)`): with the held factorisation (of an earlier iterate or step) when
    /// reuse is on and it last contracted well, else factorised afresh here. `A⁻¹` is the
    /// factorisation's inverse with the Broyden updates of this step's earlier corrections
    /// made with it ([`manta_solvers::broyden`]); the caller takes the correction whole.
    #[allow(clippy::too_many_arguments)]
    fn newton_solve(
        &mut self,
        u: &[f64],
        v: &[f64],
        t: f64,
        c_k: f64,
        c_m: f64,
        c_c: f64,
        rhs: &[f64],
    ) -> Result<Correction, StepFailure> {
        let reused = self.reuse_rate.is_some() && self.held && !self.refresh;
        if !reused {
            self.factorize_effective(u, v, t, c_k, c_m, c_c)?;
        }
        let mut x: Vec<f64> = rhs.iter().map(|v| -v).collect();
        for (xi, &f) in x.iter_mut().zip(&self.fixed) {
            if f {
                *xi = 0.0;
            }
        }
        let res = if self.low_rank.is_empty() {
            self.solver.solve_in_place(&mut x)
        } else {
            solve_low_rank_updated(&self.solver, &self.low_rank, &mut x)
        };
        res.map_err(|e| StepFailure {
            residual: f64::NAN,
            reason: format!("solve: {e}"),
        })?;
        self.broyden.next_step(&mut x);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(StepFailure {
                residual: f64::NAN,
                reason: "non-finite Newton correction".into(),
            });
        }
        Ok(Correction { step: x, reused })
    }

    /// Judges the last correction `last` now that the step residual went from `before` to
    /// `after`: one made with the held factorisation that did not reduce the residual is
    /// taken back from `u` ([`Self::judge_reused`]).
    fn judge_last(
        &mut self,
        last: Option<Correction>,
        u: &mut [f64],
        before: f64,
        after: f64,
    ) -> LastCorrection {
        match last.filter(|c| c.reused) {
            None => LastCorrection::Fresh,
            Some(c) if self.judge_reused(before, after) => {
                for (ui, d) in u.iter_mut().zip(&c.step) {
                    *ui -= d;
                }
                self.broyden.clear();
                LastCorrection::Undone
            }
            Some(_) => LastCorrection::Reused,
        }
    }

    /// After a correction made with the held factorisation changed the step residual from
    /// `before` to `after`: whether to undo it (it did not reduce the residual); a slow
    /// reduction asks for a fresh factorisation at the next correction.
    fn judge_reused(&mut self, before: f64, after: f64) -> bool {
        let rate = self.reuse_rate.unwrap_or(0.0);
        self.refresh = !matches!(
            (after / before).partial_cmp(&rate),
            Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
        );
        !matches!(after.partial_cmp(&before), Some(std::cmp::Ordering::Less))
    }

    /// Assembles and factorises the effective tangent (see [`Self::newton_solve`]).
    fn factorize_effective(
        &mut self,
        u: &[f64],
        v: &[f64],
        t: f64,
        c_k: f64,
        c_m: f64,
        c_c: f64,
    ) -> Result<(), StepFailure> {
        self.held = false;
        self.refresh = false;
        // the Broyden steps correct the factorisation they were taken with
        self.broyden.clear();
        let lambda = self.loading.apply(self.problem, t);
        self.matrix.values.iter_mut().for_each(|v| *v = 0.0);
        self.low_rank.clear();
        self.problem
            .tangent(u, lambda, &mut self.matrix.values, &mut self.low_rank)
            .map_err(|e| StepFailure {
                residual: f64::NAN,
                reason: format!("tangent: {e}"),
            })?;
        self.matrix.values.iter_mut().for_each(|v| *v *= c_k);
        for t in &mut self.low_rank {
            t.coefficient *= c_k;
        }
        self.mass
            .add_scaled_to(c_m, &mut self.matrix)
            .map_err(|e| StepFailure {
                residual: f64::NAN,
                reason: e.to_string(),
            })?;
        self.damping
            .add_scaled_to(c_c, self.mass, &mut self.matrix)
            .map_err(|e| StepFailure {
                residual: f64::NAN,
                reason: e.to_string(),
            })?;
        if let Some(visc) = &self.viscous {
            visc.add_tangent(
                &*self.problem,
                u,
                v,
                lambda,
                c_k,
                c_c,
                &mut self.matrix.values,
            )
            .map_err(|e| StepFailure {
                residual: f64::NAN,
                reason: format!("viscous tangent: {e}"),
            })?;
        }
        self.matrix.apply_fixed(&self.fixed, 1.0);
        self.factorizations += 1;
        self.solver
            .factorize(&self.matrix.values)
            .map_err(|e| StepFailure {
                residual: f64::NAN,
                reason: format!("effective tangent: {e}"),
            })?;
        self.held = true;
        Ok(())
    }

    fn masked(&self, mut x: Vec<f64>) -> Vec<f64> {
        for (xi, &f) in x.iter_mut().zip(&self.fixed) {
            if f {
                *xi = 0.0;
            }
        }
        x
    }

    /// Equilibrium acceleration `M^{-1} (-(C v + f_v(u, v) + r(u, t)))`.
    fn acceleration(
        &mut self,
        msolver: &MassSolver,
        r: &[f64],
        u: &[f64],
        v: &[f64],
        lambda: f64,
    ) -> Result<Vec<f64>, StepFailure> {
        let mut cv = vec![0.0; v.len()];
        self.damping.apply(self.mass, v, &mut cv, Some(&self.fixed));
        let fv = self.viscous_force(u, v, lambda)?;
        let mut b: Vec<f64> = (0..r.len()).map(|i| -(r[i] + cv[i] + fv[i])).collect();
        msolver.solve(&mut b).map_err(|e| StepFailure {
            residual: f64::NAN,
            reason: e.to_string(),
        })?;
        Ok(b)
    }

    /// Force test, or (after a correction) a correction below `1e-10` of the step's
    /// increment: round-off in the energy differences of the discrete gradient can keep the
    /// force residual just above a tight tolerance.
    fn converged(&self, res: f64, scale: f64, du: f64, step: f64, it: usize, tol: f64) -> bool {
        res <= tol * scale || (it > 0 && du <= 1e-10 * step.max(1e-300))
    }

    /// The force scale of a step balance: the largest free norm of its inertial, damping and
    /// viscous forces and the load scale `|λ| f`, at least `1e-30`.
    fn balance_scale(&self, ma: &[f64], cv: &[f64], fv: &[f64], lambda: f64) -> f64 {
        free_norm(ma, &self.fixed)
            .max(free_norm(cv, &self.fixed))
            .max(free_norm(fv, &self.fixed))
            .max(self.force_scale * lambda.abs())
            .max(1e-30)
    }

    /// One step of the alpha family (generalized-alpha / Newmark).
    #[allow(clippy::too_many_arguments)]
    fn alpha_step(
        &mut self,
        scheme: &Scheme,
        opts: &DynamicOptions,
        t: f64,
        h: f64,
        un: &[f64],
        vn: &[f64],
        an: &[f64],
        pi_n: f64,
    ) -> Result<Converged, StepFailure> {
        let step = AlphaStep {
            c: scheme.coefficients(),
            t,
            h,
            un,
            vn,
            an,
            pi_n,
        };
        let t_a = t + (1.0 - step.c.alpha_f) * h;
        let mut u = self.masked(predictor(h, un, vn, an));
        let (c_k, c_m, c_c) = step.tangent_coefficients();
        let mut newton = NewtonIteration::new();
        let mut settle = Settle::new(settle_bound(opts));
        let mut settled = false;
        for it in 0..=opts.newton_max_iter {
            let b = self.alpha_balance(&step, &u, t_a)?;
            newton.trace(t, it, b.res);
            let fresh = match self.judge_last(newton.last.take(), &mut u, newton.last_res, b.res) {
                LastCorrection::Undone => {
                    newton.restart_after_undo();
                    settled = false;
                    settle.forget();
                    continue;
                }
                verdict => verdict == LastCorrection::Fresh,
            };
            let scale = self.balance_scale(&b.ma, &b.cv, &b.fv, b.lambda);
            let increment: Vec<f64> = u.iter().zip(un).map(|(a, b)| a - b).collect();
            let inc = free_norm(&increment, &self.fixed);
            let stagnated = newton.stagnated(fresh, it, b.res, scale);
            // a fresh correction is never taken back: settling also asks that it helped
            let settled_balance = settled
                && b.res < newton.last_res
                && balanced_along(&increment, &b.rr, [&b.ma, &b.cv, &b.fv, &b.r], &self.fixed);
            if newton.tiny
                || settled_balance
                || stagnated
                || self.converged(b.res, scale, newton.last_du, inc, it, opts.newton_tolerance)
            {
                self.iterations += it;
                return self.alpha_converged(&step, u, b.v1, b.a1, it);
            }
            newton.check_progress(it, b.res, scale, opts)?;
            newton.last_res = b.res;
            let c = self.newton_solve(&b.ua, &b.va, t_a, c_k, c_m, c_c, &b.rr)?;
            settled = settle.after(&c.step, &self.fixed);
            newton.take(c, &mut u, inc, it, &self.fixed);
        }
        // (the last correction was undone: it did not reduce the residual)
        Err(newton_exhausted(opts))
    }

    /// The alpha family's step balance at the iterate `u_{n+1}` (fixed entries zero):
    /// `R = M a_{n+1-αm} + C v_{n+1-αf} + f_v(u_{n+1-αf}, v_{n+1-αf}) + r(u_{n+1-αf}, t_a)`
    /// with `x_{n+1-α} = (1 - α) x_{n+1} + α x_n`.
    fn alpha_balance(
        &mut self,
        step: &AlphaStep<'_>,
        u: &[f64],
        t_a: f64,
    ) -> Result<AlphaBalance, StepFailure> {
        let n = step.un.len();
        let (a1, v1) = step.kinematics(u);
        let (a1, v1) = (self.masked(a1), self.masked(v1));
        let (ua, va, am) = step.intermediate(u, &v1, &a1);
        let (r, _, lambda) = self.eval(&ua, t_a)?;
        let mut ma = vec![0.0; n];
        self.mass.apply(&am, &mut ma, Some(&self.fixed));
        let mut cv = vec![0.0; n];
        self.damping
            .apply(self.mass, &va, &mut cv, Some(&self.fixed));
        let fv = self.viscous_force(&ua, &va, lambda)?;
        let rr: Vec<f64> = (0..n).map(|i| ma[i] + cv[i] + fv[i] + r[i]).collect();
        let rr = self.masked(rr);
        let res = free_norm(&rr, &self.fixed);
        Ok(AlphaBalance {
            a1,
            v1,
            ua,
            va,
            r,
            ma,
            cv,
            fv,
            rr,
            res,
            lambda,
        })
    }

    /// The converged alpha step `(u, v1, a1)` after `it` iterations with its energy terms
    /// and local error estimate.
    fn alpha_converged(
        &mut self,
        step: &AlphaStep<'_>,
        u: Vec<f64>,
        v1: Vec<f64>,
        a1: Vec<f64>,
        it: usize,
    ) -> Result<Converged, StepFailure> {
        let (t, h) = (step.t, step.h);
        let pi1 = self.potential(&u, t + h)?;
        let lambda1 = self.loading.apply(self.problem, t + h);
        let time_work = self.alpha_time_work(step, &u, pi1)?;
        let (dissipation, viscous_dissipation) = self.alpha_dissipation(step, &u, &v1)?;
        let error = local_error(step.c.beta, h, step.an, &a1, Some(&self.fixed));
        Ok(Converged {
            u,
            v: v1,
            a: a1,
            potential: pi1,
            lambda: lambda1,
            time_work,
            dissipation,
            viscous_dissipation,
            error,
            iterations: it,
        })
    }

    /// Work of the loads' change in time over an alpha step from `u_n` to `u1`, trapezoidal:
    /// `½ [(Π(u_n, t+h) - Π(u_n, t)) + (Π(u1, t+h) - Π(u1, t))]` with `pi1 = Π(u1, t+h)`;
    /// 0 where the loading's amplitudes are the same at both ends.
    fn alpha_time_work(
        &mut self,
        step: &AlphaStep<'_>,
        u: &[f64],
        pi1: f64,
    ) -> Result<f64, StepFailure> {
        let (t, h) = (step.t, step.h);
        let same = matches!(
            (self.loading.amplitudes(t), self.loading.amplitudes(t + h)),
            (Some(a), Some(b)) if a == b
        );
        Ok(if same {
            0.0
        } else {
            let p_n1 = self.potential(step.un, t + h)?;
            let p_1n = self.potential(u, t)?;
            0.5 * ((p_n1 - step.pi_n) + (pi1 - p_1n))
        })
    }

    /// `(dissipation, viscous part)` of an alpha step at the step means `v̄ = (v_n + v1)/2`,
    /// `ū = (u_n + u1)/2`: `h v̄ · (C v̄ + f_v(ū, v̄))` with `f_v` at `λ(t + h/2)`.
    fn alpha_dissipation(
        &mut self,
        step: &AlphaStep<'_>,
        u: &[f64],
        v1: &[f64],
    ) -> Result<(f64, f64), StepFailure> {
        let (t, h, un, vn) = (step.t, step.h, step.un, step.vn);
        let n = un.len();
        let vbar: Vec<f64> = (0..n).map(|i| 0.5 * (vn[i] + v1[i])).collect();
        let mut cvb = vec![0.0; n];
        self.damping
            .apply(self.mass, &vbar, &mut cvb, Some(&self.fixed));
        let viscous_dissipation = if self.viscous.is_some() {
            let ubar: Vec<f64> = (0..n).map(|i| 0.5 * (un[i] + u[i])).collect();
            let lam_bar = self.loading.apply(self.problem, t + 0.5 * h);
            h * dot(&vbar, &self.viscous_force(&ubar, &vbar, lam_bar)?)
        } else {
            0.0
        };
        let dissipation = h * dot(&vbar, &cvb) + viscous_dissipation;
        Ok((dissipation, viscous_dissipation))
    }

    /// One step of the energy-consistent midpoint scheme.
    #[allow(clippy::too_many_arguments)]
    fn midpoint_step(
        &mut self,
        msolver: &MassSolver,
        opts: &DynamicOptions,
        t: f64,
        h: f64,
        un: &[f64],
        vn: &[f64],
        an: &[f64],
        pi_n: f64,
    ) -> Result<Converged, StepFailure> {
        let t_m = t + 0.5 * h;
        let Some(pi_nm) = self.potential_if_any(un, t_m)? else {
            return Err(StepFailure {
                residual: f64::NAN,
                reason: "the energy-consistent scheme needs a problem with a potential".into(),
            });
        };
        let mut u = self.masked(predictor(h, un, vn, an));
        let step = MidpointStep {
            t,
            h,
            t_m,
            un,
            vn,
            an,
            pi_n,
            pi_nm,
            unorm0: free_norm(un, &self.fixed),
        };
        let mut newton = NewtonIteration::new();
        for it in 0..=opts.newton_max_iter {
            let b = self.midpoint_balance(&step, &u)?;
            newton.trace(t, it, b.res);
            let fresh = match self.judge_last(newton.last.take(), &mut u, newton.last_res, b.res) {
                LastCorrection::Undone => {
                    newton.restart_after_undo();
                    continue;
                }
                verdict => verdict == LastCorrection::Fresh,
            };
            let scale = self.balance_scale(&b.ma, &b.cv, &b.fv, b.lambda);
            let inc = free_norm(&b.du, &self.fixed);
            if newton.tiny
                || newton.stagnated(fresh, it, b.res, scale)
                || self.converged(b.res, scale, newton.last_du, inc, it, opts.newton_tolerance)
            {
                self.iterations += it;
                return self.midpoint_converged(msolver, &step, u, b, it);
            }
            newton.check_progress(it, b.res, scale, opts)?;
            newton.last_res = b.res;
            // d/du of [2/h^2 M du + C du/h + r(un + du/2)] (correction term frozen)
            let c = self.newton_solve(&b.um, &b.vm, t_m, 0.5, 2.0 / (h * h), 1.0 / h, &b.rr)?;
            newton.take(c, &mut u, inc, it, &self.fixed);
        }
        // (the last correction was undone: it did not reduce the residual)
        Err(newton_exhausted(opts))
    }

    /// The energy-consistent step balance at the iterate `u1` (Gonzalez's discrete
    /// gradient), with `Δu = u1 - u_n`, `u_m = u_n + Δu/2`, `v1 = 2 Δu/h - v_n`:
    /// `R = M (v1 - v_n)/h + C Δu/h + f_v(u_m, Δu/h) + r(u_m, t_m) + c Δu`,
    /// `c = (Π(u1, t_m) - Π(u_n, t_m) - r(u_m)·Δu) / |Δu|²` (0 for a round-off `Δu`), so that
    /// `r(u_m)·Δu + c |Δu|²` is exactly the potential's change.
    fn midpoint_balance(
        &mut self,
        step: &MidpointStep<'_>,
        u: &[f64],
    ) -> Result<MidpointBalance, StepFailure> {
        let (h, un, vn) = (step.h, step.un, step.vn);
        let n = un.len();
        let du: Vec<f64> = (0..n).map(|i| u[i] - un[i]).collect();
        let du = self.masked(du);
        let um: Vec<f64> = (0..n).map(|i| un[i] + 0.5 * du[i]).collect();
        let (rm, _, lambda) = self.eval(&um, step.t_m)?;
        let pi_1m = self.potential(u, step.t_m)?;
        let dd = dot(&du, &du);
        let floor = 1e-24 * step.unorm0.max(1.0).powi(2);
        let corr = if dd > floor {
            (pi_1m - step.pi_nm - dot(&rm, &du)) / dd
        } else {
            0.0
        };
        let v1: Vec<f64> = (0..n).map(|i| 2.0 * du[i] / h - vn[i]).collect();
        let v1 = self.masked(v1);
        let vm: Vec<f64> = du.iter().map(|d| d / h).collect();
        let dv: Vec<f64> = (0..n).map(|i| (v1[i] - vn[i]) / h).collect();
        let mut ma = vec![0.0; n];
        self.mass.apply(&dv, &mut ma, Some(&self.fixed));
        let mut cv = vec![0.0; n];
        self.damping
            .apply(self.mass, &vm, &mut cv, Some(&self.fixed));
        let fv = self.viscous_force(&um, &vm, lambda)?;
        let rr: Vec<f64> = (0..n)
            .map(|i| ma[i] + cv[i] + fv[i] + rm[i] + corr * du[i])
            .collect();
        let rr = self.masked(rr);
        let res = free_norm(&rr, &self.fixed);
        Ok(MidpointBalance {
            du,
            um,
            lambda,
            pi_1m,
            v1,
            vm,
            ma,
            cv,
            fv,
            rr,
            res,
        })
    }

    /// The converged energy-consistent step `u1` (balance `b`) after `it` iterations: its
    /// energy terms, the equilibrium acceleration at `(u1, v1, t + h)` and the local error
    /// estimate (trapezoidal `β = 1/4`).
    fn midpoint_converged(
        &mut self,
        msolver: &MassSolver,
        step: &MidpointStep<'_>,
        u: Vec<f64>,
        b: MidpointBalance,
        it: usize,
    ) -> Result<Converged, StepFailure> {
        let (t, h) = (step.t, step.h);
        let n = step.un.len();
        let (r1, with_residual, lambda1) = self.eval(&u, t + h)?;
        let pi1 = self
            .own_potential(&u, t + h)?
            .or(with_residual)
            .unwrap_or(0.0);
        // exact split of Π(u1, t1) - Π(un, tn) at the mid-step time
        let time_work = (pi1 - b.pi_1m) + (step.pi_nm - step.pi_n);
        let mut cvm = vec![0.0; n];
        self.damping
            .apply(self.mass, &b.vm, &mut cvm, Some(&self.fixed));
        // exactly the work du . f_v of the step's energy identity
        let viscous_dissipation = h * dot(&b.vm, &b.fv);
        let dissipation = h * dot(&b.vm, &cvm) + viscous_dissipation;
        let a1 = self.acceleration(msolver, &r1, &u, &b.v1, lambda1)?;
        let error = local_error(0.25, h, step.an, &a1, Some(&self.fixed));
        Ok(Converged {
            u,
            v: b.v1,
            a: a1,
            potential: pi1,
            lambda: lambda1,
            time_work,
            dissipation,
            viscous_dissipation,
            error,
            iterations: it,
        })
    }
}

/// The predictor `u_n + h v_n + h²/2 a_n` of a step (both schemes).
fn predictor(h: f64, un: &[f64], vn: &[f64], an: &[f64]) -> Vec<f64> {
    (0..un.len())
        .map(|i| un[i] + h * vn[i] + 0.5 * h * h * an[i])
        .collect()
}

/// An alpha-family step from `(u_n, v_n, a_n)` at `t` over `h`, `pi_n = Π(u_n, t)`.
struct AlphaStep<'s> {
    c: Coefficients,
    t: f64,
    h: f64,
    un: &'s [f64],
    vn: &'s [f64],
    an: &'s [f64],
    pi_n: f64,
}

impl AlphaStep<'_> {
    /// Newmark's `(a, v)` at the end of the step for the end displacement `u`:
    /// `a = (u - u_n - h v_n - h² (1/2 - β) a_n) / (β h²)`, `v = v_n + h ((1 - γ) a_n + γ a)`.
    fn kinematics(&self, u: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (c, h, un, vn, an) = (&self.c, self.h, self.un, self.vn, self.an);
        let n = un.len();
        let a1: Vec<f64> = (0..n)
            .map(|i| (u[i] - un[i] - h * vn[i] - h * h * (0.5 - c.beta) * an[i]) / (c.beta * h * h))
            .collect();
        let v1: Vec<f64> = (0..n)
            .map(|i| vn[i] + h * ((1.0 - c.gamma) * an[i] + c.gamma * a1[i]))
            .collect();
        (a1, v1)
    }

    /// The intermediate points `(u_{n+1-αf}, v_{n+1-αf}, a_{n+1-αm})`, each
    /// `(1 - α) x_{n+1} + α x_n`.
    fn intermediate(&self, u: &[f64], v1: &[f64], a1: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (c, un, vn, an) = (&self.c, self.un, self.vn, self.an);
        let n = un.len();
        let ua: Vec<f64> = (0..n)
            .map(|i| (1.0 - c.alpha_f) * u[i] + c.alpha_f * un[i])
            .collect();
        let va: Vec<f64> = (0..n)
            .map(|i| (1.0 - c.alpha_f) * v1[i] + c.alpha_f * vn[i])
            .collect();
        let am: Vec<f64> = (0..n)
            .map(|i| (1.0 - c.alpha_m) * a1[i] + c.alpha_m * an[i])
            .collect();
        (ua, va, am)
    }

    /// `(c_K, c_M, c_C)` of `dR/du_{n+1} = (1 - αf) K + (1 - αm) / (β h²) M + (1 - αf) γ / (β h) C`.
    fn tangent_coefficients(&self) -> (f64, f64, f64) {
        let (c, h) = (&self.c, self.h);
        let c_k = 1.0 - c.alpha_f;
        let c_m = (1.0 - c.alpha_m) / (c.beta * h * h);
        let c_c = (1.0 - c.alpha_f) * c.gamma / (c.beta * h);
        (c_k, c_m, c_c)
    }
}

/// The alpha family's step balance at one iterate ([`Context::alpha_balance`]).
struct AlphaBalance {
    a1: Vec<f64>,
    v1: Vec<f64>,
    ua: Vec<f64>,
    va: Vec<f64>,
    /// `r(u_{n+1-αf}, t_a)`
    r: Vec<f64>,
    ma: Vec<f64>,
    cv: Vec<f64>,
    fv: Vec<f64>,
    /// The step residual `R`, and `res` its free norm.
    rr: Vec<f64>,
    res: f64,
    lambda: f64,
}

/// An energy-consistent step from `(u_n, v_n, a_n)` at `t` over `h`: `t_m = t + h/2`,
/// `pi_n = Π(u_n, t)`, `pi_nm = Π(u_n, t_m)`, `unorm0` the free norm of `u_n`.
struct MidpointStep<'s> {
    t: f64,
    h: f64,
    t_m: f64,
    un: &'s [f64],
    vn: &'s [f64],
    an: &'s [f64],
    pi_n: f64,
    pi_nm: f64,
    unorm0: f64,
}

/// The energy-consistent step balance at one iterate ([`Context::midpoint_balance`]).
struct MidpointBalance {
    du: Vec<f64>,
    um: Vec<f64>,
    lambda: f64,
    /// `Π(u1, t_m)`
    pi_1m: f64,
    v1: Vec<f64>,
    vm: Vec<f64>,
    ma: Vec<f64>,
    cv: Vec<f64>,
    fv: Vec<f64>,
    /// The step residual `R`, and `res` its free norm.
    rr: Vec<f64>,
    res: f64,
}

/// The bookkeeping of one step's Newton iteration, the same for both schemes.
struct NewtonIteration {
    /// Step residual before the last correction (∞ at the start and after an undone one).
    last_res: f64,
    /// The last correction was negligible: the iteration ends.
    tiny: bool,
    /// Free norm of the last correction.
    last_du: f64,
    /// The last correction, to be judged by the residual it leads to.
    last: Option<Correction>,
}

impl NewtonIteration {
    fn new() -> Self {
        NewtonIteration {
            last_res: f64::INFINITY,
            tiny: false,
            last_du: f64::INFINITY,
            last: None,
        }
    }

    fn trace(&self, t: f64, it: usize, res: f64) {
        log::trace!(
            "dynamics: t = {t:.6e} s, iteration {it}, residual {res:.3e}, reused {}",
            self.last.as_ref().is_some_and(|c| c.reused)
        );
    }

    /// After an undone correction the iterate is the one before it: its residual is no sign
    /// of stagnation, so the round-off test must not compare with it.
    fn restart_after_undo(&mut self) {
        self.tiny = false;
        self.last_res = f64::INFINITY;
    }

    /// Whether fresh corrections have stagnated: from the fourth iteration on, the residual
    /// fell by less than half and is at most `1e-6 scale`.
    fn stagnated(&self, fresh: bool, it: usize, res: f64, scale: f64) -> bool {
        // stagnation of fresh corrections at round-off level (energy differences of the
        // discrete gradient, positions much larger than displacements) counts as converged
        fresh && it >= 3 && res >= 0.5 * self.last_res && res <= 1e-6 * scale
    }

    /// The failure of an unconverged iterate `it`: it is the last allowed, or from the fifth
    /// on the residual grew a thousandfold.
    fn check_progress(
        &self,
        it: usize,
        res: f64,
        scale: f64,
        opts: &DynamicOptions,
    ) -> Result<(), StepFailure> {
        if it == opts.newton_max_iter {
            return Err(StepFailure {
                residual: res / scale,
                reason: format!("no convergence in {it} Newton iterations"),
            });
        }
        if it > 3 && res > 1e3 * self.last_res {
            return Err(StepFailure {
                residual: res / scale,
                reason: "Newton iteration diverges".into(),
            });
        }
        Ok(())
    }

    /// Adds the correction `c` of iteration `it` to `u` and keeps it to be judged; `inc` is
    /// the free norm of the step's increment before it.
    fn take(&mut self, c: Correction, u: &mut [f64], inc: f64, it: usize, fixed: &[bool]) {
        self.last_du = free_norm(&c.step, fixed);
        // a negligible correction ends the iteration (no further tangent); a reused one
        // converges linearly, so its error is of its own size, not of its square
        let negligible = if c.reused { 1e-10 } else { 1e-7 };
        self.tiny = it > 0 && self.last_du <= negligible * inc.max(1e-300);
        for (ui, d) in u.iter_mut().zip(&c.step) {
            *ui += d;
        }
        self.last = Some(c);
    }
}

/// The failure of a step whose iterations ran out with the last correction undone.
fn newton_exhausted(opts: &DynamicOptions) -> StepFailure {
    StepFailure {
        residual: f64::NAN,
        reason: format!(
            "no convergence in {} Newton iterations",
            opts.newton_max_iter
        ),
    }
}

/// Integrates `M a + C v + r(u, t) = 0` from `(u0, v0)` at `t0` to `opts.end_time`.
///
/// `loading` sets the time-dependent data, `mass` is lumped or consistent (on the problem's
/// pattern), Rayleigh damping uses the tangent at `(u0, λ(t0))` as `K0`. `observer` is called
/// for the initial state and after every accepted step; returning [`Observation::Stop`] ends
/// the run. Errors are returned for invalid input only; a step that cannot converge ends the
/// run with `failure` set (the last converged state kept).
#[allow(clippy::too_many_arguments)]
pub fn integrate<P, L>(
    problem: &mut P,
    loading: &L,
    mass: &Mass,
    u0: &[f64],
    v0: &[f64],
    t0: f64,
    opts: &DynamicOptions,
    observer: &mut dyn FnMut(&StepRecord<'_>) -> Observation,
) -> Result<DynamicResult, DynamicsError>
where
    P: DynamicProblem + ?Sized + 'static,
    L: Loading<P> + ?Sized,
{
    integrate_with_forces(
        problem,
        loading,
        mass,
        (u0, v0, t0),
        opts,
        Vec::new(),
        observer,
    )
}

/// [`integrate`] with further velocity-dependent forces `extra` (e.g. the drag of a
/// surrounding liquid, [`crate::fluid::QuadraticDrag`]) beside the material's viscosity; their
/// dissipation is part of `viscous_dissipated`. `start` is `(u0, v0, t0)`.
pub fn integrate_with_forces<P, L>(
    problem: &mut P,
    loading: &L,
    mass: &Mass,
    (u0, v0, t0): (&[f64], &[f64], f64),
    opts: &DynamicOptions,
    extra: Vec<Box<dyn ViscousForce<P>>>,
    observer: &mut dyn FnMut(&StepRecord<'_>) -> Observation,
) -> Result<DynamicResult, DynamicsError>
where
    P: DynamicProblem + ?Sized + 'static,
    L: Loading<P> + ?Sized,
{
    opts.validate()?;
    check_start(problem.num_dofs(), mass, (u0, v0, t0), opts)?;
    let (mut ctx, msolver, lambda0) = Context::new(problem, loading, mass, (u0, t0), opts, extra)?;
    let mut run = Run::start(&mut ctx, &msolver, (u0, v0, t0), lambda0, opts, observer)?;
    while run.goes_on() {
        if run.out_of_steps() {
            break;
        }
        let trial = run.trial(ctx.loading);
        let outcome = ctx.try_step(&msolver, &run, trial.h);
        match outcome {
            Err(fail) => {
                if run.cut(fail, trial.h) {
                    break;
                }
            }
            Ok(step) => {
                let ratio = opts
                    .adaptive
                    .map(|ad| step.error / ad.tolerance)
                    .unwrap_or(0.0);
                if !run.rejects(ratio, trial.h) {
                    run.accept(&ctx, step, &trial, ratio, observer);
                }
            }
        }
    }
    Ok(run.into_result(&ctx))
}

/// Checks that `u0`, `v0` and the mass have the problem's `n` DOFs and that `t0` is finite and
/// before the end time.
fn check_start(
    n: usize,
    mass: &Mass,
    (u0, v0, t0): (&[f64], &[f64], f64),
    opts: &DynamicOptions,
) -> Result<(), DynamicsError> {
    for (name, len) in [("u0", u0.len()), ("v0", v0.len()), ("mass", mass.n())] {
        if len != n {
            return Err(DynamicsError::invalid(
                &format!("length of {name}"),
                len,
                &format!("{n} (the problem's DOFs)"),
            ));
        }
    }
    if !(t0.is_finite() && t0 < opts.end_time) {
        return Err(DynamicsError::invalid(
            "start time",
            t0,
            &format!("finite and < end time {}", opts.end_time),
        ));
    }
    Ok(())
}

/// The viscous force of a run: the material's Kelvin–Voigt viscosity (with
/// `opts.viscous_tau > 0`) first, then `extra`; their sum where there are several.
fn combined_viscous<P: DynamicProblem + ?Sized + 'static>(
    problem: &P,
    opts: &DynamicOptions,
    extra: Vec<Box<dyn ViscousForce<P>>>,
) -> Result<Option<Box<dyn ViscousForce<P>>>, DynamicsError> {
    let mut forces = extra;
    if opts.viscous_tau > 0.0 {
        forces.insert(0, problem.kelvin_voigt(opts.viscous_tau)?);
    }
    Ok(match forces.len() {
        0 => None,
        1 => forces.pop(),
        _ => Some(Box::new(ViscousSum(forces))),
    })
}

/// A step failure at time `t` as the error of a run that cannot start.
fn start_error(f: StepFailure, t: f64) -> DynamicsError {
    DynamicsError::Problem {
        time: t,
        message: f.reason,
    }
}

impl<'a, P: DynamicProblem + ?Sized + 'static, L: Loading<P> + ?Sized> Context<'a, P, L> {
    /// The context of a run from `u0` at `t0`: fixed DOFs, Rayleigh damping with the tangent
    /// at `(u0, λ(t0))`, the viscous forces, the effective tangent's symbolic analysis and the
    /// mass solver; with `λ(t0)`.
    fn new(
        problem: &'a mut P,
        loading: &'a L,
        mass: &'a Mass,
        (u0, t0): (&[f64], f64),
        opts: &DynamicOptions,
        extra: Vec<Box<dyn ViscousForce<P>>>,
    ) -> Result<(Self, MassSolver, f64), DynamicsError> {
        let n = u0.len();
        let fixed: Vec<bool> = problem
            .fixed_dofs()
            .map(|f| f.to_vec())
            .unwrap_or_else(|| vec![false; n]);
        mass.validate(Some(&fixed))?;
        let lambda0 = loading.apply(problem, t0);
        let damping = Damping::new(opts.rayleigh, problem, u0, lambda0)?;
        let viscous = combined_viscous(problem, opts, extra)?;
        let pattern = problem.pattern();
        let mut solver =
            LdltSolver::new(&pattern).map_err(|e| DynamicsError::Linear(e.to_string()))?;
        solver.set_parallel(false);
        let msolver = MassSolver::new(mass, &fixed)?;
        let force_scale = problem.force_scale();
        let ctx = Context {
            problem,
            loading,
            mass,
            damping,
            viscous,
            fixed,
            matrix: SymmetricMatrix::zeros(pattern),
            solver,
            low_rank: Vec::new(),
            force_scale,
            iterations: 0,
            factorizations: 0,
            reuse_rate: opts.tangent_reuse,
            held: false,
            refresh: false,
            broyden: BroydenSteps::new(opts.broyden_memory),
        };
        Ok((ctx, msolver, lambda0))
    }

    /// The strain energy `U(u, λ)` where the problem splits its potential, else `pi`.
    fn strain_energy(&self, u: &[f64], lambda: f64, pi: f64) -> f64 {
        self.problem.strain_energy_of(u, lambda).unwrap_or(pi)
    }

    /// The kinetic energy `½ vᵀ M v` over the free DOFs.
    fn kinetic_energy(&self, v: &[f64]) -> f64 {
        0.5 * self.mass.quadratic(v, Some(&self.fixed))
    }

    /// One step of `h` from the run's state with its scheme.
    fn try_step(
        &mut self,
        msolver: &MassSolver,
        run: &Run<'_>,
        h: f64,
    ) -> Result<Converged, StepFailure> {
        // a new step is a new set of equations: the Broyden history of the last one is void
        self.broyden.clear();
        let (opts, t, pi) = (run.opts, run.t, run.pi);
        let (u, v, a) = (&run.u, &run.v, &run.a);
        match opts.scheme {
            Scheme::EnergyConsistent => self.midpoint_step(msolver, opts, t, h, u, v, a, pi),
            s => self.alpha_step(&s, opts, t, h, u, v, a, pi),
        }
    }
}

/// The step to try next ([`Run::trial`]).
struct Trial {
    h: f64,
    /// The step the controller wanted (at most the largest step).
    wanted: f64,
    /// `h` was shortened below `wanted` to land on the end time or a load breakpoint.
    clipped: bool,
}

/// The state of a run between steps: the last accepted state, the step-size controller's
/// next step, the counts and the energy audit.
struct Run<'o> {
    opts: &'o DynamicOptions,
    t0: f64,
    max_step: f64,
    min_step: f64,
    t: f64,
    h: f64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// `Π(u, t)`
    pi: f64,
    audit: EnergyAudit,
    steps: usize,
    rejected: usize,
    cuts: usize,
    viscous_dissipated: f64,
    stopped: bool,
    failure: Option<DynamicsError>,
}

impl<'o> Run<'o> {
    /// The initial state (fixed entries of `u0`, `v0` zero, the equilibrium acceleration, the
    /// audit's start), shown to the observer as step 0.
    fn start<P, L>(
        ctx: &mut Context<'_, P, L>,
        msolver: &MassSolver,
        (u0, v0, t0): (&[f64], &[f64], f64),
        lambda0: f64,
        opts: &'o DynamicOptions,
        observer: &mut dyn FnMut(&StepRecord<'_>) -> Observation,
    ) -> Result<Self, DynamicsError>
    where
        P: DynamicProblem + ?Sized + 'static,
        L: Loading<P> + ?Sized,
    {
        let u = ctx.masked(u0.to_vec());
        let v = ctx.masked(v0.to_vec());
        let (r0, with_residual, _) = ctx.eval(&u, t0).map_err(|f| start_error(f, t0))?;
        let pi0 = ctx
            .own_potential(&u, t0)
            .map_err(|f| start_error(f, t0))?
            .or(with_residual);
        let a = ctx
            .acceleration(msolver, &r0, &u, &v, lambda0)
            .map_err(|f| start_error(f, t0))?;
        let pi = pi0.unwrap_or(0.0);
        let audit = EnergyAudit::new(
            t0,
            ctx.kinetic_energy(&v),
            pi,
            ctx.strain_energy(&u, lambda0, pi),
        );
        let stopped = observer(&StepRecord {
            step: 0,
            time: t0,
            dt: 0.0,
            lambda: lambda0,
            u: &u,
            v: &v,
            a: &a,
            energy: audit.current,
            iterations: 0,
            error_ratio: 0.0,
        }) == Observation::Stop;
        Ok(Run {
            opts,
            t0,
            max_step: opts.adaptive.map(|a| a.max_step).unwrap_or(f64::INFINITY),
            min_step: opts
                .adaptive
                .map(|a| a.min_step.max(opts.min_step))
                .unwrap_or(opts.min_step),
            t: t0,
            h: opts.step,
            u,
            v,
            a,
            pi,
            audit,
            steps: 0,
            rejected: 0,
            cuts: 0,
            viscous_dissipated: 0.0,
            stopped,
            failure: None,
        })
    }

    /// Neither stopped by the observer nor (to round-off) at the end time.
    fn goes_on(&self) -> bool {
        let t_end = self.opts.end_time;
        !self.stopped && self.t < t_end - 1e-12 * (t_end - self.t0)
    }

    /// Whether the run has taken its maximum number of steps (the failure then set).
    fn out_of_steps(&mut self) -> bool {
        if self.steps < self.opts.max_steps {
            return false;
        }
        self.failure = Some(DynamicsError::NotConverged {
            step: self.steps,
            time: self.t,
            dt: self.h,
            residual: 0.0,
            reason: format!("maximum number of steps {} reached", self.opts.max_steps),
        });
        true
    }

    /// The next step: the controller's, at most the largest step, shortened to end on the
    /// end time or on the first load breakpoint inside it.
    fn trial<P: ?Sized, L: Loading<P> + ?Sized>(&self, loading: &L) -> Trial {
        let t = self.t;
        let wanted = self.h.min(self.max_step);
        let mut h_try = wanted.min(self.opts.end_time - t);
        if let Some(&b) = loading
            .breakpoints(t, t + h_try)
            .iter()
            .find(|&&b| b > t + 1e-9 * h_try)
        {
            h_try = b - t;
        }
        let clipped = h_try < wanted * (1.0 - 1e-12);
        Trial {
            h: h_try,
            wanted,
            clipped,
        }
    }

    /// After the step `h_try` failed to converge: the next try is a quarter of it; below the
    /// smallest step the run ends (true) with the failure set.
    fn cut(&mut self, fail: StepFailure, h_try: f64) -> bool {
        log::debug!(
            "dynamics: step at t = {:.6e} s, dt = {h_try:.3e} s cut: {} (residual {:.3e})",
            self.t,
            fail.reason,
            fail.residual
        );
        self.cuts += 1;
        self.h = 0.25 * h_try;
        if self.h < self.min_step {
            self.failure = Some(DynamicsError::NotConverged {
                step: self.steps + 1,
                time: self.t,
                dt: h_try,
                residual: fail.residual,
                reason: fail.reason,
            });
            return true;
        }
        false
    }

    /// Whether adaptive control rejects the converged step `h_try` with local error `ratio`
    /// times the tolerance (above 1, unless the step is already the smallest); the next try
    /// is then the controller's shorter step.
    fn rejects(&mut self, ratio: f64, h_try: f64) -> bool {
        if let Some(ad) = &self.opts.adaptive {
            if ratio > 1.0 && h_try > self.min_step * 1.0001 {
                self.rejected += 1;
                self.h = (h_try * ad.factor(ratio).min(1.0)).max(self.min_step);
                return true;
            }
        }
        false
    }

    /// Takes the converged step into the state and the energy audit, chooses the next step
    /// and shows the step to the observer.
    fn accept<P, L>(
        &mut self,
        ctx: &Context<'_, P, L>,
        step: Converged,
        trial: &Trial,
        ratio: f64,
        observer: &mut dyn FnMut(&StepRecord<'_>) -> Observation,
    ) where
        P: DynamicProblem + ?Sized + 'static,
        L: Loading<P> + ?Sized,
    {
        self.steps += 1;
        self.t += trial.h;
        self.u = step.u;
        self.v = step.v;
        self.a = step.a;
        self.pi = step.potential;
        self.viscous_dissipated += step.viscous_dissipation;
        let st = ctx.strain_energy(&self.u, step.lambda, self.pi);
        let rec = self.audit.record(
            self.t,
            ctx.kinetic_energy(&self.v),
            self.pi,
            st,
            step.time_work,
            step.dissipation,
        );
        self.h = self.next_step(trial, ratio);
        self.stopped = observer(&StepRecord {
            step: self.steps,
            time: self.t,
            dt: trial.h,
            lambda: step.lambda,
            u: &self.u,
            v: &self.v,
            a: &self.a,
            energy: rec,
            iterations: step.iterations,
            error_ratio: ratio,
        }) == Observation::Stop;
    }

    /// The step after an accepted `trial` with local error `ratio` times the tolerance.
    fn next_step(&self, trial: &Trial, ratio: f64) -> f64 {
        match &self.opts.adaptive {
            Some(ad) => {
                if trial.clipped {
                    // a step shortened to land on a load corner says little about
                    // the step the solution allows: keep the one wanted
                    trial.wanted
                } else {
                    trial.h * ad.factor(ratio)
                }
            }
            // fixed steps: recover from cuts by doubling back to the nominal step
            None => (2.0 * trial.h)
                .max(if trial.clipped { trial.wanted } else { 0.0 })
                .min(self.opts.step),
        }
    }

    /// The outcome: the last accepted state, the counts of the run and of `ctx`.
    fn into_result<P: ?Sized, L: ?Sized>(self, ctx: &Context<'_, P, L>) -> DynamicResult {
        DynamicResult {
            time: self.t,
            u: self.u,
            v: self.v,
            a: self.a,
            steps: self.steps,
            rejected: self.rejected,
            cuts: self.cuts,
            newton_iterations: ctx.iterations,
            factorizations: ctx.factorizations,
            audit: self.audit,
            viscous_dissipated: self.viscous_dissipated,
            stopped: self.stopped,
            failure: self.failure,
        }
    }
}
