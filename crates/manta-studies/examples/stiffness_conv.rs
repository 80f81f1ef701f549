//! Mesh-convergence experiments of the linear indentation stiffness (issue 3). Scratch study
//! tool, not a test: `cargo build --release -p manta-studies --example stiffness_conv`, then
//!
//! * `stiffness_conv cell H PATCH D M...`: dome cell, patch pushed by D mm (Newton), prints
//!   edge-length ranges near the apex / base circle / sheet and k = F / D (N/mm). Env:
//!   CLAMP=1 patch edge clamped (DomeCell::clamp_patch_edge), NOFOLD=1 smooth fits across
//!   the base circle, BETA=x crease penalty, UNIFORM=1 all sizes = M (SHEET, RIM, APEX
//!   factors), PATCHPART=1 (first form of the clamp, adds it on top of CLAMP's), PINNED=1
//!   cell edge pinned instead of clamped.
//! * `stiffness_conv cap RISE PATCH KIND H...`: clamped cap R = 8 (RISE = 0: flat plate),
//!   uniform mesh H; KIND 0: patch (PATCH > 0) or nearest-node point load, k (N/mm); KIND 1:
//!   pressure 1 kPa, centre deflection and strain energy. Env: PATCHPART=1 patch part with
//!   clamped circle, PATCHFOLD=1 patch as a fold region, HOLE=1 patch removed and its circle
//!   clamped, INPLANE=1 patch in-plane fixed, SHEET_OUT=r flat annulus to r clamped (rigid
//!   fold at R unless NOFOLD), D=x indentation.
//! * `stiffness_conv boss B`: closed-form rigid-boss plate stiffness (a = 8).
//! * `stiffness_conv fold THETA NX...`: plane-strain folded plate against the frame solution.
//! * `stiffness_conv indent H T M CLAMP`: full indentation run (classification, peak). Env:
//!   DEPTH=x final displacement as a multiple of h (e.g. 1.45 for the peak of h = 6.5 only).
//! * `stiffness_conv axi RISE OUTER H...`: cap (R = 8) + flat annulus to OUTER on the
//!   conformal mesh `manta_verify::meshes::CapAnnulus` of size H, clamped at OUTER (HINGED=1:
//!   pinned, moment-free), rigid fold at R (NOFOLD=1: smooth fits), pressure 1 kPa, linear
//!   compliance f . u against the axisymmetric conical-frustum solution of
//!   `manta_verify::axisymmetric` (AXI_N segments, Richardson with 2 AXI_N; round-off beyond
//!   ~1000). OUTER = 8: cap alone; ANNULUS=1: the annulus alone, both circles clamped;
//!   FOLD_H=f, FOLD_BAND=b: size f H within b mm (default 1.5) of the base circle; PATCH=b:
//!   a rigid disk of radius b pushed by 1 mm, stiffness (N/mm) in place of the compliance.

use manta_mesh::{circle_polygon, mesh_planar, PlanarDomain, TriMesh};
use manta_model::{Cavity, CavityControl, EdgeCondition, Material, ShellModel, ShellSpec};
use manta_solvers::linear_response;
use manta_studies::dome::cell::DomeCell;
use manta_studies::dome::indentable::Indentable;

fn env_f(k: &str) -> Option<f64> {
    std::env::var(k).ok().map(|v| v.parse().unwrap())
}

/// Edge-length stats (min, max) of edges whose mid-point passes `pred` (horizontal radius r).
fn edge_stats(mesh: &TriMesh, pred: impl Fn(f64, [f64; 3]) -> bool) -> (f64, f64, usize) {
    let (mut lo, mut hi, mut n) = (f64::INFINITY, 0.0_f64, 0);
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (mesh.nodes[t[k]], mesh.nodes[t[(k + 1) % 3]]);
            let m = [
                (a[0] + b[0]) / 2.0,
                (a[1] + b[1]) / 2.0,
                (a[2] + b[2]) / 2.0,
            ];
            let r = (m[0] * m[0] + m[1] * m[1]).sqrt();
            if pred(r, m) {
                let l =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                lo = lo.min(l);
                hi = hi.max(l);
                n += 1;
            }
        }
    }
    (lo, hi, n)
}

