//! Location and classification of critical points (limit points and bifurcations).
//!
//! **Detection** relies on the *count* of negative eigenvalues of the full tangent (negative
//! LDLᵀ pivots with the low-rank correction, Sylvester's law of inertia) changing between two
//! converged points; never on the sign of the determinant, which misses double eigenvalues of
//! symmetric structures.
//!
//! **Location** (option `locate_critical`, default on) is by bisection of the step, re-solved
//! from the first bracketing equilibrium `x_lo = (u_lo, λ_lo)` with a shorter constrained step:
//! with `Δu = u_hi - u_lo`, the equilibrium at path parameter `θ ∈ (0, 1)` is the one on the
//! cylinder `‖u - u_lo‖ = θ ‖Δu‖` (Crisfield arc length centred at `x_lo`, predictor
//! `x_lo + θ (x_hi - x_lo)`; the displacement distance from `x_lo` is monotone along a path
//! segment, also through limit points and snap-backs). If `Δu = 0`, `λ = λ_lo + θ Δλ` is
//! prescribed instead. The Newton predictor is the chord of the *current* bracket (both ends
//! are equilibria, so it improves as the bracket shrinks). `θ` is bisected on the negative
//! count until the bracket is narrower than `critical_tolerance` (fraction of the step). A
//! solve that fails (the chord of a long step that passed a fold is a poor predictor) is
//! retried halfway between the stable end and the failed `θ`, up to `max_bisections` solves
//! in all, so the bracket still closes from the stable side. The cylinder also cuts the path
//! behind `x_lo`; a root there counts as a failed solve, or the bracket would wander back
//! along the path already traced. Behind means `(u - u_lo)·d <= 0` with `d` the path's
//! incoming increment at `x_lo` (from the previous point of the same branch; the chord `Δu`
//! if there is none): near a fold the chord to a far `x_hi` is a poor direction.
//!
//! **Estimate**: at both bracket ends the eigenvalues of `K` nearest zero are estimated
//! (`manta_linalg::eigenvalues_near_zero`). If the eigenvalue nearest zero changes sign,
//! `μ_lo > 0 > μ_hi` say, the critical parameter is `t* = μ_lo / (μ_lo - μ_hi)` along the
//! bracket (otherwise `t* = 1/2`) and the state is linearly interpolated there. The load
//! factor of a **bifurcation** is interpolated linearly too (the path is smooth in `λ`
//! through it). At a **limit point** the load is stationary, `λ(t) ≈ λ* - a (t - t*)²`, so
//! a straight line through the ends lies below a maximum (above a minimum) by `a t*(1 - t*)`
//! — for a wide bracket that can be below a stable point already passed. The parabola
//! through both ends with its vertex at `t*` gives `a = (λ_lo - λ_hi) / (1 - 2 t*)` and
//! `λ* = λ_lo + a t*²`. When `1 - 2 t*` is too small to fix `a` (or there is no eigenvalue
//! crossing), the slope at the stable end fixes it instead: projecting the tangent equation
//! `K u' = q λ'` on the eigenvector `φ` there gives `dλ/dt = μ (φ·Δu) / (φ·q)`, and
//! `λ(t) = λ_lo + s t - a t²` through `λ_hi` has its vertex at `t_v = s / 2a`, `λ* = λ_lo + s
//! t_v / 2`. Without either (or a vertex outside the bracket), the linear interpolation is
//! kept.
//!
//! **Classification**: with the `m = |Δ negative count|` eigenvectors `φ_j` nearest zero at
//! the bracket end nearest singularity, the load projection
//! `ρ = √(Σ_j (φ_j·q)² / ‖φ_j‖²) / ‖q‖` is computed. `ρ ≥ limit_point_threshold` is a limit
//! point (the load does work on the buckling mode), otherwise a bifurcation (the mode is
//! orthogonal to the load, e.g. symmetry breaking). `Unknown` if the eigen estimate failed or
//! `q = 0`. The eigen estimates are of the full tangent including low-rank terms
//! (inverse subspace iteration with Woodbury solves when such terms exist).

use crate::arc_length::{ArcLengthConstraint, ArcLengthKind};
use crate::constraint::LoadControl;
use crate::eigen::full_tangent_eigen;
use crate::error::{linalg_text, SolveError};
use crate::newton::{newton_core, NewtonOptions, NewtonOutcome};
use crate::path::{PathOptions, PathResult, State};
use crate::problem::{dot, norm, Problem, Tangent};

