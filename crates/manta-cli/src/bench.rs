//! Performance benchmark: cost of one full Newton iteration of a realistic shell problem,
//! split into residual assembly, tangent assembly, numeric LDLᵀ factorisation and solve.
//!
//! Model: a clamped shallow spherical cap over the square `[-L/2, L/2]²` (L = 1000 mm,
//! R = 2500 mm, t = 5 mm, St.Venant–Kirchhoff E = 70 GPa, ν = 0.3) under uniform pressure,
//! meshed with the unstructured CDT mesher so that `3 * nodes` hits the requested DOF count.
//! The timed state is genuinely deformed: the linear (first Newton step) solution scaled so that
//! the largest deflection equals the thickness, with the load factor scaled alike.
//!
//! "One Newton iteration" is what `manta_solvers::newton_core` pays per correction: the
//! model's own residual and tangent ([`Problem::residual`], [`Problem::tangent`] of
//! [`ShellModel`]) + numeric factorisation + solve + vector update (the solver's finiteness
//! scan of the tangent values is not included). Every phase is timed with
//! [`std::time::Instant`]; the median over `repeats` runs is reported.
//!
//! A breakdown of the assembly is measured at every size: the element kernel alone (gather +
//! [`KlTriangle::evaluate`](manta_model::KlTriangle) over the model's public `elements`, no
//! scatter), and the rest of the model's assembly beyond it (scatter into the global
//! vectors and matrix, positions, loads, fixed DOFs); the model's residual and tangent are
//! also timed in a one-thread pool.

use std::time::Instant;

use anyhow::{bail, Context, Result};
use manta_linalg::LdltSolver;
use manta_mesh::{mesh_planar, rectangle_polygon, PlanarDomain, TriMesh};
use manta_model::{EdgeCondition, ElementOutput, Load, Material, ShellModel, ShellSpec};
use manta_solvers::Problem;
use serde::Serialize;

/// Default DOF targets.
pub const DEFAULT_TARGETS: [usize; 3] = [15_000, 60_000, 240_000];
/// Default number of repeats (median reported).
pub const DEFAULT_REPEATS: usize = 3;

const SIDE: f64 = 1000.0; // mm
const RADIUS: f64 = 2500.0; // mm
const THICKNESS: f64 = 5.0; // mm
const YOUNGS: f64 = 70_000.0; // MPa
const POISSON: f64 = 0.3;
const PRESSURE: f64 = 0.01; // MPa (only the direction matters: the state is rescaled)
/// The sequential-vs-parallel factorisation comparison is run for targets up to this size.
const COMPARE_PAR_UP_TO: usize = 70_000;

/// Where the assembly time goes (seconds, medians; all "parallel" figures use the rayon /
/// thread pool of the machine).
#[derive(Clone, Debug, Default, Serialize)]
pub struct AssemblyBreakdown {
    /// Threads used for the parallel figures.
    pub threads: usize,
    /// Mean / max number of nodes per element stencil.
    pub mean_element_nodes: f64,
    pub max_element_nodes: usize,
    /// Element kernel only (gather + `KlTriangle::evaluate`), energy + gradient, parallel.
    pub kernel_gradient_s: f64,
    /// Element kernel only, energy + gradient + Hessian, parallel.
    pub kernel_hessian_s: f64,
    /// Same as `kernel_hessian_s` on one thread.
    pub kernel_hessian_serial_s: f64,
    /// The model's residual minus `kernel_gradient_s`: scatter and serial model work
    /// (positions, full displacement, load vector, fixed-DOF zeroing).
    pub residual_beyond_kernel_s: f64,
    /// The model's tangent minus `kernel_hessian_s`: Hessian scatter into the global values
    /// and serial model work (identity rows for the fixed DOFs, positions...).
    pub tangent_beyond_kernel_s: f64,
    /// `ShellModel::residual` / `ShellModel::tangent` inside a one-thread rayon pool.
    pub residual_one_thread_s: f64,
    pub tangent_one_thread_s: f64,
}

