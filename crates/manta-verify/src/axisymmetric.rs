//! Linear axisymmetric Kirchhoff–Love shell of revolution: a spherical cap (or a flat disk)
//! of base radius `R`, joined rigidly at `r = R` to a flat annulus out to `r = outer`. The
//! exact reference of the shell model on the dome geometry (cap + sheet with a fold at the
//! base circle), where no published solution exists.
//!
//! **Meridian.** Nodes from the apex: the cap `r = rho sin(theta)`,
//! `z = rho cos(theta) - (rho - rise)`, `theta = alpha f`, `f` uniform in `[0, 1]`
//! (`rho`, `alpha`: sphere radius and cap angle of [`manta_geometry::Cap`]; `rise = 0`: the
//! flat disk `r = R f`), then the annulus `r` uniform in `[R, outer]`. Of `n` segments,
//! `round(n S / (S + outer - R))` (at least 2) lie on the cap of arc length `S`, the rest
//! (at least 2) on the annulus, so the segment lengths are about equal.
//!
//! **Frustum element** (Grafton & Strome 1963) between nodes `i`, `j`: straight, length
//! `l`, meridian angle `phi` (`c = cos(phi) = dr / l`, `s = sin(phi) = dz / l`), local
//! coordinate `xi = s / l` in `[0, 1]`. Nodal dofs `(U_r, U_z, beta)`: radial and axial
//! displacement and rotation of the meridian. Local meridional / normal displacements
//! `u = c U_r + s U_z`, `w = -s U_r + c U_z`; `u` linear in `xi`, `w` cubic Hermite in the
//! nodal `(w, beta = w')`.
//!
//! **Kinematics** (linear, first-order shell theory): `e_s = u'`, `e_th = U_r / r =
//! (c u - s w) / r`, `k_s = -w''`, `k_th = -c w' / r`.
//!
//! **Stiffness.** `K_e = int_0^l B^T diag(A C, D C) B 2 pi r ds`, plane stress
//! `C = [[1, nu], [nu, 1]]`, membrane `A = E t / (1 - nu^2)`, bending
//! `D = E t^3 / (12 (1 - nu^2))`, 4-point Gauss–Legendre in `xi` (exact for the polynomial
//! part; `1 / r` is smooth on each element, `r > 0` at the Gauss points), then rotated to the
//! global `(U_r, U_z, beta)`. Nodes are shared by neighbouring elements, so the rotation is
//! continuous: the junction at `R` is a rigid fold that keeps its kink angle.
//!
//! **Loads.** A uniform pressure `p` acting against the normal `(-s, c)` (downward on the
//! annulus, inward on the cap): `f_e = -p int N_w^T 2 pi r ds`, consistent; the result is the
//! compliance `f . u`. Or a rigid central disk of radius `b` pushed down by 1 mm: `U_z = -1`
//! at the nodes with `r <= b` (one node exactly on `r = b`) and `beta = 0` at `r = b`, no
//! pressure; the result is `u . K u`, the force per mm of indentation (N/mm).
//!
//! **Boundary conditions.** Apex `r = 0`: `U_r = beta = 0` (symmetry). Outer edge:
//! `U_r = U_z = 0`, and `beta = 0` when [`Edge::Clamped`] ([`Edge::Hinged`]: moment-free).
//! [`Domain::AnnulusOnly`]: the annulus alone, with the same condition at its inner circle.
//!
//! **Solve.** Elements are assembled with [`manta_linalg::Assembler`] (two nodes per
//! element, three dofs per node), constrained dofs are eliminated (unit diagonal, prescribed
//! values moved to the right-hand side) and the system is solved by the sparse
//! [`manta_linalg::LdltSolver`].
//!
//! **Extrapolation.** Compliance and energy converge as `O(h^2)` (linear `u`), so
//! [`richardson`] of `n` and `2 n` segments, `(4 c_2n - c_n) / 3`, cancels the leading
//! error term. Round-off grows with the conditioning (`~ n^4`, bending): on the dome cap +
//! annulus the compliance is good to about 1e-9 at `n` = 250 / 500, while 1000 / 2000 segments
//! already drift by ~1e-6 (with this solver and with the banded elimination it replaced).

use std::f64::consts::PI;
use std::sync::Arc;