/// Type of a critical point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CriticalKind {
    /// Limit (turning) point of the load: `φ·q ≠ 0`.
    LimitPoint,
    /// Bifurcation: `φ·q ≈ 0`.
    Bifurcation,
    /// Could not be classified.
    Unknown,
}

/// How the critical point was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detection {
    /// The negative count changed between two converged path points.
    InertiaChange,
    /// A load/displacement/custom step failed and an arc-length probe from the last point
    /// crossed a change of the negative count (the probe point is not part of the path).
    ProbeAfterFailure,
}

/// A critical point detected along the path.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalPoint {
    /// Indices of the path points bracketing it (equal indices for
    /// [`Detection::ProbeAfterFailure`]: after the last point).
    pub between: (usize, usize),
    /// Classification.
    pub kind: CriticalKind,
    /// Estimated critical load factor.
    pub lambda_estimate: f64,
    /// Estimated critical displacements.
    pub u_estimate: Vec<f64>,
    /// Negative count before.
    pub negative_before: usize,
    /// Negative count after.
    pub negative_after: usize,
    /// Measured `ρ = |φ·q| / (|φ||q|)` (None if not available).
    pub null_vector_load_projection: Option<f64>,
    /// Eigenvalue(s) of `K` nearest zero at the bracket end nearest singularity.
    pub eigenvalues: Vec<f64>,
    /// Corresponding eigenvectors (approximate null vectors).
    pub null_vectors: Vec<Vec<f64>>,
    /// Final bracket of the load factor (`λ` at the side with the old count, the new count).
    pub bracket_lambda: (f64, f64),
    /// Whether the bisection reached `critical_tolerance`.
    pub located: bool,
    /// Number of bisection solves done.
    pub bisections: usize,
    /// How it was found.
    pub detected_by: Detection,
    /// Equilibrium (bracket end) nearest to singularity, where the null vectors were computed.
    pub nearest_u: Vec<f64>,
    /// Load factor of `nearest_u`.
    pub nearest_lambda: f64,
}

impl CriticalPoint {
    /// The equilibrium nearest to singularity `(u, λ)`, if known.
    pub fn nearest_state(&self) -> Option<(Vec<f64>, f64)> {
        if self.nearest_u.is_empty() {
            None
        } else {
            Some((self.nearest_u.clone(), self.nearest_lambda))
        }
    }
}

struct EigenAt {
    values: Vec<f64>,
    vectors: Vec<Vec<f64>>,
}

fn eigen_at<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    s: &State,
    opts: &PathOptions,
    fixed: Option<&[bool]>,
    warnings: &mut Vec<String>,
) -> Option<EigenAt> {
    if let Err(e) = tangent.assemble(problem, &s.u, s.lambda) {
        warnings.push(format!("critical point: eigen estimate skipped: {e}"));
        return None;
    }
    match full_tangent_eigen(
        tangent,
        None,
        fixed,
        opts.eigen_count.max(1),
        opts.eigen_iterations,
    ) {
        Ok(e) if !e.values.is_empty() => {
            let mut idx: Vec<usize> = (0..e.values.len()).collect();
            idx.sort_by(|&a, &b| e.values[a].abs().total_cmp(&e.values[b].abs()));
            Some(EigenAt {
                values: idx.iter().map(|&i| e.values[i]).collect(),
                vectors: idx
                    .iter()
                    .map(|&i| e.vectors.get(i).cloned().unwrap_or_default())
                    .collect(),
            })
        }
        Ok(_) => None,
        Err(err) => {
            warnings.push(format!(
                "critical point: eigen estimate failed: {}",
                linalg_text(&err)
            ));
            None
        }
    }
}

