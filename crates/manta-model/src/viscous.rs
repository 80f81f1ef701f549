//! Kelvin–Voigt viscosity of the shell: an objective, rate-dependent internal force.
//!
//! With `ε = (E, κ)` the element's strain measures (membrane Green strain and change of the
//! second fundamental form, Voigt with engineering shear, see [`crate::kl_triangle`]) and
//! `B(x) = ∂ε/∂x`, the strain rates are `ε̇ = B(x) v`. The viscous stresses are the elastic
//! moduli times the relaxation time `τ` (s) times the rates,
//!
//! `S_v = τ C Ė` (per unit area `t C`),  `m_v = τ (t³/12) D̃ κ̇`,
//!
//! with `C` the material's initial plane-stress tangent and `D̃` the element's bending moduli
//! (condensed for moment-free edges, as in the elastic element). The nodal force is
//!
//! `f_v(x, v) = A [Bₘᵀ t S_v + B_bᵀ m_v] = τ Bᵀ(x) Ĉ B(x) v`  (`Ĉ = A diag(t C, t³/12 D̃)`),
//!
//! the *material* part of the tangent times the velocity only (no geometric stiffness).
//! Green strain and `κ = n · G - b_ref` are invariant under rigid motions, so `B(x) v = 0` for
//! every rigid velocity `v = w + ω × x` at ANY configuration `x`: the force is objective,
//! unlike the Rayleigh term `β K₀ v` whose `K₀` belongs to the initial configuration. Its
//! power `v · f_v = τ ε̇ᵀ Ĉ ε̇ ≥ 0` is the dissipation. About an unstressed reference state
//! `f_v = τ K₀ v`: modal damping ratio `ζ = τ ω / 2` for small vibrations.
//!
//! Exact derivatives, with `σ = τ Ĉ B v` and `H_c = ∂² ε_c / ∂x²`:
//!
//! * `∂f_v/∂v = τ Bᵀ Ĉ B` (symmetric, positive semi-definite);
//! * `∂f_v/∂x = Σ_c σ_c H_c + τ Bᵀ Ĉ [H v]`, where `[H v]` has rows `(H_c v)ᵀ`: a symmetric
//!   "geometric" part and an unsymmetric one.
//!
//! [`KelvinVoigt::add_tangent`] assembles `c_x Σ σ_c H_c + c_v τ Bᵀ Ĉ B` on the model's
//! symmetric pattern (the unsymmetric part is of order `τ |ε̇|` relative to the kept one and is
//! left to the Newton iteration); [`KelvinVoigt::jacobians`] gives all three parts densely for
//! small models (finite-difference checks).
//!
//! Bending derivatives are the elastic element's own ([`crate::second_form`]): `B_b = ∂b/∂x`
//! and `Σ_c μ_c ∂²b_c` for any weights `μ`. The rigid folds ([`crate::Crease`]) and cavities
//! carry no viscosity. Velocities of fixed DOFs are whatever the caller passes (the
//! integrators pass 0).

use manta_linalg::{Assembler, LocalContribution};

use crate::kl_triangle::KlTriangle;
use crate::model::ShellModel;
use crate::second_form::SecondForm;
use crate::ModelError;

/// Kelvin–Voigt viscosity of a [`ShellModel`] with relaxation time `tau` (s).
pub struct KelvinVoigt {
    tau: f64,
    assembler: Assembler,
    /// Position in the model's pattern of every entry of ours.
    map: Vec<usize>,
    /// Elements of the model it was built for.
    elements: usize,
}

/// Dense Jacobians of the viscous force (row-major `n x n`, all DOFs).
#[derive(Clone, Debug)]
pub struct ViscousJacobians {
    pub n: usize,
    /// `Σ_c σ_c H_c`.
    pub position_symmetric: Vec<f64>,
    /// `τ Bᵀ Ĉ [H v]`.
    pub position_unsymmetric: Vec<f64>,
    /// `τ Bᵀ Ĉ B`.
    pub velocity: Vec<f64>,
}

/// What one element evaluation produces.
struct Want {
    tangent: Option<(f64, f64)>,
    dense: bool,
}

/// Element results in local DOF order (`nd x nd` row-major blocks).
#[derive(Default)]
struct ElementViscous {
    force: Vec<f64>,
    /// `c_x Σ σ H + c_v τ Bᵀ Ĉ B`
    tangent: Vec<f64>,
    sym: Vec<f64>,
    unsym: Vec<f64>,
    vel: Vec<f64>,
}