/// One benchmark row (one mesh size). Times in seconds (medians over the repeats).
#[derive(Clone, Debug, Default, Serialize)]
pub struct BenchRow {
    pub target_dofs: usize,
    /// Unknowns of the system (3 per node, fixed DOFs included as identity rows).
    pub dofs: usize,
    pub free_dofs: usize,
    pub nodes: usize,
    pub triangles: usize,
    /// Stored upper-triangle entries of the tangent.
    pub nnz: usize,
    /// Stored factor values (8 bytes each).
    pub factor_entries: usize,
    pub supernodal: bool,
    pub mesh_s: f64,
    pub model_build_s: f64,
    /// Largest deflection at the timed state (mm, = thickness by construction).
    pub max_deflection_mm: f64,
    /// Relative free residual at the timed state (nonzero: the state is not an equilibrium).
    pub relative_residual: f64,
    pub assembly_residual_s: f64,
    pub assembly_tangent_s: f64,
    pub symbolic_s: f64,
    /// Numeric factorisation with the solver default (`set_parallel(true)`, as the solvers use).
    pub factorization_s: f64,
    pub solve_s: f64,
    pub vector_update_s: f64,
    /// Residual + tangent + factorisation + solve + update, timed as one block.
    pub newton_iteration_s: f64,
    pub ratio_newton_over_factorization: f64,
    /// Which factorisation mode the Newton timing used.
    pub parallel_factorization: bool,
    /// Sequential / parallel factorisation (only for targets <= 70k DOFs).
    pub factorization_seq_s: Option<f64>,
    pub factorization_par_s: Option<f64>,
    pub breakdown: AssemblyBreakdown,
}

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let out = f();
    (out, t.elapsed().as_secs_f64())
}

fn planar_mesh(h: f64, max_nodes: usize) -> Result<TriMesh> {
    let domain = PlanarDomain {
        outer: rectangle_polygon(-0.5 * SIDE, -0.5 * SIDE, SIDE, SIDE),
        holes: vec![],
        constraints: vec![],
    };
    mesh_planar(&domain, &|_| h, max_nodes).with_context(|| format!("meshing with h = {h} mm"))
}

/// Unstructured planar mesh with `nodes ≈ target_nodes` (within 3 % if the mesher allows),
/// found by rescaling the size `h ∝ sqrt(area / nodes)`.
fn mesh_for_nodes(target_nodes: usize) -> Result<TriMesh> {
    let budget = 4 * target_nodes + 1000;
    // first guess for an equilateral mesh: nodes ≈ 2 A / (sqrt(3) h²)
    let mut h = (2.0 * SIDE * SIDE / (3f64.sqrt() * target_nodes as f64)).sqrt();
    let mut best: Option<TriMesh> = None;
    for _ in 0..5 {
        let mesh = planar_mesh(h, budget)?;
        let n = mesh.nodes.len();
        let err = n as f64 / target_nodes as f64 - 1.0;
        let better = best
            .as_ref()
            .is_none_or(|b| (b.nodes.len() as f64 / target_nodes as f64 - 1.0).abs() > err.abs());
        if better {
            best = Some(mesh);
        }
        if err.abs() <= 0.03 {
            break;
        }
        h *= (n as f64 / target_nodes as f64).sqrt();
    }
    best.context("no mesh")
}

/// Shallow spherical cap `z = sqrt(R² - x² - y²) - R`.
fn cap(p: [f64; 3]) -> [f64; 3] {
    let r2 = p[0] * p[0] + p[1] * p[1];
    [p[0], p[1], (RADIUS * RADIUS - r2).sqrt() - RADIUS]
}

fn on_boundary(p: [f64; 3]) -> bool {
    let tol = 1e-6 * SIDE;
    (p[0].abs() - 0.5 * SIDE).abs() < tol || (p[1].abs() - 0.5 * SIDE).abs() < tol
}

fn build_model(mesh: TriMesh) -> Result<ShellModel> {
    let material = Material::StVenantKirchhoff {
        youngs: YOUNGS,
        poisson: POISSON,
    };
    let mut spec = ShellSpec::new(mesh, THICKNESS, material);
    spec.fix_nodes_where(on_boundary, &[0, 1, 2]);
    spec.edges_where(on_boundary, EdgeCondition::Clamped);
    spec.loads.push(Load::AreaLoad {
        traction: [0.0, 0.0, -PRESSURE],
        elements: None,
        scaled: true,
    });
    Ok(ShellModel::new(spec)?)
}

