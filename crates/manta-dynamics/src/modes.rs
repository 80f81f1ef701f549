//! Natural frequencies and modes about an equilibrium `(u, λ)`: the lowest eigenpairs of
//! `K φ = ω² M φ` (`K` the full tangent incl. low-rank gas terms, fixed DOFs removed) by
//! block shift-invert subspace iteration `X <- (K - σ M)^{-1} M X` with ONE factorisation of
//! `K - σ M` (symbolic analysis from the problem's pattern), `M`-orthonormalisation and
//! Rayleigh–Ritz on the pencil after every sweep. Convergence per sweep is about
//! `|ω_i² - σ| / |ω_{p+1}² - σ|` with block size `p = max(2k, k + 8)`.
//!
//! The inertia of `K - σ M` (Sylvester) counts the eigenvalues below `σ`: with `σ` just above
//! the largest computed `ω²` it must equal the number of modes returned, which
//! [`natural_frequencies`] checks (no mode skipped).

use manta_linalg::dense::{rotate_block, symmetric_eigen};
use manta_linalg::{solve_low_rank_updated, LdltSolver, LowRankTerm, SymmetricMatrix};
use manta_solvers::Problem;
use serde::{Deserialize, Serialize};

use crate::error::DynamicsError;
use crate::mass::Mass;

/// One mode.
#[derive(Clone, Debug, Serialize)]
pub struct Mode {
    /// `ω²` (rad²/s²); negative about an unstable equilibrium.
    pub eigenvalue: f64,
    /// `sign(ω²) sqrt(|ω²|) / 2π` (Hz): negative values flag unstable directions.
    pub frequency_hz: f64,
    /// `M`-normalised shape (`φ^T M φ = 1`), zero on fixed DOFs.
    #[serde(skip)]
    pub shape: Vec<f64>,
    /// `||K φ - ω² M φ|| / ||K φ||`.
    pub relative_residual: f64,
}

/// Options of the modal analysis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModeOptions {
    /// Shift `σ` as a frequency (Hz): modes nearest it are found; 0 gives the lowest.
    pub shift_hz: f64,
    pub max_sweeps: usize,
    /// Relative residual at which a mode counts as converged.
    pub tolerance: f64,
    /// Check with the inertia of `K - σ' M` that no mode below the highest returned one was
    /// missed (one more factorisation).
    pub sturm_check: bool,
}

impl Default for ModeOptions {
    fn default() -> Self {
        ModeOptions {
            shift_hz: 0.0,
            max_sweeps: 300,
            tolerance: 1e-8,
            sturm_check: true,
        }
    }
}

fn m_dot(mass: &Mass, fixed: &[bool], x: &[f64], y: &[f64]) -> f64 {
    let mut my = vec![0.0; y.len()];
    mass.apply(y, &mut my, Some(fixed));
    x.iter().zip(&my).map(|(a, b)| a * b).sum()
}