/// Locates (optionally) and classifies the critical point between two converged states with
/// different negative counts. Leaves `tangent` in an unspecified state.
#[allow(clippy::too_many_arguments)]
pub(crate) fn analyze_critical<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    lo0: &State,
    hi0: &State,
    between: (usize, usize),
    detected_by: Detection,
    opts: &PathOptions,
    res: &mut PathResult,
) -> CriticalPoint {
    let n_before = lo0.negative.unwrap_or(0);
    let n_after = hi0.negative.unwrap_or(0);
    let fixed: Option<Vec<bool>> = problem.fixed_dofs().map(|f| f.to_vec());
    let Bracket {
        lo,
        hi,
        bisections,
        located,
    } = if opts.locate_critical {
        locate(problem, tangent, lo0, hi0, between, opts, res)
    } else {
        Bracket {
            lo: lo0.clone(),
            hi: hi0.clone(),
            bisections: 0,
            located: false,
        }
    };
    let fx = fixed.as_deref();
    let e_lo = eigen_at(problem, tangent, &lo, opts, fx, &mut res.warnings);
    let e_hi = eigen_at(problem, tangent, &hi, opts, fx, &mut res.warnings);
    let mu = |e: &Option<EigenAt>| e.as_ref().and_then(|e| e.values.first().copied());
    let (mu_lo, mu_hi) = (mu(&e_lo), mu(&e_hi));
    let t = match (mu_lo, mu_hi) {
        (Some(a), Some(b)) if a * b < 0.0 => a / (a - b),
        _ => 0.5,
    };
    let u_estimate: Vec<f64> =
        lo.u.iter()
            .zip(&hi.u)
            .map(|(a, b)| a + t * (b - a))
            .collect();
    let use_hi = match (mu_lo, mu_hi) {
        (Some(a), Some(b)) => b.abs() < a.abs(),
        (None, Some(_)) => true,
        _ => false,
    };
    let chord: Vec<f64> = hi.u.iter().zip(&lo.u).map(|(b, a)| b - a).collect();
    let slope_lo = e_lo.as_ref().and_then(|e| {
        let phi = e.vectors.first()?;
        load_slope(*e.values.first()?, phi, &chord, &lo.q)
    });
    let (eig, near) = if use_hi { (e_hi, &hi) } else { (e_lo, &lo) };
    let m = n_after.abs_diff(n_before).max(1);
    let (nearest_pairs, rho) = null_space(eig, m, &near.q);
    let kind = kind_of(rho, opts.limit_point_threshold);
    let eigen_crossing = matches!((mu_lo, mu_hi), (Some(a), Some(b)) if a * b < 0.0);
    let lambda_estimate = if kind == CriticalKind::LimitPoint {
        limit_point_load(
            lo.lambda,
            hi.lambda,
            eigen_crossing.then_some(t),
            slope_lo,
            t,
        )
    } else {
        lo.lambda + t * (hi.lambda - lo.lambda)
    };
    CriticalPoint {
        between,
        kind,
        lambda_estimate,
        u_estimate,
        negative_before: n_before,
        negative_after: n_after,
        null_vector_load_projection: rho,
        eigenvalues: nearest_pairs.values,
        null_vectors: nearest_pairs.vectors,
        bracket_lambda: (lo.lambda, hi.lambda),
        located,
        bisections,
        detected_by,
        nearest_u: near.u.clone(),
        nearest_lambda: near.lambda,
    }
}

/// A limit point where the load projection `ρ` of the null vectors reaches `threshold`,
/// else a bifurcation; unknown without a finite `ρ`.
fn kind_of(rho: Option<f64>, threshold: f64) -> CriticalKind {
    match rho {
        Some(r) if r.is_finite() && r >= threshold => CriticalKind::LimitPoint,
        Some(r) if r.is_finite() => CriticalKind::Bifurcation,
        _ => CriticalKind::Unknown,
    }
}

/// The `m` eigenpairs nearest zero of `eig` (at the bracket end nearest singularity) and the
/// load projection `ρ = √(Σ_j (φ_j·q)² / ‖φ_j‖²) / ‖q‖` of their vectors (None if `q` or a
/// vector is zero or not finite).
fn null_space(eig: Option<EigenAt>, m: usize, q: &[f64]) -> (EigenAt, Option<f64>) {
    let qn = norm(q);
    match eig {
        Some(e) => {
            let k = m.min(e.values.len());
            let vals = e.values[..k].to_vec();
            let vecs = e.vectors[..k].to_vec();
            let mut s2 = 0.0;
            let mut ok = qn > 0.0 && qn.is_finite();
            for v in &vecs {
                let vn = norm(v);
                if vn > 0.0 && v.len() == q.len() {
                    s2 += (dot(v, q) / vn).powi(2);
                } else {
                    ok = false;
                }
            }
            let rho = if ok { Some(s2.sqrt() / qn) } else { None };
            let pairs = EigenAt {
                values: vals,
                vectors: vecs,
            };
            (pairs, rho)
        }
        None => {
            let none = EigenAt {
                values: Vec::new(),
                vectors: Vec::new(),
            };
            (none, None)
        }
    }
}

/// The bracket of a critical point: equilibria with the old (`lo`) and the new negative
/// count (`hi`), and how the bisection went.
struct Bracket {
    lo: State,
    hi: State,
    /// Number of bisection solves done.
    bisections: usize,
    /// Whether the bracket is narrower than `critical_tolerance`.
    located: bool,
}