/// The model's own tangent at `(u, lambda)` ([`Problem::tangent`]).
pub(crate) fn tangent(
    model: &mut impl Problem,
    u: &[f64],
    lambda: f64,
    values: &mut [f64],
) -> Result<()> {
    let mut low_rank = Vec::new();
    model.tangent(u, lambda, values, &mut low_rank)?;
    if !low_rank.is_empty() {
        bail!("unexpected low-rank tangent terms");
    }
    Ok(())
}

/// Runs `f(chunk)` over `0..n` split into `threads` contiguous chunks on scoped threads.
fn par_chunks(n: usize, threads: usize, f: impl Fn(std::ops::Range<usize>) + Sync) {
    let chunk = n.div_ceil(threads.max(1));
    std::thread::scope(|s| {
        for t in 0..threads.max(1) {
            let range = (t * chunk).min(n)..((t + 1) * chunk).min(n);
            let f = &f;
            s.spawn(move || f(range));
        }
    });
}

/// Element-kernel-only evaluation (gather + evaluate, no scatter) over all elements.
fn kernel_only(model: &ShellModel, x: &[[f64; 3]], hessian: bool, threads: usize) -> f64 {
    let sink = std::sync::Mutex::new(0.0f64);
    par_chunks(model.elements.len(), threads, |range| {
        let mut g = Vec::new();
        let mut h = Vec::new();
        let mut xl = Vec::new();
        let mut acc = 0.0;
        for e in range {
            let el = &model.elements[e];
            let nd = 3 * el.nodes.len();
            xl.clear();
            xl.extend(el.nodes.iter().map(|&n| x[n]));
            g.clear();
            g.resize(nd, 0.0);
            let mut energy = 0.0;
            let hess = if hessian {
                h.clear();
                h.resize(nd * nd, 0.0);
                Some(&mut h[..])
            } else {
                None
            };
            el.evaluate(
                &xl,
                ElementOutput {
                    energy: &mut energy,
                    gradient: &mut g,
                    hessian: hess,
                },
            )
            .expect("element evaluation succeeded in the model");
            acc += energy + g[0] + if hessian { h[0] } else { 0.0 };
        }
        *sink.lock().unwrap_or_else(|p| p.into_inner()) += acc;
    });
    let v = sink.into_inner().unwrap_or_else(|p| p.into_inner());
    std::hint::black_box(v)
}

fn breakdown(
    model: &mut ShellModel,
    u: &[f64],
    lambda: f64,
    repeats: usize,
    residual_s: f64,
    tangent_s: f64,
) -> Result<AssemblyBreakdown> {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let x = model.positions(u, lambda);
    let sizes: Vec<usize> = model.elements.iter().map(|e| e.nodes.len()).collect();
    let max_nodes = sizes.iter().copied().max().unwrap_or(0);
    let mean_nodes = sizes.iter().sum::<usize>() as f64 / sizes.len().max(1) as f64;
    let n = model.num_dofs();
    let mut values = vec![0.0; model.pattern().nnz()];
    let (mut kg, mut kh, mut khs, mut r1, mut t1) = (vec![], vec![], vec![], vec![], vec![]);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut r = vec![0.0; n];
    let mut q = vec![0.0; n];
    for _ in 0..repeats {
        r1.push(timed(|| one.install(|| model.residual(u, lambda, &mut r, &mut q))).1);
        t1.push(timed(|| one.install(|| tangent(model, u, lambda, &mut values))).1);
        kg.push(timed(|| kernel_only(model, &x, false, threads)).1);
        kh.push(timed(|| kernel_only(model, &x, true, threads)).1);
        khs.push(timed(|| kernel_only(model, &x, true, 1)).1);
    }
    let kernel_gradient_s = median(kg);
    let kernel_hessian_s = median(kh);
    Ok(AssemblyBreakdown {
        threads,
        mean_element_nodes: mean_nodes,
        max_element_nodes: max_nodes,
        kernel_gradient_s,
        kernel_hessian_s,
        kernel_hessian_serial_s: median(khs),
        residual_beyond_kernel_s: residual_s - kernel_gradient_s,
        tangent_beyond_kernel_s: tangent_s - kernel_hessian_s,
        residual_one_thread_s: median(r1),
        tangent_one_thread_s: median(t1),
    })
}