fn solve_patch(spec: ShellSpec, pn: &[usize], d: f64) -> (f64, usize) {
    let mut spec = spec;
    for &k in pn {
        spec.constraints.push((k, 2, -1.0));
    }
    let mut model = ShellModel::new(spec).unwrap();
    let n = manta_solvers::Problem::num_dofs(&model);
    let mut u = vec![0.0; n];
    let mut lambda = d;
    manta_solvers::newton_solve(
        &mut model,
        &mut u,
        &mut lambda,
        None,
        &manta_solvers::NewtonOptions::default(),
    )
    .unwrap();
    let r = model.reactions(&u, d).unwrap();
    let f: f64 = pn.iter().map(|&k| -r[3 * k + 2]).sum();
    (f, model.node_count())
}

fn cell_mode(args: &[f64]) {
    let (h, patch, d) = (args[0], args[1], args[2]);
    for &m in &args[3..] {
        let cell = DomeCell {
            height: h,
            patch_radius: patch,
            mesh_size: m,
            clamp_patch_edge: std::env::var("CLAMP").is_ok(),
            edge: if std::env::var("PINNED").is_ok() {
                manta_studies::dome::cell::EdgeSupport::Pinned
            } else {
                manta_studies::dome::cell::EdgeSupport::Clamped
            },
            ..DomeCell::default()
        };
        let mesh = if std::env::var("UNIFORM").is_ok() {
            // every size = m (no absolute grading), apex APEX * m
            let design = cell.design(false);
            let mut s = cell.sizing(&design);
            let sheet = env_f("SHEET").unwrap_or(1.0);
            s.base = sheet * m;
            s.rim = env_f("RIM").unwrap_or(1.0) * m;
            s.dome = m;
            s.apex = Some(env_f("APEX").unwrap_or(0.4) * m);
            if patch > 0.0 {
                s.apex_circle = Some(patch);
            }
            manta_geometry::mesh_design(&design, &s).unwrap()
        } else {
            cell.mesh(false).unwrap()
        };
        let pn = cell.patch_nodes(&mesh);
        let mut spec = cell.indentation_spec(&mesh, &pn);
        spec.constraints.retain(|c| c.1 != 2 || c.2 == 0.0);
        if std::env::var("NOFOLD").is_ok() {
            spec.regions = None;
        }
        if let Some(b) = env_f("BETA") {
            spec.crease_penalty = b;
        }
        if std::env::var("PATCHPART").is_ok() {
            let mut parts = spec.parts.clone().unwrap();
            let np = parts.iter().max().unwrap() + 1;
            for (t, tri) in mesh.mesh.triangles.iter().enumerate() {
                if tri.iter().all(|n| pn.binary_search(n).is_ok()) {
                    parts[t] = np;
                }
            }
            spec.parts = Some(parts);
            let c = mesh.mesh.nodes[mesh.apex_nodes[0]];
            let rb = patch;
            spec.edges_where(
                move |p: [f64; 3]| {
                    ((p[0] - c[0]).hypot(p[1] - c[1]) - rb).abs() < 1e-6 && p[2] > 0.5 * c[2]
                },
                EdgeCondition::Clamped,
            );
        }
        let mm = &mesh.mesh;
        let apex = edge_stats(mm, |r, p| r < 1.5 && p[2] > 0.5);
        let base = edge_stats(mm, |r, _| (r - 8.0).abs() < 0.5);
        let sheet = edge_stats(mm, |r, _| r > 9.0 && r < 10.5);
        let (f, n) = solve_patch(spec, &pn, d);
        println!(
            "mesh {m:5.3} nodes {n:6} patch_nodes {:4} minang {:5.1} apex [{:.3},{:.3}] base [{:.3},{:.3}] sheet [{:.3},{:.3}] k {:.5}",
            pn.len(), mesh.min_angle_deg, apex.0, apex.1, base.0, base.1, sheet.0, sheet.1, f / d
        );
    }
}