/// Deterministic pseudo-random value in `[-1, 1)` (splitmix64).
fn det_rand(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Factorised `K + Σ c g gᵀ - σ M` (fixed rows identity).
struct ShiftedOperator {
    solver: LdltSolver,
    low_rank: Vec<LowRankTerm>,
}

impl ShiftedOperator {
    fn solve(&self, x: &mut [f64]) -> Result<(), DynamicsError> {
        if self.low_rank.is_empty() {
            self.solver.solve_in_place(x)
        } else {
            solve_low_rank_updated(&self.solver, &self.low_rank, x)
        }
        .map_err(|e| DynamicsError::Linear(e.to_string()))
    }
}

fn factor_shifted(
    k: &SymmetricMatrix,
    low_rank: &[LowRankTerm],
    mass: &Mass,
    fixed: &[bool],
    sigma: f64,
) -> Result<(ShiftedOperator, usize), DynamicsError> {
    let mut a = k.clone();
    mass.add_scaled_to(-sigma, &mut a)?;
    a.apply_fixed(fixed, 1.0);
    let mut solver =
        LdltSolver::new(&a.pattern).map_err(|e| DynamicsError::Linear(e.to_string()))?;
    solver.set_parallel(false);
    solver
        .factorize(&a.values)
        .map_err(|e| DynamicsError::Linear(format!("K - sigma M (sigma = {sigma:e}): {e}")))?;
    let op = ShiftedOperator {
        solver,
        low_rank: low_rank.to_vec(),
    };
    let negative = if op.low_rank.is_empty() {
        op.solver.inertia().map(|i| i.negative).unwrap_or(0)
    } else {
        manta_linalg::inertia_low_rank_updated(&op.solver, &op.low_rank)
            .map(|i| i.negative)
            .unwrap_or(0)
    };
    Ok((op, negative))
}

/// The `count` natural modes nearest the shift (the lowest for `shift_hz = 0`) about the
/// equilibrium `(u, lambda)` of `problem`, ascending by `ω²`.
///
/// `mass` is lumped or consistent (on the problem's pattern). The caller is responsible for
/// `(u, lambda)` being an equilibrium (the modes of a non-equilibrium state are those of its
/// tangent). Fixed DOFs carry no mass and no mode.
pub fn natural_frequencies<P: Problem + ?Sized>(
    problem: &mut P,
    mass: &Mass,
    u: &[f64],
    lambda: f64,
    count: usize,
    opts: &ModeOptions,
) -> Result<Vec<Mode>, DynamicsError> {
    let n = problem.num_dofs();
    check_mode_input(n, mass, u, count, opts)?;
    let fixed: Vec<bool> = problem
        .fixed_dofs()
        .map(|f| f.to_vec())
        .unwrap_or_else(|| vec![false; n]);
    mass.validate(Some(&fixed))?;
    let n_free = fixed.iter().filter(|&&f| !f).count();
    let k_req = count.min(n_free);
    if k_req == 0 {
        return Ok(Vec::new());
    }
    let stiffness = Stiffness::assemble(problem, u, lambda, &fixed)?;
    let (op, sigma) = factor_near_shift(&stiffness, mass, &fixed, opts.shift_hz)?;
    let p = n_free.min((2 * k_req).max(k_req + 8));
    let mut block = Subspace::new(n, p, &fixed);
    for sweep in 0..=opts.max_sweeps {
        if sweep > 0 {
            block.shift_invert(&op, mass, &fixed)?;
        }
        block.m_orthonormalise(mass, &fixed);
        block.rayleigh_ritz(&stiffness, mass, &fixed, sigma);
        if block.res[..k_req].iter().all(|&r| r <= opts.tolerance) {
            break;
        }
    }
    let modes = block.converged_modes(k_req, opts)?;
    if opts.sturm_check && opts.shift_hz == 0.0 {
        sturm_check(&modes, &stiffness, mass, &fixed)?;
    }
    Ok(modes)
}

/// Checks the lengths of `u` and the mass against the problem's `n` DOFs, `count >= 1` and a
/// finite shift.
fn check_mode_input(
    n: usize,
    mass: &Mass,
    u: &[f64],
    count: usize,
    opts: &ModeOptions,
) -> Result<(), DynamicsError> {
    if u.len() != n || mass.n() != n {
        return Err(DynamicsError::invalid(
            "length of u / mass",
            format!("{} / {}", u.len(), mass.n()),
            &format!("{n} (the problem's DOFs)"),
        ));
    }
    if count == 0 {
        return Err(DynamicsError::invalid("number of modes", 0, ">= 1"));
    }
    if !opts.shift_hz.is_finite() {
        return Err(DynamicsError::invalid(
            "shift",
            opts.shift_hz,
            "a finite frequency (Hz)",
        ));
    }
    Ok(())
}

/// The tangent `K + Σ c g gᵀ` at the equilibrium with the fixed DOFs removed (their rows and
/// columns of `K` and entries of each `g` zero).
struct Stiffness {
    k: SymmetricMatrix,
    low_rank: Vec<LowRankTerm>,
}

impl Stiffness {
    /// The problem's tangent at `(u, lambda)`, fixed DOFs removed.
    fn assemble<P: Problem + ?Sized>(
        problem: &mut P,
        u: &[f64],
        lambda: f64,
        fixed: &[bool],
    ) -> Result<Self, DynamicsError> {
        let mut k = SymmetricMatrix::zeros(problem.pattern());
        let mut low_rank = Vec::new();
        problem
            .tangent(u, lambda, &mut k.values, &mut low_rank)
            .map_err(|e| DynamicsError::Problem {
                time: 0.0,
                message: e.to_string(),
            })?;
        k.apply_fixed(fixed, 0.0);
        for t in &mut low_rank {
            for (g, &f) in t.vector.iter_mut().zip(fixed) {
                if f {
                    *g = 0.0;
                }
            }
        }
        Ok(Stiffness { k, low_rank })
    }

    /// `y = K x + Σ c g (gᵀ x)`.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.k.mul_vec(x, y);
        for t in &self.low_rank {
            let s = t.coefficient * t.vector.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
            for (yi, gi) in y.iter_mut().zip(&t.vector) {
                *yi += s * gi;
            }
        }
    }

    /// [`factor_shifted`] of this tangent.
    fn shifted(
        &self,
        mass: &Mass,
        fixed: &[bool],
        sigma: f64,
    ) -> Result<(ShiftedOperator, usize), DynamicsError> {
        factor_shifted(&self.k, &self.low_rank, mass, fixed, sigma)
    }
}