/// Bisection of the step between `lo0` and `hi0` on the negative count (see the module docs,
/// location); a bisection that stops short of the tolerance after a failed solve is a
/// warning.
fn locate<P: Problem + ?Sized>(
    problem: &mut P,
    tangent: &mut Tangent,
    lo0: &State,
    hi0: &State,
    between: (usize, usize),
    opts: &PathOptions,
    res: &mut PathResult,
) -> Bracket {
    let n_before = lo0.negative.unwrap_or(0);
    let mut lo = lo0.clone();
    let mut hi = hi0.clone();
    let mut bisections = 0;
    let mut solver = BisectionSolver::new(problem, tangent, lo0, hi0, between, opts, res);
    let (du_norm, dl) = (solver.du_norm, solver.dl);
    let (mut tlo, mut thi) = (0.0f64, 1.0f64);
    // 1: bisect; halved after each failed solve (retry nearer the stable end)
    let mut retry_fraction = 1.0f64;
    let mut last_error = None;
    while (du_norm > 0.0 || dl != 0.0)
        && thi - tlo > opts.critical_tolerance
        && bisections < opts.max_bisections
    {
        let t = tlo + 0.5 * retry_fraction * (thi - tlo);
        // predictor on the chord of the current bracket (lo at tlo, hi at thi)
        let w = (t - tlo) / (thi - tlo);
        let up: Vec<f64> =
            lo.u.iter()
                .zip(&hi.u)
                .map(|(a, b)| a + w * (b - a))
                .collect();
        let lp = lo.lambda + w * (hi.lambda - lo.lambda);
        bisections += 1;
        let Some(outcome) = solver.solve_at(t, &up, lp) else {
            break;
        };
        match outcome {
            Ok(o) => {
                let s = State::from_outcome(o);
                solver.res.total_iterations += s.iterations;
                retry_fraction = 1.0;
                match s.negative {
                    Some(k) if k == n_before => {
                        lo = s;
                        tlo = t;
                    }
                    Some(_) => {
                        hi = s;
                        thi = t;
                    }
                    None => break,
                }
            }
            Err(e) => {
                last_error = Some(e);
                retry_fraction *= 0.5;
                if 0.5 * retry_fraction * (thi - tlo) <= 0.5 * opts.critical_tolerance {
                    break;
                }
            }
        }
    }
    let located = thi - tlo <= opts.critical_tolerance;
    if let (false, Some(e)) = (located, last_error) {
        solver.res.warnings.push(format!(
            "critical point between points {} and {}: bisection stopped with the bracket at \
             {:.3e} of the step: {e}",
            between.0,
            between.1,
            thi - tlo
        ));
    }
    Bracket {
        lo,
        hi,
        bisections,
        located,
    }
}

/// The equilibria at bracket parameters `θ` of a bisection from `x_lo`.
struct BisectionSolver<'a, P: Problem + ?Sized> {
    problem: &'a mut P,
    tangent: &'a mut Tangent,
    lo0: &'a State,
    res: &'a mut PathResult,
    /// `opts.newton` with the inertia computed at the bisection points themselves.
    newton: NewtonOptions,
    /// `‖u_hi - u_lo‖` and `λ_hi - λ_lo` of the step.
    du_norm: f64,
    dl: f64,
    /// "Forward" from `x_lo`: the path's incoming increment there, else the chord.
    forward: Vec<f64>,
}

impl<'a, P: Problem + ?Sized> BisectionSolver<'a, P> {
    fn new(
        problem: &'a mut P,
        tangent: &'a mut Tangent,
        lo0: &'a State,
        hi0: &State,
        between: (usize, usize),
        opts: &PathOptions,
        res: &'a mut PathResult,
    ) -> Self {
        let du: Vec<f64> = hi0.u.iter().zip(&lo0.u).map(|(a, b)| a - b).collect();
        let dl = hi0.lambda - lo0.lambda;
        let du_norm = norm(&du);
        // "forward" from x_lo: along the path's incoming increment at x_lo (the previous point
        // of the same branch), else along the chord
        let incoming: Option<Vec<f64>> = between
            .0
            .checked_sub(1)
            .and_then(|k| Some((res.points.get(k)?, res.points.get(between.0)?)))
            .filter(|(p, q)| p.branch == q.branch && p.u.len() == lo0.u.len())
            .map(|(p, _)| lo0.u.iter().zip(&p.u).map(|(a, b)| a - b).collect())
            .filter(|v: &Vec<f64>| norm(v) > 0.0);
        let forward = incoming.unwrap_or_else(|| du.clone());
        let mut newton = opts.newton;
        newton.compute_inertia = true;
        // The bracket is located by the inertia at the bisection points themselves.
        newton.inertia_from_last_factorization = false;
        Self {
            problem,
            tangent,
            lo0,
            res,
            newton,
            du_norm,
            dl,
            forward,
        }
    }