/// Clamped spherical cap (base radius a, rise hr; hr = 0: flat plate), uniform mesh h,
/// conforming to the circle of radius b (b > 0).
fn cap_mesh(a: f64, hr: f64, b: f64, h: f64) -> TriMesh {
    let seg = |r: f64| ((2.0 * std::f64::consts::PI * r / h).ceil() as usize).max(6);
    let outer = env_f("SHEET_OUT").unwrap_or(a);
    let mut cons: Vec<Vec<[f64; 2]>> = Vec::new();
    if outer > a {
        cons.push(circle_polygon([0.0, 0.0], a, seg(a)));
    }
    let domain = PlanarDomain {
        outer: circle_polygon([0.0, 0.0], outer, seg(outer)),
        holes: if b > 0.0 && std::env::var("HOLE").is_ok() {
            vec![circle_polygon([0.0, 0.0], b, seg(b))]
        } else {
            vec![]
        },
        constraints: if b > 0.0 && std::env::var("HOLE").is_err() {
            vec![circle_polygon([0.0, 0.0], b, seg(b))]
        } else {
            vec![]
        }
        .into_iter()
        .chain(cons)
        .collect(),
    };
    let flat = mesh_planar(&domain, &|_| h, 2_000_000).unwrap();
    if hr == 0.0 {
        return flat.map(|p| [p[0], p[1], 0.0]);
    }
    let rho = (a * a + hr * hr) / (2.0 * hr);
    flat.map(|p| {
        let r2 = (p[0] * p[0] + p[1] * p[1]).min(a * a);
        [p[0], p[1], ((rho * rho - r2).sqrt() - (rho - hr)).max(0.0)]
    })
}

fn cap_mode(args: &[f64]) {
    // args: rise, patch b, load kind (0 patch/point, 1 pressure), meshes
    let (hr, b, kind) = (args[0], args[1], args[2] as i32);
    let (a, t, e, nu, d) = (8.0, 0.75, 26.0, 0.45, env_f("D").unwrap_or(0.01));
    for &h in &args[3..] {
        let mesh = cap_mesh(a, hr, b, h);
        let outer = env_f("SHEET_OUT").unwrap_or(a);
        let on_rim =
            move |p: [f64; 3]| ((p[0] * p[0] + p[1] * p[1]).sqrt() - outer).abs() < 1e-6 * outer;
        let centre = (0..mesh.nodes.len())
            .min_by(|&i, &j| {
                let r = |k: usize| mesh.nodes[k][0].hypot(mesh.nodes[k][1]);
                r(i).total_cmp(&r(j))
            })
            .unwrap();
        let cr = mesh.nodes[centre][0].hypot(mesh.nodes[centre][1]);
        let mut pn = mesh.nodes_where(|p| p[0].hypot(p[1]) <= b * (1.0 + 1e-9));
        if pn.is_empty() {
            pn.push(centre);
        }
        let triangles = mesh.triangles.clone();
        let mut spec = ShellSpec::new(
            mesh.clone(),
            t,
            Material::StVenantKirchhoff {
                youngs: e,
                poisson: nu,
            },
        );
        spec.fix_nodes_where(on_rim, &[0, 1, 2]);
        spec.edges_where(on_rim, EdgeCondition::Clamped);
        if std::env::var("PATCHPART").is_ok() && b > 0.0 {
            let parts: Vec<usize> = mesh
                .triangles
                .iter()
                .map(|tri| usize::from(tri.iter().all(|n| pn.binary_search(n).is_ok())))
                .collect();
            spec.parts = Some(parts);
            let rb = b;
            spec.edges_where(
                move |p: [f64; 3]| (p[0].hypot(p[1]) - rb).abs() < 1e-6,
                EdgeCondition::Clamped,
            );
        }
        if std::env::var("HOLE").is_ok() {
            spec.edges_where(
                move |p: [f64; 3]| (p[0].hypot(p[1]) - b).abs() < 1e-6,
                EdgeCondition::Clamped,
            );
        }
        if std::env::var("PATCHFOLD").is_ok() && b > 0.0 {
            let reg: Vec<usize> = mesh
                .triangles
                .iter()
                .map(|tri| usize::from(tri.iter().all(|n| pn.binary_search(n).is_ok())))
                .collect();
            spec.regions = Some(reg);
        }
        if let Some(beta) = env_f("BETA") {
            spec.crease_penalty = beta;
        }
        if outer > a && std::env::var("NOFOLD").is_err() {
            spec.regions = Some(manta_verify::meshes::regions_outside_circle(&mesh, a));
        }
        if std::env::var("INPLANE").is_ok() {
            for &k in &pn {
                spec.constraints.push((k, 0, 0.0));
                spec.constraints.push((k, 1, 0.0));
            }
        }
        if kind == 0 {
            let (f, n) = solve_patch(spec, &pn, d);
            println!(
                "h {h:6.4} nodes {n:7} patch_nodes {:4} centre_r {cr:.4} k {:.6}",
                pn.len(),
                f / d
            );
        } else {
            spec.cavities.push(Cavity {
                name: "under".into(),
                triangles,
                control: CavityControl::Pressure {
                    reference_pressure: -1e-3,
                    scaled: true,
                },
            });
            let mut model = ShellModel::new(spec).unwrap();
            let u = linear_response(&mut model, 1.0).unwrap();
            let (em, eb) = model.strain_energy(&u, 1.0).unwrap();
            println!(
                "h {h:6.4} nodes {:7} centre_r {cr:.4} w_centre {:.8e} energy {:.8e}",
                model.node_count(),
                u[3 * centre + 2],
                em + eb
            );
        }
    }
}