use manta_geometry::Cap;
use manta_linalg::{Assembler, LdltSolver, LinalgError, LocalContribution, SymmetricMatrix};

/// Support of the outer edge (and of the inner circle of [`Domain::AnnulusOnly`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    /// `U_r = U_z = beta = 0`.
    Clamped,
    /// `U_r = U_z = 0`, rotation free (moment-free).
    Hinged,
}

/// Which part of the meridian is modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    /// The cap (or flat disk) from the apex to `R`, then the annulus to `outer`.
    CapAndAnnulus,
    /// The annulus `R <= r <= outer` alone, supported at both circles.
    AnnulusOnly,
}

/// Load case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisymmetricLoad {
    /// Uniform pressure (MPa) against the normal `(-sin(phi), cos(phi))`.
    Pressure(f64),
    /// Rigid central disk of this horizontal radius (mm, `0 < b < R`) pushed down by 1 mm.
    RigidPatch(f64),
}

/// Shell of revolution: cap of base radius `base_radius` and height `rise` (0: flat disk)
/// plus the flat annulus to `outer_radius` (mm; `outer_radius = base_radius`: no annulus).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisymmetricShell {
    pub base_radius: f64,
    pub rise: f64,
    pub outer_radius: f64,
    pub thickness: f64,
    pub youngs: f64,
    pub poisson: f64,
    pub edge: Edge,
    pub domain: Domain,
}

/// One linear solution on `n` meridian segments.
#[derive(Clone, Debug)]
pub struct AxisymmetricSolution {
    /// Pressure: the compliance `f . u` (N mm). Rigid patch: `u . K u` (N/mm), the patch
    /// force per mm of indentation.
    pub work: f64,
    /// `U_z` of the first meridian node (the apex; the inner circle for
    /// [`Domain::AnnulusOnly`]) (mm).
    pub first_uz: f64,
    /// Meridian nodes `(r, z)` (mm), from the apex outwards.
    pub nodes: Vec<[f64; 2]>,
    /// Nodal `(U_r, U_z, beta)` (mm, mm, rad).
    pub displacement: Vec<[f64; 3]>,
}

/// Richardson extrapolation of [`AxisymmetricShell::solve`] on `n` and `2 n` segments.
#[derive(Clone, Debug)]
pub struct Extrapolated {
    /// `richardson(coarse.work, fine.work)`.
    pub work: f64,
    /// `richardson(coarse.first_uz, fine.first_uz)`.
    pub first_uz: f64,
    pub coarse: AxisymmetricSolution,
    pub fine: AxisymmetricSolution,
}

/// Bad input (naming the field, its value and the allowed range) or a failed solve.
#[derive(Debug, thiserror::Error)]
pub enum AxisymmetricError {
    #[error("axisymmetric shell: {field} = {value} is outside the allowed range {allowed}")]
    Input {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error("axisymmetric shell: linear solve: {0}")]
    Solve(#[from] LinalgError),
}

/// Richardson extrapolation of a quantity converging as `O(h^2)`, from its values on a mesh
/// (`coarse`) and on the mesh of half its size (`fine`): `(4 fine - coarse) / 3`.
pub fn richardson(coarse: f64, fine: f64) -> f64 {
    (4.0 * fine - coarse) / 3.0
}

/// Nodes of the 4-point Gauss–Legendre rule on `[-1, 1]` with their weights.
const GAUSS4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
];

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), AxisymmetricError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(AxisymmetricError::Input {
            field,
            value,
            allowed,
        })
    }
}

