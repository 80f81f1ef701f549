//! Line search on the directional residual.
//!
//! Along a Newton direction `(δu, δλ)` the scalar function
//! `φ(s) = δu · r(u + s δu, λ + s δλ)` is driven towards zero (a root, not a minimum of Π,
//! so the search works at saddles of the potential too). The full step `s = 1` is kept when
//! `|φ(1)| ≤ η |φ(0)|` (`η = 0.8` by default). Otherwise:
//!
//! * if `φ(0)` and `φ(1)` have opposite signs, regula falsi with the Illinois modification on
//!   `[0, 1]`;
//! * if they have the same sign and `|φ(1)| > |φ(0)|`, backtracking by halving;
//! * if the full step could not be evaluated at all (e.g. an element inverted), backtracking
//!   by halving until the residual can be evaluated.
//!
//! Trial step lengths are clamped to `[s_min, s_max]` (default `[0.1, 1]`). The best trial
//! (smallest `|φ|`) is used only if it improves on the full step (the search is "not used when
//! not helpful").

/// Line-search settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearchOptions {
    /// Enable the line search.
    pub enabled: bool,
    /// Accept a step once `|φ(s)| ≤ ratio · |φ(0)|`. Default `+∞`: the full Newton step is
    /// kept whenever it can be evaluated, and the search only backtracks from steps that
    /// invert elements. Geometrically stiffening shells overshoot hugely on the first
    /// iterations and plain Newton recovers in a few steps, while `ratio = 0.8` (the
    /// classical choice) was measured to stall there (a cantilever under end shear: 6
    /// iterations without, no convergence in 12 with it).
    pub ratio: f64,
    /// Smallest step length (default 0.1).
    pub min_step: f64,
    /// Largest step length (default 1).
    pub max_step: f64,
    /// Maximum number of extra residual evaluations (default 6).
    pub max_evaluations: usize,
}

impl Default for LineSearchOptions {
    fn default() -> Self {
        Self {
            enabled: true,
            ratio: f64::INFINITY,
            min_step: 0.1,
            max_step: 1.0,
            max_evaluations: 6,
        }
    }
}

/// Outcome of a line search: step length, its payload and whether a step other than 1 was
/// taken.
pub(crate) struct LineSearchResult<T> {
    pub s: f64,
    pub payload: T,
    pub used: bool,
}

/// A bracket `[s_lo, s_hi]` of a sign change of `φ`, with `φ(s_lo)` and `φ(s_hi)`.
type Bracket = (f64, f64, f64, f64);

/// The trials of one search: the evaluations spent and the best trial other than the full step.
struct Search<T, F> {
    phi0: f64,
    /// `|φ|` at which a trial is accepted.
    target: f64,
    smin: f64,
    smax: f64,
    max_evaluations: usize,
    evals: usize,
    /// `(|φ|, s, payload)` of the trial with the smallest finite `|φ|`.
    best: Option<(f64, f64, T)>,
    eval: F,
}

impl<T, F: FnMut(f64) -> Option<(f64, T)>> Search<T, F> {
    /// Evaluates `φ(s)`, keeping the trial when it is the best so far; `None` on failure.
    fn trial(&mut self, s: f64) -> Option<f64> {
        self.evals += 1;
        let (p, t) = (self.eval)(s)?;
        if p.is_finite() && self.best.as_ref().is_none_or(|b| p.abs() < b.0) {
            self.best = Some((p.abs(), s, t));
        }
        Some(p)
    }

    /// Halves the step from 1 until `|φ(s)| ≤ target`, or a sign change brackets a root
    /// (against `φ(0)` or the previous trial), or `s < s_min`.
    fn backtrack(&mut self) -> Option<Bracket> {
        let mut s = 1.0;
        let mut last: Option<(f64, f64)> = None;
        while self.evals < self.max_evaluations {
            s *= 0.5;
            if s < self.smin {
                break;
            }
            let Some(p) = self.trial(s) else { continue };
            if p.abs() <= self.target {
                break;
            }
            if p.is_finite() && p.signum() != self.phi0.signum() {
                // root between 0 and s
                return Some((0.0, self.phi0, s, p));
            }
            if let Some((ls, lpv)) = last {
                if lpv.is_finite() && lpv.signum() != p.signum() {
                    return Some((s, p, ls, lpv));
                }
            }
            last = Some((s, p));
        }
        None
    }