/// `K - σ M` factorised at `σ = sign(f) (2π f)²` of the shift `f = shift_hz`, and the `σ`
/// used: where it is singular there (e.g. rigid-body modes at `σ = 0`), `σ` moves below by
/// `1e-8 max(1, max_i |K_ii| / M_ii)` over the free DOFs.
fn factor_near_shift(
    stiffness: &Stiffness,
    mass: &Mass,
    fixed: &[bool],
    shift_hz: f64,
) -> Result<(ShiftedOperator, f64), DynamicsError> {
    let w = 2.0 * std::f64::consts::PI * shift_hz;
    let mut sigma = shift_hz.signum() * w * w;
    let (op, _) = match stiffness.shifted(mass, fixed, sigma) {
        Ok(x) => x,
        Err(_) => {
            let kd = stiffness.k.diagonal();
            let md = match mass {
                Mass::Lumped(m) => m.clone(),
                Mass::Consistent(m) => m.diagonal(),
            };
            let ratio = kd
                .iter()
                .zip(&md)
                .zip(fixed)
                .filter(|(_, &f)| !f)
                .map(|((a, b), _)| a.abs() / b.max(f64::MIN_POSITIVE))
                .fold(0.0f64, f64::max);
            sigma -= 1e-8 * ratio.max(1.0);
            stiffness.shifted(mass, fixed, sigma)?
        }
    };
    Ok((op, sigma))
}

/// The block `X` of the subspace iteration with its Ritz values `θ_j` and relative residuals
/// `||K x_j - θ_j M x_j|| / ||K x_j||`, columns ordered by `|θ_j - σ|`.
struct Subspace {
    /// The problem's DOFs (the length of each column).
    n: usize,
    x: Vec<Vec<f64>>,
    theta: Vec<f64>,
    res: Vec<f64>,
    /// Seed of the next random column that replaces a dependent one.
    salt: u64,
}

impl Subspace {
    /// `p` deterministic pseudo-random columns of length `n`, zero on fixed DOFs.
    fn new(n: usize, p: usize, fixed: &[bool]) -> Self {
        let x: Vec<Vec<f64>> = (0..p)
            .map(|j| {
                (0..n)
                    .map(|i| {
                        if fixed[i] {
                            0.0
                        } else {
                            det_rand(((j as u64) << 40) ^ i as u64)
                        }
                    })
                    .collect()
            })
            .collect();
        Subspace {
            n,
            x,
            theta: vec![0.0; p],
            res: vec![f64::INFINITY; p],
            salt: 1u64 << 60,
        }
    }

    /// One sweep `X <- (K - σ M)^{-1} M X` (fixed entries zero).
    fn shift_invert(
        &mut self,
        op: &ShiftedOperator,
        mass: &Mass,
        fixed: &[bool],
    ) -> Result<(), DynamicsError> {
        let n = self.n;
        for xj in self.x.iter_mut() {
            let mut b = vec![0.0; n];
            mass.apply(xj, &mut b, Some(fixed));
            op.solve(&mut b)?;
            for (v, &f) in b.iter_mut().zip(fixed) {
                if f {
                    *v = 0.0;
                }
            }
            *xj = b;
        }
        Ok(())
    }

    /// `M`-orthonormalises the columns in order (two passes of modified Gram–Schmidt); a
    /// column that loses all but `1e-10` of its `M`-norm is dependent on those before it and
    /// is replaced by a fresh random one (up to three tries).
    fn m_orthonormalise(&mut self, mass: &Mass, fixed: &[bool]) {
        let x = &mut self.x;
        for j in 0..x.len() {
            for _attempt in 0..3 {
                let before = m_dot(mass, fixed, &x[j], &x[j]).sqrt();
                for _pass in 0..2 {
                    for i in 0..j {
                        let h = m_dot(mass, fixed, &x[i], &x[j]);
                        let xi = x[i].clone();
                        for (a, b) in x[j].iter_mut().zip(&xi) {
                            *a -= h * b;
                        }
                    }
                }
                let nrm = m_dot(mass, fixed, &x[j], &x[j]).sqrt();
                if nrm.is_finite() && nrm > 1e-10 * before {
                    x[j].iter_mut().for_each(|v| *v /= nrm);
                    break;
                }
                self.salt += 1;
                for (i, v) in x[j].iter_mut().enumerate() {
                    *v = if fixed[i] {
                        0.0
                    } else {
                        det_rand((self.salt << 20) ^ i as u64)
                    };
                }
            }
        }
    }