fn free_norm(v: &[f64], fixed: &[bool]) -> f64 {
    v.iter()
        .zip(fixed)
        .filter(|(_, &f)| !f)
        .map(|(x, _)| x * x)
        .sum::<f64>()
        .sqrt()
}

/// Benchmarks one size: mesh and model for `target_dofs`, symbolic analysis, the deformed
/// state, the timed Newton iterations (medians over `repeats`), the sequential against the
/// parallel factorisation (small sizes) and the assembly breakdown; `log` hears progress.
fn bench_one(target_dofs: usize, repeats: usize, log: &dyn Fn(&str)) -> Result<BenchRow> {
    let repeats = repeats.max(1);
    let mut row = BenchRow {
        target_dofs,
        ..Default::default()
    };
    let model = mesh_and_model(&mut row, log)?;
    let solver = symbolic_analysis(&model, repeats, &mut row)?;
    let n = model.num_dofs();
    let mut ws = Workspace {
        model,
        solver,
        values: vec![0.0; row.nnz],
        r: vec![0.0; n],
        q: vec![0.0; n],
    };
    let (u, lambda) = ws.deformed_state(&mut row)?;
    ws.time_newton(&u, lambda, repeats, &mut row, log)?;
    if target_dofs <= COMPARE_PAR_UP_TO {
        ws.compare_factorizations(repeats, &mut row);
    }
    let Workspace {
        mut model, solver, ..
    } = ws;
    drop(solver);

    // ---- assembly breakdown
    row.breakdown = breakdown(
        &mut model,
        &u,
        lambda,
        repeats,
        row.assembly_residual_s,
        row.assembly_tangent_s,
    )?;
    Ok(row)
}

/// Meshes the cap for `row.target_dofs` and builds its model, recording sizes and times in
/// `row`.
fn mesh_and_model(row: &mut BenchRow, log: &dyn Fn(&str)) -> Result<ShellModel> {
    let target_dofs = row.target_dofs;
    let target_nodes = target_dofs.div_ceil(3);
    let (mesh, mesh_s) = timed(|| mesh_for_nodes(target_nodes));
    let mesh = mesh?.map(cap);
    row.mesh_s = mesh_s;
    row.nodes = mesh.nodes.len();
    row.triangles = mesh.triangles.len();
    let (model, build_s) = timed(|| build_model(mesh));
    let model = model?;
    row.model_build_s = build_s;
    let n = model.num_dofs();
    row.dofs = n;
    row.free_dofs = model.fixed.iter().filter(|f| !**f).count();
    row.nnz = model.pattern().nnz();
    log(&format!(
        "[bench] target {target_dofs}: {} nodes, {} triangles, {} dofs, nnz {} (mesh {:.1}s, model {:.1}s)",
        row.nodes, row.triangles, n, row.nnz, mesh_s, build_s
    ));
    Ok(model)
}

/// The symbolic analysis (AMD + elimination tree) of the model's pattern, timed `repeats`
/// times; returns the solver, set to factorise in parallel.
fn symbolic_analysis(model: &ShellModel, repeats: usize, row: &mut BenchRow) -> Result<LdltSolver> {
    let pattern = model.pattern();
    let mut sym = Vec::new();
    let mut solver = None;
    for _ in 0..repeats {
        drop(solver.take());
        let (s, t) = timed(|| LdltSolver::new(&pattern));
        sym.push(t);
        solver = Some(s?);
    }
    let mut solver = solver.context("symbolic analysis")?;
    row.symbolic_s = median(sym);
    row.factor_entries = solver.factor_len();
    row.supernodal = solver.is_supernodal();
    solver.set_parallel(true);
    row.parallel_factorization = true;
    Ok(solver)
}

/// The model and solver of one size with the work vectors of a Newton iteration.
struct Workspace {
    model: ShellModel,
    solver: LdltSolver,
    /// Tangent values in the pattern's order.
    values: Vec<f64>,
    r: Vec<f64>,
    q: Vec<f64>,
}