impl KelvinVoigt {
    /// Viscosity with relaxation time `tau >= 0` (s) for the elements of `model`.
    pub fn new(model: &ShellModel, tau: f64) -> Result<Self, ModelError> {
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(ModelError::invalid(
                "viscous relaxation time tau",
                tau,
                "a finite value >= 0 s",
            ));
        }
        let nodes: Vec<Vec<usize>> = model.elements.iter().map(|e| e.nodes.clone()).collect();
        let assembler = Assembler::new(model.num_nodes(), 3, nodes);
        let ours = assembler.pattern();
        let theirs = model_pattern(model);
        let mut map = Vec::with_capacity(ours.nnz());
        for col in 0..ours.n() {
            for k in ours.col_ptr()[col]..ours.col_ptr()[col + 1] {
                let row = ours.row_idx()[k];
                map.push(theirs.position(row, col).ok_or_else(|| {
                    ModelError::Mesh(format!(
                        "viscosity: entry ({row}, {col}) missing from the model's pattern"
                    ))
                })?);
            }
        }
        Ok(KelvinVoigt {
            tau,
            assembler,
            map,
            elements: model.elements.len(),
        })
    }

    pub fn tau(&self) -> f64 {
        self.tau
    }

    fn check(&self, model: &ShellModel, u: &[f64], v: &[f64]) -> Result<(), ModelError> {
        let n = 3 * model.num_nodes();
        if model.elements.len() != self.elements || u.len() != n || v.len() != n {
            return Err(ModelError::invalid(
                "viscosity model size",
                format!(
                    "{} elements, {} / {} DOFs",
                    model.elements.len(),
                    u.len(),
                    v.len()
                ),
                &format!(
                    "the model it was built for ({} elements, {n} DOFs)",
                    self.elements
                ),
            ));
        }
        Ok(())
    }

    /// Viscous force `f_v(x(u, λ), v)` on all DOFs (N).
    pub fn force(
        &self,
        model: &ShellModel,
        u: &[f64],
        v: &[f64],
        lambda: f64,
    ) -> Result<Vec<f64>, ModelError> {
        self.check(model, u, v)?;
        let x = model.positions(u, lambda);
        let mut f = vec![0.0; u.len()];
        self.assembler.assemble(&mut f, None, |e, local| {
            let r = self.element(
                model,
                e,
                &x,
                v,
                &Want {
                    tangent: None,
                    dense: false,
                },
            )?;
            local.gradient.copy_from_slice(&r.force);
            Ok::<(), ModelError>(())
        })?;
        Ok(f)
    }

    /// Adds `c_x Σ σ_c H_c + c_v τ Bᵀ Ĉ B` (module doc) to `values` on the model's pattern
    /// (all DOFs; the caller applies its supports).
    #[allow(clippy::too_many_arguments)]
    pub fn add_tangent(
        &self,
        model: &ShellModel,
        u: &[f64],
        v: &[f64],
        lambda: f64,
        c_x: f64,
        c_v: f64,
        values: &mut [f64],
    ) -> Result<(), ModelError> {
        self.check(model, u, v)?;
        let x = model.positions(u, lambda);
        let mut g = vec![0.0; u.len()];
        let mut ours = vec![0.0; self.assembler.pattern().nnz()];
        let want = Want {
            tangent: Some((c_x, c_v)),
            dense: false,
        };
        self.assembler.assemble(
            &mut g,
            Some(&mut ours),
            |e, local: &mut LocalContribution| {
                let r = self.element(model, e, &x, v, &want)?;
                local.hessian.copy_from_slice(&r.tangent);
                Ok::<(), ModelError>(())
            },
        )?;
        for (k, val) in ours.into_iter().enumerate() {
            values[self.map[k]] += val;
        }
        Ok(())
    }

    /// All three exact Jacobian parts, dense (for small models and tests).
    pub fn jacobians(
        &self,
        model: &ShellModel,
        u: &[f64],
        v: &[f64],
        lambda: f64,
    ) -> Result<ViscousJacobians, ModelError> {
        self.check(model, u, v)?;
        let n = u.len();
        let x = model.positions(u, lambda);
        let mut out = ViscousJacobians {
            n,
            position_symmetric: vec![0.0; n * n],
            position_unsymmetric: vec![0.0; n * n],
            velocity: vec![0.0; n * n],
        };
        let want = Want {
            tangent: None,
            dense: true,
        };
        for (e, el) in model.elements.iter().enumerate() {
            let r = self.element(model, e, &x, v, &want)?;
            let nd = 3 * el.nodes.len();
            let dof = |l: usize| 3 * el.nodes[l / 3] + l % 3;
            for a in 0..nd {
                for b in 0..nd {
                    let k = dof(a) * n + dof(b);
                    out.position_symmetric[k] += r.sym[a * nd + b];
                    out.position_unsymmetric[k] += r.unsym[a * nd + b];
                    out.velocity[k] += r.vel[a * nd + b];
                }
            }
        }
        Ok(out)
    }

    /// One element: force, and the requested tangent blocks.
    fn element(
        &self,
        model: &ShellModel,
        e: usize,
        x: &[[f64; 3]],
        v: &[f64],
        want: &Want,
    ) -> Result<ElementViscous, ModelError> {
        let el = &model.elements[e];
        let nd = 3 * el.nodes.len();
        let state = ElementState {
            el,
            xl: el.nodes.iter().map(|&n| x[n]).collect(),
            vl: el
                .nodes
                .iter()
                .flat_map(|&n| [v[3 * n], v[3 * n + 1], v[3 * n + 2]])
                .collect(),
            nd,
            tau: self.tau,
            need_blocks: want.tangent.is_some() || want.dense,
            dense: want.dense,
        };
        let mut out = ElementViscous {
            force: vec![0.0; nd],
            ..Default::default()
        };
        if state.need_blocks {
            out.sym = vec![0.0; nd * nd];
            out.vel = out.sym.clone();
        }
        if want.dense {
            out.unsym = vec![0.0; nd * nd];
        }
        state.add_membrane(&mut out);
        state.add_bending(&mut out)?;
        if let Some((c_x, c_v)) = want.tangent {
            out.tangent = out
                .sym
                .iter()
                .zip(&out.vel)
                .map(|(s, w)| c_x * s + c_v * w)
                .collect();
        }
        if !want.dense {
            out.sym = Vec::new();
            out.vel = Vec::new();
        }
        Ok(out)
    }
}