    /// Regula falsi with the Illinois modification on the bracket, until a trial meets the
    /// target, the bracket is shorter than 1e-3 or the evaluations run out.
    fn regula_falsi(&mut self, (mut slo, mut plo, mut shi, mut phi): Bracket) {
        let mut side = 0i32;
        while self.evals < self.max_evaluations {
            if self.best.as_ref().is_some_and(|b| b.0 <= self.target) {
                break;
            }
            let denom = plo - phi;
            if denom == 0.0 || !denom.is_finite() {
                break;
            }
            let s = (slo - plo * (shi - slo) / (phi - plo)).clamp(self.smin, self.smax);
            let Some(pf) = self.trial(s) else { break };
            if !pf.is_finite() {
                break;
            }
            if pf.signum() == plo.signum() {
                slo = s;
                plo = pf;
                if side == -1 {
                    phi *= 0.5;
                }
                side = -1;
            } else {
                shi = s;
                phi = pf;
                if side == 1 {
                    plo *= 0.5;
                }
                side = 1;
            }
            if (shi - slo).abs() < 1e-3 {
                break;
            }
        }
    }
}

/// The full step unless the best trial improves on it (`|φ|` below the full step's).
fn pick<T>(
    best: Option<(f64, f64, T)>,
    full: Option<(f64, T)>,
    full_phi: f64,
) -> Option<LineSearchResult<T>> {
    let full_step = |payload| LineSearchResult {
        s: 1.0,
        payload,
        used: false,
    };
    match (best, full) {
        (Some((bp, s, t)), Some((_, tf))) => Some(if bp < full_phi {
            LineSearchResult {
                s,
                payload: t,
                used: true,
            }
        } else {
            full_step(tf)
        }),
        (Some((_, s, t)), None) => Some(LineSearchResult {
            s,
            payload: t,
            used: true,
        }),
        (None, Some((_, tf))) => Some(full_step(tf)),
        (None, None) => None,
    }
}

/// Runs the line search. `phi0 = φ(0)`, `full` is the evaluation at `s = 1` (None if it
/// failed), `eval(s)` evaluates `φ(s)` and a payload (None on failure).
pub(crate) fn line_search<T>(
    phi0: f64,
    full: Option<(f64, T)>,
    opts: &LineSearchOptions,
    eval: impl FnMut(f64) -> Option<(f64, T)>,
) -> Option<LineSearchResult<T>> {
    let smax = opts.max_step.clamp(1e-3, 1.0);
    let smin = opts.min_step.clamp(1e-6, smax);
    let target = opts.ratio * phi0.abs();
    let needs = match &full {
        None => true,
        Some((p1, _)) => !p1.is_finite() || p1.abs() > target,
    };
    if !opts.enabled || !needs || phi0 == 0.0 || !phi0.is_finite() {
        return full.map(|(_, t)| LineSearchResult {
            s: 1.0,
            payload: t,
            used: false,
        });
    }
    let full_phi = full.as_ref().map(|(p, _)| p.abs()).unwrap_or(f64::INFINITY);
    let mut search = Search {
        phi0,
        target,
        smin,
        smax,
        max_evaluations: opts.max_evaluations,
        evals: 0,
        best: None,
        eval,
    };
    let bracket = match &full {
        Some((p1, _)) if p1.is_finite() && p1.signum() != phi0.signum() => {
            Some((0.0, phi0, 1.0, *p1))
        }
        _ => search.backtrack(),
    };
    if let Some(b) = bracket {
        search.regula_falsi(b);
    }
    pick(search.best, full, full_phi)
}