impl Workspace {
    /// The timed state `(u, lambda)`: the linear solution (first Newton step from u = 0)
    /// scaled so that the largest deflection is the thickness; records its residual in `row`.
    fn deformed_state(&mut self, row: &mut BenchRow) -> Result<(Vec<f64>, f64)> {
        let Workspace {
            model,
            solver,
            values,
            r,
            q,
        } = self;
        let n = model.num_dofs();
        let zero = vec![0.0; n];
        tangent(model, &zero, 1.0, values)?;
        solver
            .factorize(values)
            .context("factorising the linear stiffness")?;
        model.residual(&zero, 1.0, r, q)?;
        let mut u_lin: Vec<f64> = r.iter().map(|v| -v).collect();
        solver.solve_in_place(&mut u_lin)?;
        let w_max = (0..model.num_nodes())
            .map(|k| u_lin[3 * k + 2].abs())
            .fold(0.0, f64::max);
        if !(w_max.is_finite() && w_max > 0.0) {
            bail!("linear solution has no deflection");
        }
        let s = THICKNESS / w_max;
        let u: Vec<f64> = u_lin.iter().map(|v| s * v).collect();
        let lambda = s;
        row.max_deflection_mm = THICKNESS;
        model.residual(&u, lambda, r, q)?;
        row.relative_residual =
            free_norm(r, &model.fixed) / model.force_scale().max(1e-300) / lambda;
        Ok((u, lambda))
    }

    /// Times `repeats` full Newton iterations at `(u, lambda)`, phase by phase, and records
    /// the medians in `row`.
    fn time_newton(
        &mut self,
        u: &[f64],
        lambda: f64,
        repeats: usize,
        row: &mut BenchRow,
        log: &dyn Fn(&str),
    ) -> Result<()> {
        let Workspace {
            model,
            solver,
            values,
            r,
            q,
        } = self;
        let n = model.num_dofs();
        let (mut t_res, mut t_tan, mut t_fac, mut t_sol, mut t_upd, mut t_all) =
            (vec![], vec![], vec![], vec![], vec![], vec![]);
        let mut du = vec![0.0; n];
        let mut u_new = vec![0.0; n];
        for rep in 0..repeats {
            let start = Instant::now();
            let t0 = Instant::now();
            model.residual(u, lambda, r, q)?;
            let t1 = Instant::now();
            tangent(model, u, lambda, values)?;
            let t2 = Instant::now();
            solver
                .factorize(values)
                .context("factorising the tangent at the deformed state")?;
            let t3 = Instant::now();
            du.iter_mut().zip(r.iter()).for_each(|(d, x)| *d = -x);
            solver.solve_in_place(&mut du)?;
            let t4 = Instant::now();
            let phi0: f64 = du.iter().zip(r.iter()).map(|(a, b)| a * b).sum();
            u_new
                .iter_mut()
                .zip(u.iter().zip(&du))
                .for_each(|(o, (a, b))| *o = a + b);
            std::hint::black_box((&u_new, phi0));
            let t5 = Instant::now();
            t_all.push(start.elapsed().as_secs_f64());
            t_res.push((t1 - t0).as_secs_f64());
            t_tan.push((t2 - t1).as_secs_f64());
            t_fac.push((t3 - t2).as_secs_f64());
            t_sol.push((t4 - t3).as_secs_f64());
            t_upd.push((t5 - t4).as_secs_f64());
            log(&format!(
                "[bench]   rep {rep}: residual {:.3}s tangent {:.3}s factor {:.3}s solve {:.3}s -> newton {:.3}s",
                t_res[rep], t_tan[rep], t_fac[rep], t_sol[rep], t_all[rep]
            ));
        }
        row.assembly_residual_s = median(t_res);
        row.assembly_tangent_s = median(t_tan);
        row.factorization_s = median(t_fac);
        row.solve_s = median(t_sol);
        row.vector_update_s = median(t_upd);
        row.newton_iteration_s = median(t_all);
        row.ratio_newton_over_factorization = row.newton_iteration_s / row.factorization_s;
        Ok(())
    }