impl AxisymmetricShell {
    fn validate(&self, load: AxisymmetricLoad, n: usize) -> Result<(), AxisymmetricError> {
        let (r, o) = (self.base_radius, self.outer_radius);
        check("base_radius", r, r > 0.0, "(0, inf) mm")?;
        check("rise", self.rise, self.rise >= 0.0, "[0, inf) mm")?;
        check("outer_radius", o, o >= r, "[base_radius, inf) mm")?;
        check(
            "thickness",
            self.thickness,
            self.thickness > 0.0,
            "(0, inf) mm",
        )?;
        check("youngs", self.youngs, self.youngs > 0.0, "(0, inf) MPa")?;
        let nu = self.poisson;
        check("poisson", nu, nu > -1.0 && nu < 0.5, "(-1, 0.5)")?;
        check("segments", n as f64, n >= 4, "[4, inf)")?;
        if self.domain == Domain::AnnulusOnly {
            check(
                "outer_radius",
                o,
                o > r,
                "(base_radius, inf) mm for the annulus alone",
            )?;
        }
        match load {
            AxisymmetricLoad::Pressure(p) => check("pressure", p, true, "finite MPa"),
            AxisymmetricLoad::RigidPatch(b) => {
                check(
                    "patch radius",
                    b,
                    b > 0.0 && b < r && self.domain == Domain::CapAndAnnulus,
                    "(0, base_radius) mm, on the cap (not with the annulus alone)",
                )?;
                // at least one segment inside the patch and one between patch and base circle
                check("segments", n as f64, n >= 8, "[8, inf) with a rigid patch")
            }
        }
    }

    /// Meridian nodes `(r, z)` from the apex (the inner circle for [`Domain::AnnulusOnly`])
    /// outwards on `n` segments; with a rigid patch of radius `b` one cap node lies on
    /// `r = b`, the cap parameter intervals inside and outside it split uniformly.
    fn meridian(&self, n: usize, patch: Option<f64>) -> Vec<[f64; 2]> {
        let (a, hr, outer) = (self.base_radius, self.rise, self.outer_radius);
        let (s_cap, rho, alpha) = if hr > 0.0 {
            let cap = Cap::new(a, hr);
            (cap.arc_length(), cap.sphere_radius(), cap.cap_angle())
        } else {
            (a, 0.0, 0.0)
        };
        let total = s_cap + outer - a;
        let n_cap = ((n as f64 * s_cap / total).round() as usize).max(2);
        let n_sheet = if outer > a {
            n.saturating_sub(n_cap).max(2)
        } else {
            0
        };
        let first = match self.domain {
            Domain::CapAndAnnulus => 0,
            Domain::AnnulusOnly => n_cap,
        };
        let mut pts = Vec::with_capacity(n_cap + n_sheet + 1);
        for i in first..=n_cap {
            let mut f = i as f64 / n_cap as f64;
            if let Some(b) = patch {
                let fb = if hr > 0.0 {
                    (b / rho).asin() / alpha
                } else {
                    b / a
                };
                let n_in = ((fb * n_cap as f64).round() as usize).clamp(1, n_cap - 1);
                f = if i <= n_in {
                    fb * i as f64 / n_in as f64
                } else {
                    fb + (1.0 - fb) * (i - n_in) as f64 / (n_cap - n_in) as f64
                };
            }
            if hr > 0.0 {
                let th = alpha * f;
                pts.push([rho * th.sin(), rho * th.cos() - (rho - hr)]);
            } else {
                pts.push([a * f, 0.0]);
            }
        }
        for i in 1..=n_sheet {
            pts.push([a + (outer - a) * i as f64 / n_sheet as f64, 0.0]);
        }
        pts
    }