/// Clamped annular plate (outer a, rigid boss b, flexural rigidity D): boss force per
/// unit boss deflection, from w = W/(8 pi D) r^2 ln r + B r^2 + C ln r + A with w'(a) = w'(b) = 0.
fn boss_plate_stiffness(a: f64, b: f64, dflex: f64) -> f64 {
    let k = 1.0 / (8.0 * std::f64::consts::PI * dflex); // W = 1
                                                        // w' = k (2 r ln r + r) + 2 B r + C / r = 0 at r = a, b
    let g = |r: f64| k * (2.0 * r * r.ln() + r);
    // [2a 1/a; 2b 1/b] [B C] = [-g(a) -g(b)]
    let det = 2.0 * a / b - 2.0 * b / a;
    let bb = (-g(a) / b + g(b) / a) / det;
    let cc = (2.0 * a * (-g(b)) - 2.0 * b * (-g(a))) / det;
    let w = |r: f64| k * r * r * r.ln() + bb * r * r + cc * r.ln();
    1.0 / (w(a) - w(b))
}

fn main() {
    let mut it = std::env::args().skip(1);
    let mode = it.next().unwrap();
    let args: Vec<f64> = it.map(|a| a.parse().unwrap()).collect();
    match mode.as_str() {
        "cell" => cell_mode(&args),
        "cap" => cap_mode(&args),
        "boss" => {
            let (e, nu, t) = (26.0, 0.45, 0.75);
            let dflex = e * t * t * t / (12.0 * (1.0 - nu * nu));
            println!(
                "boss plate reference k = {:.6}",
                boss_plate_stiffness(8.0, args[0], dflex)
            );
        }
        "fold" => fold_mode(&args),
        "axi" => axi_mode(&args),
        "indent" => {
            let cell = DomeCell {
                height: args[0],
                thickness: args[1],
                mesh_size: args[2],
                clamp_patch_edge: args[3] > 0.5,
                ..DomeCell::default()
            };
            let mut opts = manta_studies::dome::indentation::IndentationOptions::default();
            if let Some(depth) = env_f("DEPTH") {
                opts.depth_factor = depth;
            }
            let r = manta_studies::dome::indentation::run(&cell, &opts).unwrap();
            println!(
                "h {} t {} m {} clamp {}: {} peak {:?} zeros {:?} {} ({:.1} s)",
                args[0],
                args[1],
                args[2],
                args[3],
                r.classification.as_str(),
                r.features.peak,
                r.features.zero_crossings,
                r.termination,
                r.wall_s
            );
            println!(
                "nodes {} newton iterations {}",
                r.nodes, r.newton_iterations
            );
        }
        _ => panic!("mode cell|cap|boss|fold"),
    }
}