    /// The equilibrium at `θ = t` from the predictor `(up, lp)`: on the cylinder
    /// `‖u - u_lo‖ = t ‖Δu‖`, else (no intersection, or `Δu = 0`) at the load `lp`; a root
    /// behind `x_lo` is a failed solve. None if there is nothing to solve.
    fn solve_at(
        &mut self,
        t: f64,
        up: &[f64],
        lp: f64,
    ) -> Option<Result<NewtonOutcome, SolveError>> {
        let (lo0, du_norm, newton) = (self.lo0, self.du_norm, &self.newton);
        let cylinder = if du_norm > 0.0 {
            // cylinder ‖u - u_lo‖ = t ‖Δu‖ around the first bracket point
            let mut c = ArcLengthConstraint::new(ArcLengthKind::Cylindrical, t * du_norm, 0.0);
            Some(newton_core(
                self.problem,
                self.tangent,
                &lo0.u,
                lo0.lambda,
                up,
                lp,
                Some(&mut c),
                newton,
                None,
            ))
        } else {
            None
        };
        // Near a multiple bifurcation the cylinder may have no real intersection with the
        // path; a path that is monotone in the load factor is then bisected in λ.
        let outcome = if let Some(Ok(o)) = cylinder {
            Ok(o)
        } else if self.dl == 0.0 {
            cylinder?
        } else {
            let mut c = LoadControl { target: lp };
            newton_core(
                self.problem,
                self.tangent,
                &lo0.u,
                lo0.lambda,
                up,
                lp,
                Some(&mut c),
                newton,
                None,
            )
        };
        // The cylinder also cuts the path behind `x_lo` (the part already traced): a
        // root there has `(u - u_lo)·d <= 0` and is not in the bracket.
        let forward = &self.forward;
        Some(match outcome {
            Ok(o) if du_norm > 0.0 && dot(&o.u, forward) - dot(&lo0.u, forward) <= 0.0 => {
                self.res.total_iterations += o.report.iterations;
                Err(SolveError::NotConverged {
                    step: None,
                    iteration: o.report.iterations,
                    lambda: o.lambda,
                    residual_norm: 0.0,
                    reason: "the equilibrium found lies behind the bracket start".into(),
                })
            }
            other => other,
        })
    }
}

/// Load factor at a limit point bracketed by equilibria with load factors `l_lo` (parameter
/// 0) and `l_hi` (parameter 1), from a parabola `λ(t)` through both ends (module doc):
/// with its vertex at `t_star` when `|1 - 2 t*| >= 0.1`; otherwise with the slope `slope_lo`
/// (`dλ/dt` at the stable end) when known and its vertex inside the bracket; otherwise the
/// linear interpolation at `t`.
fn limit_point_load(
    l_lo: f64,
    l_hi: f64,
    t_star: Option<f64>,
    slope_lo: Option<f64>,
    t: f64,
) -> f64 {
    if let Some(ts) = t_star.filter(|ts| (1.0 - 2.0 * ts).abs() >= 0.1) {
        let a = (l_lo - l_hi) / (1.0 - 2.0 * ts);
        return l_lo + a * ts * ts;
    }
    if let Some(s) = slope_lo {
        // λ(t) = λ_lo + s t - a t², λ(1) = λ_hi
        let a = l_lo + s - l_hi;
        let tv = s / (2.0 * a);
        if a != 0.0 && tv.is_finite() && (0.0..=1.0).contains(&tv) {
            return l_lo + 0.5 * s * tv;
        }
    }
    l_lo + t * (l_hi - l_lo)
}

/// `dλ/dt` at a bracket end along the chord `Δu` (per unit bracket parameter), from the
/// tangent equation `K u' = q λ'` projected on the eigenvector `φ` of `K`:
/// `λ' = μ (φ·Δu) / (φ·q)`. None when `φ` is nearly orthogonal to the load.
fn load_slope(mu: f64, phi: &[f64], du: &[f64], q: &[f64]) -> Option<f64> {
    if phi.len() != q.len() || phi.len() != du.len() {
        return None;
    }
    let pq = dot(phi, q);
    // also rejects NaN
    let loaded = pq.abs() > 1e-3 * norm(phi) * norm(q);
    if !loaded {
        return None;
    }
    let s = mu * dot(phi, du) / pq;
    s.is_finite().then_some(s)
}