    /// Stiffness (6 x 6, row-major) and consistent pressure load of the frustum element
    /// `pi -> pj` in the global dofs `(U_r, U_z, beta)` of both nodes.
    fn element(&self, pi: [f64; 2], pj: [f64; 2], p: f64) -> ([f64; 36], [f64; 6]) {
        let (e, t, nu) = (self.youngs, self.thickness, self.poisson);
        let am = e * t / (1.0 - nu * nu);
        let dm = e * t.powi(3) / (12.0 * (1.0 - nu * nu));
        let (dr, dz) = (pj[0] - pi[0], pj[1] - pi[1]);
        let l = dr.hypot(dz);
        let (c, s) = (dr / l, dz / l);
        // local (u, w, beta) per node from global (U_r, U_z, beta)
        let mut tr = [[0.0; 6]; 6];
        for o in [0, 3] {
            tr[o][o] = c;
            tr[o][o + 1] = s;
            tr[o + 1][o] = -s;
            tr[o + 1][o + 1] = c;
            tr[o + 2][o + 2] = 1.0;
        }
        let mut kl = [[0.0; 6]; 6];
        let mut fl = [0.0; 6];
        for &(x, wg) in &GAUSS4 {
            let xi = 0.5 * (x + 1.0);
            let r = pi[0] + xi * dr;
            let da = 2.0 * PI * r * wg * 0.5 * l;
            let (x2, x3) = (xi * xi, xi * xi * xi);
            let nu_ = [1.0 - xi, 0.0, 0.0, xi, 0.0, 0.0];
            let nw = [
                0.0,
                1.0 - 3.0 * x2 + 2.0 * x3,
                l * (xi - 2.0 * x2 + x3),
                0.0,
                3.0 * x2 - 2.0 * x3,
                l * (x3 - x2),
            ];
            let du = [-1.0 / l, 0.0, 0.0, 1.0 / l, 0.0, 0.0];
            let dw = [
                0.0,
                (6.0 * x2 - 6.0 * xi) / l,
                1.0 - 4.0 * xi + 3.0 * x2,
                0.0,
                (6.0 * xi - 6.0 * x2) / l,
                3.0 * x2 - 2.0 * xi,
            ];
            let ddw = [
                0.0,
                (12.0 * xi - 6.0) / (l * l),
                (6.0 * xi - 4.0) / l,
                0.0,
                (6.0 - 12.0 * xi) / (l * l),
                (6.0 * xi - 2.0) / l,
            ];
            // rows: e_s, e_th, k_s, k_th
            let b: [[f64; 6]; 4] = std::array::from_fn(|row| {
                std::array::from_fn(|m| match row {
                    0 => du[m],
                    1 => (c * nu_[m] - s * nw[m]) / r,
                    2 => -ddw[m],
                    _ => -c * dw[m] / r,
                })
            });
            for m in 0..6 {
                for q in 0..6 {
                    let mem = b[0][m] * b[0][q]
                        + b[1][m] * b[1][q]
                        + nu * (b[0][m] * b[1][q] + b[1][m] * b[0][q]);
                    let ben = b[2][m] * b[2][q]
                        + b[3][m] * b[3][q]
                        + nu * (b[2][m] * b[3][q] + b[3][m] * b[2][q]);
                    kl[m][q] += (am * mem + dm * ben) * da;
                }
                fl[m] -= p * nw[m] * da;
            }
        }
        let mut kg = [0.0; 36];
        let mut fg = [0.0; 6];
        for m in 0..6 {
            for x in 0..6 {
                fg[m] += tr[x][m] * fl[x];
            }
            for q in 0..6 {
                let mut v = 0.0;
                for x in 0..6 {
                    for y in 0..6 {
                        v += tr[x][m] * kl[x][y] * tr[y][q];
                    }
                }
                kg[6 * m + q] = v;
            }
        }
        (kg, fg)
    }