/// Plane-strain folded plate: flat member s in [-L, 0], inclined member (angle theta) s in
/// [0, L], both far ends clamped, rigid fold at s = 0 loaded by a vertical line load P
/// (N/mm). Fold-line vertical displacement per unit P vs the exact frame solution.
fn fold_mode(args: &[f64]) {
    let (theta_deg, nx_list) = (args[0], &args[1..]);
    let (l, w, t, e, nu): (f64, f64, f64, f64, f64) = (8.0, 1.0, 0.75, 26.0, 0.45);
    let th = theta_deg.to_radians();
    let ep = e / (1.0 - nu * nu);
    let (ea, ei) = (ep * t, ep * t * t * t / 12.0);
    // exact: joint stiffness of two members clamped at their far ends
    let mut k = [[0.0; 3]; 3];
    for dir in [[-1.0, 0.0], [th.cos(), th.sin()]] {
        let tv = [-dir[1], dir[0]];
        let km = [
            [ea / l, 0.0, 0.0],
            [0.0, 12.0 * ei / l.powi(3), 6.0 * ei / (l * l)],
            [0.0, 6.0 * ei / (l * l), 4.0 * ei / l],
        ];
        let tm = [[dir[0], dir[1], 0.0], [tv[0], tv[1], 0.0], [0.0, 0.0, 1.0]];
        for i in 0..3 {
            for j in 0..3 {
                for a in 0..3 {
                    for b in 0..3 {
                        k[i][j] += tm[a][i] * km[a][b] * tm[b][j];
                    }
                }
            }
        }
    }
    // solve k x = (0, -1, 0) by Cramer
    let det3 = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let f = [0.0, -1.0, 0.0];
    let mut m = k;
    for i in 0..3 {
        m[i][1] = f[i];
    }
    let uz_exact = det3(m) / det3(k);
    println!("exact fold displacement per unit line load: {uz_exact:.8e} mm/(N/mm)");
    for &nxf in nx_list {
        let nx = nxf as usize;
        let h = 2.0 * l / nx as f64;
        let ny = ((w / h).ceil() as usize).max(1);
        let flat = manta_mesh::rectangle_structured(
            -l,
            0.0,
            2.0 * l,
            w,
            nx,
            ny,
            manta_mesh::DiagonalPattern::Alternating,
        )
        .unwrap();
        let mesh = if std::env::var("UNSTRUCTURED").is_ok() {
            let domain = PlanarDomain {
                outer: vec![[-l, 0.0], [0.0, 0.0], [l, 0.0], [l, w], [0.0, w], [-l, w]],
                holes: vec![],
                constraints: vec![],
            };
            mesh_planar(&domain, &|_| h, 1_000_000).unwrap()
        } else {
            flat
        };
        let mesh = mesh.map(|p| {
            if p[0] <= 0.0 {
                [p[0], p[1], 0.0]
            } else {
                [p[0] * th.cos(), p[1], p[0] * th.sin()]
            }
        });
        let reg: Vec<usize> = mesh
            .triangles
            .iter()
            .map(|tri| {
                let c: f64 = tri.iter().map(|&n| mesh.nodes[n][0]).sum::<f64>();
                usize::from(c > 0.0)
            })
            .collect();
        let fold: Vec<usize> = mesh.nodes_where(|p| p[0].abs() < 1e-9 && p[2].abs() < 1e-9);
        let mut spec = ShellSpec::new(
            mesh.clone(),
            t,
            Material::StVenantKirchhoff {
                youngs: e,
                poisson: nu,
            },
        );
        if std::env::var("NOFOLD").is_err() {
            spec.regions = Some(reg);
        }
        let (xe, ze) = (l * th.cos(), l * th.sin());
        let at_end = move |p: [f64; 3]| {
            (p[0] + l).abs() < 1e-9 || ((p[0] - xe).abs() < 1e-9 && (p[2] - ze).abs() < 1e-9)
        };
        spec.fix_nodes_where(at_end, &[0, 1, 2]);
        spec.edges_where(at_end, EdgeCondition::Clamped);
        spec.symmetry_plane(1, 0.0, 1e-9);
        spec.symmetry_plane(1, w, 1e-9);
        for &n in &fold {
            let y = mesh.nodes[n][1];
            let share = if y.abs() < 1e-9 || (y - w).abs() < 1e-9 {
                0.5
            } else {
                1.0
            };
            spec.loads.push(manta_model::Load::NodalForce {
                node: n,
                force: [0.0, 0.0, -share * w / ny as f64],
                scaled: true,
            });
        }
        let mut model = ShellModel::new(spec).unwrap();
        let lambda = 1e-6;
        let u = linear_response(&mut model, lambda).unwrap();
        let uz = fold.iter().map(|&n| u[3 * n + 2]).sum::<f64>() / fold.len() as f64 / lambda;
        println!(
            "h {h:.4} nodes {} fold_uz {uz:.8e} error {:+.4e}",
            model.node_count(),
            uz / uz_exact - 1.0
        );
    }
}