/// One element's inputs to the viscous kernels: local positions and velocities.
struct ElementState<'a> {
    el: &'a KlTriangle,
    xl: Vec<[f64; 3]>,
    vl: Vec<f64>,
    nd: usize,
    tau: f64,
    /// Tangent blocks `sym` and `vel` wanted.
    need_blocks: bool,
    /// The unsymmetric block wanted too.
    dense: bool,
}

/// `h_c(j, k)` of the membrane strain `E_c = 1/2 sum_jk h_c(j, k) x_j . x_k`, from the
/// shape-function gradients `g`.
fn membrane_hessian_coefficient(g: &[[f64; 2]; 3], c: usize, j: usize, k: usize) -> f64 {
    match c {
        0 => g[j][0] * g[k][0],
        1 => g[j][1] * g[k][1],
        _ => g[j][0] * g[k][1] + g[j][1] * g[k][0],
    }
}

impl ElementState<'_> {
    /// Membrane part: with `B_m = dE/dx` on the three vertices and `C` scaled by `A t`, the
    /// stress `S_v = tau C B_m v` and force `B_mᵀ S_v`, then its tangent blocks.
    fn add_membrane(&self, out: &mut ElementViscous) {
        let (el, xl, vl, tau) = (self.el, &self.xl, &self.vl, self.tau);
        let g = el.grad_n;
        let mut f = [[0.0; 3]; 2];
        for k in 0..3 {
            for a in 0..2 {
                for i in 0..3 {
                    f[a][i] += xl[k][i] * g[k][a];
                }
            }
        }
        // bm[c][3k + i]
        let mut bm = [[0.0; 9]; 3];
        for k in 0..3 {
            for i in 0..3 {
                bm[0][3 * k + i] = g[k][0] * f[0][i];
                bm[1][3 * k + i] = g[k][1] * f[1][i];
                bm[2][3 * k + i] = g[k][0] * f[1][i] + g[k][1] * f[0][i];
            }
        }
        let cm = {
            let c = el.material.linear_tangent();
            let w = el.area * el.thickness;
            c.map(|row| row.map(|x| w * x))
        };
        let rate_m: [f64; 3] =
            std::array::from_fn(|c| (0..9).map(|a| bm[c][a] * vl[a]).sum::<f64>());
        let sig_m: [f64; 3] = std::array::from_fn(|c| {
            tau * (cm[c][0] * rate_m[0] + cm[c][1] * rate_m[1] + cm[c][2] * rate_m[2])
        });
        for a in 0..9 {
            out.force[a] += sig_m[0] * bm[0][a] + sig_m[1] * bm[1][a] + sig_m[2] * bm[2][a];
        }
        if self.need_blocks {
            self.add_membrane_blocks(&bm, &cm, &sig_m, out);
        }
    }

    /// Membrane tangent blocks: `vel += tau B_mᵀ C B_m`, `sym += sum_c S_c H_c` and (dense)
    /// `unsym += tau (C B_m)ᵀ [H v]`.
    fn add_membrane_blocks(
        &self,
        bm: &[[f64; 9]; 3],
        cm: &[[f64; 3]; 3],
        sig_m: &[f64; 3],
        out: &mut ElementViscous,
    ) {
        let (g, vl, tau, nd) = (&self.el.grad_n, &self.vl, self.tau, self.nd);
        let hm = |c: usize, j: usize, k: usize| membrane_hessian_coefficient(g, c, j, k);
        // C B_m rows
        let cbm: [[f64; 9]; 3] = std::array::from_fn(|c| {
            std::array::from_fn(|a| (0..3).map(|d| cm[c][d] * bm[d][a]).sum())
        });
        for a in 0..9 {
            for b in 0..9 {
                out.vel[a * nd + b] += tau * (0..3).map(|c| bm[c][a] * cbm[c][b]).sum::<f64>();
            }
        }
        for j in 0..3 {
            for k in 0..3 {
                let s = (0..3).map(|c| sig_m[c] * hm(c, j, k)).sum::<f64>();
                for p in 0..3 {
                    out.sym[(3 * j + p) * nd + 3 * k + p] += s;
                }
            }
        }
        if self.dense {
            // (H_d v) at (k, q) = sum_l h_d(k, l) v_l[q]
            let hv: [[f64; 9]; 3] = std::array::from_fn(|d| {
                std::array::from_fn(|kq| {
                    (0..3).map(|l| hm(d, kq / 3, l) * vl[3 * l + kq % 3]).sum()
                })
            });
            for a in 0..9 {
                for b in 0..9 {
                    out.unsym[a * nd + b] +=
                        tau * (0..3).map(|d| cbm[d][a] * hv[d][b]).sum::<f64>();
                }
            }
        }
    }

    /// Bending part, with the elastic element's own `B_b = db/dx` and moduli `D~` scaled by
    /// `A t^3 / 12`: moments `m_v = tau D~ B_b v`, force `B_bᵀ m_v`, then its tangent blocks.
    fn add_bending(&self, out: &mut ElementViscous) -> Result<(), ModelError> {
        let (el, vl, tau) = (self.el, &self.vl, self.tau);
        let form = el.second_form_derivatives(&self.xl)?;
        let wb = el.area * el.thickness.powi(3) / 12.0;
        let db = el.bending_moduli.map(|r| r.map(|x| wb * x));
        let rate_b: [f64; 3] = std::array::from_fn(|c| {
            form.gradient
                .iter()
                .zip(vl.chunks_exact(3))
                .map(|(dk, vk)| dk[c][0] * vk[0] + dk[c][1] * vk[1] + dk[c][2] * vk[2])
                .sum()
        });
        let m: [f64; 3] = std::array::from_fn(|c| {
            tau * (db[c][0] * rate_b[0] + db[c][1] * rate_b[1] + db[c][2] * rate_b[2])
        });
        form.add_weighted_gradient(m, &mut out.force);
        if self.need_blocks {
            self.add_bending_blocks(&form, &db, m, out);
        }
        Ok(())
    }

    /// Bending tangent blocks: `vel += tau B_bᵀ D~ B_b`, `sym += sum_c m_c d²b_c` and (dense)
    /// `unsym += tau (D~ B_b)ᵀ [H v]`.
    fn add_bending_blocks(
        &self,
        form: &SecondForm,
        db: &[[f64; 3]; 3],
        m: [f64; 3],
        out: &mut ElementViscous,
    ) {
        let (el, vl, tau, nd) = (self.el, &self.vl, self.tau, self.nd);
        let rows: [Vec<f64>; 3] =
            std::array::from_fn(|c| (0..nd).map(|a| form.gradient[a / 3][c][a % 3]).collect());
        let drows: Vec<Vec<f64>> = (0..3)
            .map(|c| {
                (0..nd)
                    .map(|a| (0..3).map(|d| db[c][d] * rows[d][a]).sum())
                    .collect()
            })
            .collect();
        for a in 0..nd {
            for bb in 0..nd {
                out.vel[a * nd + bb] +=
                    tau * (0..3).map(|c| rows[c][a] * drows[c][bb]).sum::<f64>();
            }
        }
        form.add_weighted_hessian(el, m, &mut out.sym);
        if self.dense {
            for d in 0..3 {
                let mut unit = [0.0; 3];
                unit[d] = 1.0;
                let mut hd = vec![0.0; nd * nd];
                form.add_weighted_hessian(el, unit, &mut hd);
                // (H_d v)
                let hv: Vec<f64> = (0..nd)
                    .map(|bb| (0..nd).map(|l| hd[bb * nd + l] * vl[l]).sum())
                    .collect();
                for a in 0..nd {
                    for bb in 0..nd {
                        out.unsym[a * nd + bb] += tau * drows[d][a] * hv[bb];
                    }
                }
            }
        }
    }
}

fn model_pattern(model: &ShellModel) -> std::sync::Arc<manta_linalg::SparsityPattern> {
    use manta_solvers::Problem;
    model.pattern()
}