    /// Linear solution under `load` on `n` meridian segments (see the module doc).
    pub fn solve(
        &self,
        load: AxisymmetricLoad,
        n: usize,
    ) -> Result<AxisymmetricSolution, AxisymmetricError> {
        self.validate(load, n)?;
        let (pressure, patch) = match load {
            AxisymmetricLoad::Pressure(p) => (p, None),
            AxisymmetricLoad::RigidPatch(b) => (0.0, Some(b)),
        };
        let pts = self.meridian(n, patch);
        let nn = pts.len();
        let nd = 3 * nn;
        let assembler = Assembler::new(nn, 3, (0..nn - 1).map(|e| vec![e, e + 1]).collect());
        let pattern = Arc::clone(assembler.pattern());
        let mut k = SymmetricMatrix::zeros(Arc::clone(&pattern));
        let mut gradient = vec![0.0; nd];
        // energy 1/2 u.K u - f.u at u = 0: gradient -f, Hessian K
        assembler.assemble(
            &mut gradient,
            Some(&mut k.values),
            |e, local: &mut LocalContribution| {
                let (ke, fe) = self.element(pts[e], pts[e + 1], pressure);
                local.hessian.copy_from_slice(&ke);
                for (g, f) in local.gradient.iter_mut().zip(fe) {
                    *g = -f;
                }
                Ok::<(), LinalgError>(())
            },
        )?;
        let mut f: Vec<f64> = gradient.iter().map(|g| -g).collect();

        // constrained dofs and their values
        let mut constrained: Vec<(usize, f64)> = Vec::new();
        let outer_edge = |c: &mut Vec<(usize, f64)>, node: usize| {
            c.push((3 * node, 0.0));
            c.push((3 * node + 1, 0.0));
            if self.edge == Edge::Clamped {
                c.push((3 * node + 2, 0.0));
            }
        };
        match self.domain {
            Domain::CapAndAnnulus => {
                constrained.push((0, 0.0));
                constrained.push((2, 0.0));
            }
            Domain::AnnulusOnly => outer_edge(&mut constrained, 0),
        }
        outer_edge(&mut constrained, nn - 1);
        if let Some(b) = patch {
            f.fill(0.0);
            let last = pts.iter().rposition(|q| q[0] <= b + 1e-12).unwrap_or(0);
            for i in 0..=last {
                constrained.push((3 * i + 1, -1.0));
            }
            constrained.push((3 * last + 2, 0.0));
        }
        let mut fixed = vec![false; nd];
        let mut prescribed = vec![0.0; nd];
        for &(d, v) in &constrained {
            fixed[d] = true;
            prescribed[d] = v;
        }
        // move prescribed values to the right-hand side, then eliminate
        let mut ku = vec![0.0; nd];
        k.mul_vec(&prescribed, &mut ku);
        for d in 0..nd {
            f[d] = if fixed[d] {
                prescribed[d]
            } else {
                f[d] - ku[d]
            };
        }
        let mut reduced = k.clone();
        reduced.apply_fixed(&fixed, 1.0);
        let mut solver = LdltSolver::new(&pattern)?;
        solver.set_parallel(false);
        solver.factorize(&reduced.values)?;
        let mut x = f.clone();
        solver.solve_in_place(&mut x)?;

        let work = if patch.is_some() {
            k.mul_vec(&x, &mut ku);
            x.iter().zip(&ku).map(|(a, b)| a * b).sum()
        } else {
            f.iter().zip(&x).map(|(a, b)| a * b).sum()
        };
        Ok(AxisymmetricSolution {
            work,
            first_uz: x[1],
            displacement: x.chunks_exact(3).map(|d| [d[0], d[1], d[2]]).collect(),
            nodes: pts,
        })
    }