/// Linear response of `spec` to its (scaled) loads: compliance `f . u` (N mm), the full
/// displacement per unit load factor and the node count.
fn linear_compliance(spec: ShellSpec) -> (f64, Vec<f64>, usize) {
    use manta_verify::linear::{linear_compliance, COMPLIANCE_LOAD_FACTOR};
    let mut model = ShellModel::new(spec).unwrap();
    let (work, u) = linear_compliance(&mut model).unwrap();
    let lambda = COMPLIANCE_LOAD_FACTOR;
    let full = model.full_displacement(&u, lambda);
    (
        work,
        full.iter().map(|v| v / lambda).collect(),
        model.node_count(),
    )
}

/// `axi RISE OUTER H...`: cap (R = 8, rise RISE) + flat annulus to OUTER, clamped at OUTER,
/// rigid fold at R (NOFOLD=1: smooth fits across), pressure 1 kPa on both, linear; against
/// the axisymmetric reference of [`manta_verify::axisymmetric`] (Richardson of two fine
/// solves).
fn axi_mode(args: &[f64]) {
    use manta_verify::axisymmetric::{AxisymmetricLoad, AxisymmetricShell, Domain, Edge};
    use manta_verify::meshes::CapAnnulus;
    let (hr, outer) = (args[0], args[1]);
    let (a, t, e, nu, p) = (8.0, 0.75, 26.0, 0.45, 1e-3);
    let n1 = env_f("AXI_N").unwrap_or(250.0) as usize;
    let shell = AxisymmetricShell {
        base_radius: a,
        rise: hr,
        outer_radius: outer,
        thickness: t,
        youngs: e,
        poisson: nu,
        edge: if std::env::var("HINGED").is_ok() {
            Edge::Hinged
        } else {
            Edge::Clamped
        },
        domain: if std::env::var("ANNULUS").is_ok() {
            Domain::AnnulusOnly
        } else {
            Domain::CapAndAnnulus
        },
    };
    // PATCH=b: the rigid disk pushed by 1 mm, stiffness u . K u in place of the compliance
    let load = env_f("PATCH").map_or(AxisymmetricLoad::Pressure(p), AxisymmetricLoad::RigidPatch);
    let reference = shell.solve_extrapolated(load, n1).unwrap();
    let (c1, w1) = (reference.coarse.work, reference.coarse.first_uz);
    let (c2, w2) = (reference.fine.work, reference.fine.first_uz);
    let (c_ref, w_ref) = (reference.work, reference.first_uz);
    println!(
        "axisymmetric reference: compliance {c_ref:.10e} (N {n1}: {c1:.10e}, 2N: {c2:.10e}) w_apex {w_ref:.10e} ({w1:.10e}, {w2:.10e})"
    );
    let mut prev: Option<(f64, f64)> = None;
    for &h in &args[2..] {
        let annulus = std::env::var("ANNULUS").is_ok();
        let (mesh, region) = CapAnnulus {
            domain: if annulus {
                Domain::AnnulusOnly
            } else {
                Domain::CapAndAnnulus
            },
            // FOLD_H=f: size f h within FOLD_BAND (mm, default 1.5) of the base circle
            fold_refinement: env_f("FOLD_H").map(|f| (f, env_f("FOLD_BAND").unwrap_or(1.5))),
            // PATCH=b: conforming circle at horizontal radius b on the cap
            patch_radius: env_f("PATCH"),
            ..CapAnnulus::new(a, hr, outer, h)
        }
        .mesh()
        .unwrap();
        let on_rim = move |q: [f64; 3]| {
            let r = (q[0] * q[0] + q[1] * q[1]).sqrt();
            (r - outer).abs() < 1e-6 * outer || (annulus && (r - a).abs() < 1e-6 * a)
        };
        let apex = (0..mesh.nodes.len())
            .min_by(|&i, &j| {
                let r = |k: usize| mesh.nodes[k][0].hypot(mesh.nodes[k][1]);
                r(i).total_cmp(&r(j))
            })
            .unwrap();
        let triangles = mesh.triangles.clone();
        let mut spec = ShellSpec::new(
            mesh.clone(),
            t,
            Material::StVenantKirchhoff {
                youngs: e,
                poisson: nu,
            },
        );
        spec.fix_nodes_where(on_rim, &[0, 1, 2]);
        if std::env::var("HINGED").is_err() {
            spec.edges_where(on_rim, EdgeCondition::Clamped);
        }
        if std::env::var("NOFOLD").is_err() {
            spec.regions = Some(region);
        }
        if let Some(beta) = env_f("BETA") {
            spec.crease_penalty = beta;
        }
        if let Some(b) = env_f("PATCH") {
            // rigid disk pushed by 1 mm (u_z = -1, in-plane free), its circle clamped on
            // both sides (the patch is a part of its own), as DomeCell::clamp_patch_edge
            let pn = mesh.nodes_where(|q| q[0].hypot(q[1]) <= b * (1.0 + 1e-9) && q[2] > 0.0);
            let parts: Vec<usize> = mesh
                .triangles
                .iter()
                .map(|tri| usize::from(tri.iter().all(|k| pn.binary_search(k).is_ok())))
                .collect();
            spec.parts = Some(parts);
            spec.edges_where(
                move |q: [f64; 3]| (q[0].hypot(q[1]) - b).abs() < 1e-6 && q[2] > 0.0,
                EdgeCondition::Clamped,
            );
            let (f, n) = solve_patch(spec, &pn, 1e-3);
            let k = f / 1e-3;
            let rate = prev.map_or(String::new(), |(hp, ep)| {
                format!(
                    " rate {:.2}",
                    ((k / c_ref - 1.0).abs() / ep).ln() / (h / hp).ln()
                )
            });
            println!(
                "h {h:6.4} nodes {n:7} patch_nodes {:4} k {k:.8e} error {:+.4e}{rate}",
                pn.len(),
                k / c_ref - 1.0
            );
            prev = Some((h, (k / c_ref - 1.0).abs()));
            continue;
        }
        spec.cavities.push(Cavity {
            name: "under".into(),
            triangles,
            control: CavityControl::Pressure {
                reference_pressure: -p,
                scaled: true,
            },
        });
        let (c, u, n) = linear_compliance(spec);
        let w = u[3 * apex + 2];
        let rate = prev.map_or(String::new(), |(hp, ep)| {
            format!(
                " rate {:.2}",
                ((c / c_ref - 1.0).abs() / ep).ln() / (h / hp).ln()
            )
        });
        println!(
            "h {h:6.4} nodes {n:7} apex_r {:.4} compliance {c:.8e} error {:+.4e} w_apex {w:.8e} error {:+.4e}{rate}",
            mesh.nodes[apex][0].hypot(mesh.nodes[apex][1]),
            c / c_ref - 1.0,
            w.abs() / w_ref.abs() - 1.0
        );
        prev = Some((h, (c / c_ref - 1.0).abs()));
    }
}