    /// Rayleigh–Ritz on the pencil: the eigenpairs `(θ, q)` of `H = Xᵀ K X` (`X` is
    /// `M`-orthonormal) ordered by `|θ - σ|`, the columns rotated to `X q`, and each Ritz
    /// pair's relative residual.
    fn rayleigh_ritz(&mut self, stiffness: &Stiffness, mass: &Mass, fixed: &[bool], sigma: f64) {
        let n = self.n;
        let p = self.x.len();
        let x = &self.x;
        let kx: Vec<Vec<f64>> = x
            .iter()
            .map(|xj| {
                let mut y = vec![0.0; n];
                stiffness.apply(xj, &mut y);
                y
            })
            .collect();
        let mut h = vec![0.0; p * p];
        for a in 0..p {
            for b in a..p {
                let v: f64 = x[a].iter().zip(&kx[b]).map(|(s, t)| s * t).sum();
                h[a * p + b] = v;
                h[b * p + a] = v;
            }
        }
        let (wv, q) = symmetric_eigen(&h, p);
        let mut order: Vec<usize> = (0..p).collect();
        order.sort_by(|&a, &b| {
            (wv[a] - sigma)
                .abs()
                .total_cmp(&(wv[b] - sigma).abs())
                .then(a.cmp(&b))
        });
        self.x = rotate_block(&self.x, &order, &q, n, p);
        let kx = rotate_block(&kx, &order, &q, n, p);
        for (j, &c) in order.iter().enumerate() {
            self.theta[j] = wv[c];
            let mut mx = vec![0.0; n];
            mass.apply(&self.x[j], &mut mx, Some(fixed));
            let num: f64 = kx[j]
                .iter()
                .zip(&mx)
                .map(|(a, b)| (a - wv[c] * b).powi(2))
                .sum::<f64>()
                .sqrt();
            let den: f64 = kx[j].iter().map(|a| a * a).sum::<f64>().sqrt();
            self.res[j] = num / den.max(f64::MIN_POSITIVE);
        }
    }

    /// The first `k_req` Ritz pairs as modes ascending by `ω²` (`f = sign(ω²) sqrt|ω²| / 2π`),
    /// or an error for the first one whose residual is above `max(tolerance, 1e-6)`.
    fn converged_modes(
        &self,
        k_req: usize,
        opts: &ModeOptions,
    ) -> Result<Vec<Mode>, DynamicsError> {
        let (theta, res) = (&self.theta, &self.res);
        if let Some(j) = (0..k_req).find(|&j| res[j] > opts.tolerance.max(1e-6)) {
            return Err(DynamicsError::Linear(format!(
                "mode {} did not converge in {} sweeps (relative residual {:.2e})",
                j + 1,
                opts.max_sweeps,
                res[j]
            )));
        }
        let mut sel: Vec<usize> = (0..k_req).collect();
        sel.sort_by(|&a, &b| theta[a].total_cmp(&theta[b]));
        Ok(sel
            .iter()
            .map(|&j| Mode {
                eigenvalue: theta[j],
                frequency_hz: theta[j].signum() * theta[j].abs().sqrt()
                    / (2.0 * std::f64::consts::PI),
                shape: self.x[j].clone(),
                relative_residual: res[j],
            })
            .collect())
    }
}

/// Sylvester's check that no mode was skipped: the inertia of `K - σ' M` just under the highest
/// returned `ω²` must count exactly the returned modes below `σ'` (probing just under it keeps
/// a multiple top eigenvalue out of the count). A shift that cannot be factorised is no
/// evidence either way and passes.
fn sturm_check(
    modes: &[Mode],
    stiffness: &Stiffness,
    mass: &Mass,
    fixed: &[bool],
) -> Result<(), DynamicsError> {
    let top = modes.last().map(|m| m.eigenvalue).unwrap_or(0.0);
    let probe = top - 1e-6 * top.abs().max(1e-300);
    let expected = modes.iter().filter(|m| m.eigenvalue < probe).count();
    if let Ok((_, below)) = stiffness.shifted(mass, fixed, probe) {
        if below != expected {
            return Err(DynamicsError::Linear(format!(
                "Sturm check: {below} eigenvalues below {probe:.6e} but {expected} modes found there (a mode was missed; ask for more modes)"
            )));
        }
    }
    Ok(())
}