    /// Solutions on `n` and `2 n` segments and their [`richardson`] extrapolation.
    pub fn solve_extrapolated(
        &self,
        load: AxisymmetricLoad,
        n: usize,
    ) -> Result<Extrapolated, AxisymmetricError> {
        let coarse = self.solve(load, n)?;
        let fine = self.solve(load, 2 * n)?;
        Ok(Extrapolated {
            work: richardson(coarse.work, fine.work),
            first_uz: richardson(coarse.first_uz, fine.first_uz),
            coarse,
            fine,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: f64 = 8.0;
    const T: f64 = 0.75;
    const E: f64 = 26.0;
    const NU: f64 = 0.45;
    const P: f64 = 1e-3;

    fn flexural_rigidity() -> f64 {
        E * T.powi(3) / (12.0 * (1.0 - NU * NU))
    }

    /// Flat plate of radius `outer` (the "cap" of base radius `A` has no rise).
    fn plate(outer: f64, edge: Edge, domain: Domain) -> AxisymmetricShell {
        AxisymmetricShell {
            base_radius: A,
            rise: 0.0,
            outer_radius: outer,
            thickness: T,
            youngs: E,
            poisson: NU,
            edge,
            domain,
        }
    }

    /// Relative errors of `quantity` against `exact` on 25, 50 and 100 segments, printed;
    /// asserts fourth-order convergence (Hermite-cubic bending of a flat plate): the error
    /// drops by more than 8 (rate > 3) from 25 to 50 segments, and the finest is below
    /// `finest` (100 segments reach the round-off floor of about 1e-9 on plates).
    fn assert_converges(
        label: &str,
        shell: AxisymmetricShell,
        load: AxisymmetricLoad,
        quantity: impl Fn(&AxisymmetricSolution) -> f64,
        exact: f64,
        finest: f64,
    ) {
        let errors: Vec<f64> = [25, 50, 100]
            .iter()
            .map(|&n| quantity(&shell.solve(load, n).unwrap()) / exact - 1.0)
            .collect();
        let shown: Vec<String> = errors.iter().map(|e| format!("{e:+.2e}")).collect();
        println!(
            "{label} {exact:.6e}: errors on 25 / 50 / 100 segments {}",
            shown.join(" / ")
        );
        assert!(
            errors[0].abs() > 8.0 * errors[1].abs(),
            "{label}: {errors:?}"
        );
        assert!(errors[2].abs() < finest, "{label}: {errors:?}");
    }

    /// Centre deflection and compliance of the disk of radius `A` under the pressure `P`.
    fn assert_plate(edge: Edge, w_exact: f64, c_exact: f64) {
        let label = format!("{edge:?} plate");
        let shell = plate(A, edge, Domain::CapAndAnnulus);
        let pressure = AxisymmetricLoad::Pressure(P);
        let centre = |s: &AxisymmetricSolution| -s.first_uz;
        assert_converges(
            &format!("{label} w0 (mm)"),
            shell,
            pressure,
            centre,
            w_exact,
            1e-8,
        );
        let work = |s: &AxisymmetricSolution| s.work;
        assert_converges(
            &format!("{label} f . u (N mm)"),
            shell,
            pressure,
            work,
            c_exact,
            1e-8,
        );
    }

    #[test]
    fn clamped_plate_matches_the_closed_form() {
        // w = p (a^2 - r^2)^2 / (64 D): w0 = p a^4 / (64 D), f . u = pi p^2 a^6 / (192 D)
        let d = flexural_rigidity();
        let w_exact = P * A.powi(4) / (64.0 * d);
        let c_exact = PI * P * P * A.powi(6) / (192.0 * d);
        // measured w0 +3.1e-7 / +2.1e-8 / +1.1e-9, compliance -9.6e-8 / -6.0e-9 / -7.2e-10
        assert_plate(Edge::Clamped, w_exact, c_exact);
    }

    #[test]
    fn hinged_plate_matches_the_closed_form() {
        // w = p (a^2 - r^2) (k a^2 - r^2) / (64 D), k = (5 + nu) / (1 + nu):
        // w0 = k p a^4 / (64 D), f . u = int p w 2 pi r dr = pi p^2 a^6 (k / 2 - 1 / 6) / (64 D)
        let d = flexural_rigidity();
        let k = (5.0 + NU) / (1.0 + NU);
        let w_exact = k * P * A.powi(4) / (64.0 * d);
        let c_exact = PI * P * P * A.powi(6) * (k / 2.0 - 1.0 / 6.0) / (64.0 * d);
        // measured w0 +8.2e-8 / +5.5e-9 / -7.3e-10, compliance -1.9e-8 / -1.2e-9 / -1.2e-9
        assert_plate(Edge::Hinged, w_exact, c_exact);
    }

    /// `w = C1 + C2 r^2 + C3 ln r + C4 r^2 ln r + p r^4 / (64 D)`, the general axisymmetric
    /// solution of `D lap^2 w = p`, and its slope `w'`.
    fn plate_w(c: &[f64], p_over_d: f64, r: f64) -> (f64, f64) {
        let w = c[0]
            + c[1] * r * r
            + c[2] * r.ln()
            + c[3] * r * r * r.ln()
            + p_over_d * r.powi(4) / 64.0;
        let dw =
            2.0 * c[1] * r + c[2] / r + c[3] * (2.0 * r * r.ln() + r) + p_over_d * r.powi(3) / 16.0;
        (w, dw)
    }

    /// A condition on [`plate_w`].
    enum Condition {
        Deflection(f64),
        Slope(f64),
        /// `C4 = W / (8 pi D)`: a ring shear `Q = W / (2 pi r)`, the load `W` of a boss
        Shear(f64),
    }

    /// Constants of [`plate_w`] from four homogeneous conditions (`w = 0`, `w' = 0`) or a
    /// given shear constant.
    fn plate_constants(p_over_d: f64, conditions: [Condition; 4]) -> Vec<f64> {
        let mut m = vec![0.0; 16];
        let mut rhs = vec![0.0; 4];
        for (row, condition) in conditions.iter().enumerate() {
            for col in 0..4 {
                let mut unit = [0.0; 4];
                unit[col] = 1.0;
                m[4 * row + col] = match *condition {
                    Condition::Deflection(r) => plate_w(&unit, 0.0, r).0,
                    Condition::Slope(r) => plate_w(&unit, 0.0, r).1,
                    Condition::Shear(_) => unit[3],
                };
            }
            rhs[row] = match *condition {
                Condition::Deflection(r) => -plate_w(&[0.0; 4], p_over_d, r).0,
                Condition::Slope(r) => -plate_w(&[0.0; 4], p_over_d, r).1,
                Condition::Shear(c4) => c4,
            };
        }
        manta_linalg::dense::lu_solve(&m, 4, &mut rhs, 1e-14).unwrap();
        rhs
    }

    #[test]
    fn clamped_annulus_matches_the_closed_form() {
        // measured -2.6e-4 / -1.3e-5 / -9.1e-7 (the annulus gets a third of the segments)
        // annular plate 8 <= r <= 12, both circles clamped, downward pressure: w = w' = 0 at
        // both radii; compliance int p |w| 2 pi r dr by 4-point Gauss on 400 intervals
        let outer = 12.0;
        let p_over_d = -P / flexural_rigidity();
        use Condition::*;
        let c = plate_constants(
            p_over_d,
            [Deflection(A), Slope(A), Deflection(outer), Slope(outer)],
        );
        let intervals = 400;
        let dr = (outer - A) / intervals as f64;
        let c_exact: f64 = (0..intervals)
            .flat_map(|i| {
                GAUSS4
                    .iter()
                    .map(move |&(x, wg)| (A + dr * (i as f64 + 0.5 * (x + 1.0)), wg))
            })
            .map(|(r, wg)| -P * plate_w(&c, p_over_d, r).0 * 2.0 * PI * r * 0.5 * wg * dr)
            .sum();
        assert_converges(
            "clamped annulus f . u (N mm)",
            plate(outer, Edge::Clamped, Domain::AnnulusOnly),
            AxisymmetricLoad::Pressure(P),
            |s| s.work,
            c_exact,
            2e-6,
        );
    }

    #[test]
    fn rigid_boss_matches_the_closed_form() {
        // clamped plate of radius a with a rigid boss of radius b carrying the load W = 1:
        // w(a) = w'(a) = w'(b) = 0 and C4 = W / (8 pi D); stiffness W / (w(a) - w(b))
        let b = 2.0;
        use Condition::*;
        let c = plate_constants(
            0.0,
            [
                Deflection(A),
                Slope(A),
                Slope(b),
                Shear(1.0 / (8.0 * PI * flexural_rigidity())),
            ],
        );
        let k_exact = 1.0 / (plate_w(&c, 0.0, A).0 - plate_w(&c, 0.0, b).0).abs();
        // measured +4.5e-6 / +3.2e-7 / +1.9e-8
        assert_converges(
            "rigid boss b = 2 stiffness (N/mm)",
            plate(A, Edge::Clamped, Domain::CapAndAnnulus),
            AxisymmetricLoad::RigidPatch(b),
            |s| s.work,
            k_exact,
            1e-7,
        );
    }

    #[test]
    fn bad_input_names_the_field() {
        let shell = plate(A, Edge::Clamped, Domain::CapAndAnnulus);
        let message = |shell: AxisymmetricShell, load, n| match shell.solve(load, n) {
            Err(AxisymmetricError::Input { field, .. }) => field,
            other => panic!("expected an input error, got {other:?}"),
        };
        let pressure = AxisymmetricLoad::Pressure(P);
        let thin = AxisymmetricShell {
            thickness: -1.0,
            ..shell
        };
        assert_eq!(message(thin, pressure, 50), "thickness");
        let incompressible = AxisymmetricShell {
            poisson: 0.5,
            ..shell
        };
        assert_eq!(message(incompressible, pressure, 50), "poisson");
        let no_annulus = AxisymmetricShell {
            domain: Domain::AnnulusOnly,
            ..shell
        };
        assert_eq!(message(no_annulus, pressure, 50), "outer_radius");
        assert_eq!(message(shell, pressure, 3), "segments");
        let wide = AxisymmetricLoad::RigidPatch(A);
        assert_eq!(message(shell, wide, 50), "patch radius");
        assert_eq!(
            message(shell, AxisymmetricLoad::Pressure(f64::NAN), 50),
            "pressure"
        );
    }
}