    /// Times faer's sequential against its parallel numeric factorisation of the tangent
    /// values; leaves the solver parallel.
    fn compare_factorizations(&mut self, repeats: usize, row: &mut BenchRow) {
        let solver = &mut self.solver;
        let values = &self.values;
        for parallel in [false, true] {
            solver.set_parallel(parallel);
            let mut ts = Vec::new();
            for _ in 0..repeats {
                ts.push(timed(|| solver.factorize(values)).1);
            }
            let m = median(ts);
            if parallel {
                row.factorization_par_s = Some(m);
            } else {
                row.factorization_seq_s = Some(m);
            }
        }
        solver.set_parallel(true);
    }
}

/// Plain-text table of the rows.
pub fn format_table(rows: &[BenchRow]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:>8} {:>7} {:>7} {:>10} {:>11} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7}",
        "dofs",
        "nodes",
        "tris",
        "nnz",
        "factor_nnz",
        "resid_s",
        "tangent_s",
        "symbol_s",
        "factor_s",
        "solve_s",
        "newton_s",
        "ratio"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:>8} {:>7} {:>7} {:>10} {:>11} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.4} {:>9.3} {:>7.2}",
            r.dofs,
            r.nodes,
            r.triangles,
            r.nnz,
            r.factor_entries,
            r.assembly_residual_s,
            r.assembly_tangent_s,
            r.symbolic_s,
            r.factorization_s,
            r.solve_s,
            r.newton_iteration_s,
            r.ratio_newton_over_factorization
        );
    }
    let _ = writeln!(
        s,
        "(newton = residual + tangent + factor + solve + update, timed as one block; factorisation {}; median of repeats)",
        if rows.iter().all(|r| r.parallel_factorization) { "faer parallel (solver default)" } else { "mixed" }
    );
    let _ = writeln!(s, "\nfaer numeric factorisation, sequential vs parallel:");
    for r in rows {
        if let (Some(a), Some(b)) = (r.factorization_seq_s, r.factorization_par_s) {
            let _ = writeln!(
                s,
                "{:>8} dofs: seq {:.3} s, par {:.3} s (speed-up {:.2}x)",
                r.dofs,
                a,
                b,
                a / b
            );
        }
    }
    let _ = writeln!(s, "\nassembly breakdown (s; kernel = gather + KlTriangle::evaluate over the model's elements, beyond = the model's assembly minus the kernel: scatter and model work):");
    let _ = writeln!(
        s,
        "{:>8} {:>5} {:>7} {:>8} {:>8} {:>8} {:>9} {:>9}",
        "dofs", "thr", "nodes/e", "k_grad", "k_hess", "k_hess1", "res_beyond", "tan_beyond"
    );
    let mut s2 = String::new();
    let _ = writeln!(
        s2,
        "{:>8} {:>9} {:>9} {:>9} {:>9}",
        "dofs", "resid_s", "resid1_s", "tangent_s", "tangent1_s"
    );
    for r in rows {
        let b = &r.breakdown;
        let _ = writeln!(
            s,
            "{:>8} {:>5} {:>7.1} {:>8.3} {:>8.3} {:>8.3} {:>9.3} {:>9.3}",
            r.dofs,
            b.threads,
            b.mean_element_nodes,
            b.kernel_gradient_s,
            b.kernel_hessian_s,
            b.kernel_hessian_serial_s,
            b.residual_beyond_kernel_s,
            b.tangent_beyond_kernel_s
        );
        let _ = writeln!(
            s2,
            "{:>8} {:>9.3} {:>9.3} {:>9.3} {:>9.3}",
            r.dofs,
            r.assembly_residual_s,
            b.residual_one_thread_s,
            r.assembly_tangent_s,
            b.tangent_one_thread_s
        );
    }
    let _ = writeln!(s, "\nassembly threads (1 = one-thread rayon pool):");
    s.push_str(&s2);
    s
}

/// Runs the benchmark for every target DOF count (`repeats` timed runs each, median reported)
/// and prints a plain-text table (or a JSON array with `json`) to stdout; progress goes to stderr.
pub fn run(target_dofs: &[usize], repeats: usize, json: bool) -> Result<Vec<BenchRow>> {
    let log = |m: &str| eprintln!("{m}");
    let mut rows = Vec::with_capacity(target_dofs.len());
    for &t in target_dofs {
        if t < 30 {
            bail!("target DOF count {t} is too small");
        }
        rows.push(bench_one(t, repeats, &log)?);
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print!("{}", format_table(&rows));
    }
    Ok(rows)
}
