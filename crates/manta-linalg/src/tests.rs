//! Unit tests of the crate.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::dense::symmetric_eigen;

fn rnd(seed: u64) -> f64 {
    // splitmix64 -> [0,1)
    let mut z = seed
        .wrapping_mul(0x2545_F491_4F6C_DD1D)
        .wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Triangle mesh of an `nx x ny` node grid.
pub(crate) fn tri_grid(nx: usize, ny: usize) -> Vec<Vec<usize>> {
    let mut els = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = j * nx + i;
            els.push(vec![a, a + 1, a + nx + 1]);
            els.push(vec![a + nx + 1, a + nx, a]);
        }
    }
    els
}

/// Deterministic pseudo-random symmetric element kernel.
fn random_kernel(dpn: usize) -> impl Fn(usize, &mut LocalContribution) -> Result<(), ()> + Sync {
    move |e, loc| {
        let nd = loc.nodes.len() * dpn;
        loc.energy = rnd(e as u64 * 7 + 1) - 0.3;
        for (i, g) in loc.gradient.iter_mut().enumerate() {
            *g = rnd((e * 1000 + i) as u64) - 0.5;
        }
        if loc.want_hessian {
            for i in 0..nd {
                for j in i..nd {
                    let v = rnd((e * 100_000 + i * 100 + j) as u64 + 17) - 0.5;
                    loc.hessian[i * nd + j] = v;
                    loc.hessian[j * nd + i] = v;
                }
            }
        }
        Ok(())
    }
}

#[test]
fn pattern_positions_small() {
    let els: Vec<Vec<usize>> = vec![vec![0, 1], vec![3, 1, 2]];
    let p = SparsityPattern::from_element_nodes(5, 2, els.iter().map(|v| v.as_slice()));
    assert_eq!(p.n(), 10);
    // node0: 3, node1: 7, node2: 7, node3: 11, node4 (isolated): 3
    assert_eq!(p.nnz(), 3 + 7 + 7 + 11 + 3);
    assert_eq!(p.col_ptr().len(), 11);
    let coupled =
        |a: usize, b: usize| a == b || els.iter().any(|e| e.contains(&a) && e.contains(&b));
    for col in 0..10 {
        for row in 0..10 {
            let pos = p.position(row, col);
            if row > col {
                assert!(pos.is_none());
                continue;
            }
            let expect = coupled(row / 2, col / 2);
            assert_eq!(pos.is_some(), expect, "({row},{col})");
            if let Some(k) = pos {
                assert_eq!(p.row_idx()[k], row);
                assert!(k >= p.col_ptr()[col] && k < p.col_ptr()[col + 1]);
            }
        }
        // rows strictly increasing, diagonal last
        let r = &p.row_idx()[p.col_ptr()[col]..p.col_ptr()[col + 1]];
        assert!(r.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*r.last().unwrap(), col);
    }
    assert!(p.position(0, 4).is_none()); // node 0 - node 2 not coupled
    assert!(p.position(2, 6).is_some()); // node 1 - node 3
    assert!(p.position(11, 11).is_none());
}

#[test]
fn assembly_matches_dense() {
    let dpn = 3;
    let (nx, ny) = (7, 5);
    let nn = nx * ny;
    let els = tri_grid(nx, ny);
    let asm = Assembler::new(nn, dpn, els.clone());
    assert_eq!(asm.num_elements(), els.len());
    assert_eq!(asm.element_nodes(3), els[3].as_slice());
    let n = nn * dpn;
    let pat = asm.pattern().clone();
    let mut g = vec![1.0; n];
    let mut vals = vec![1.0; pat.nnz()];
    let kernel = random_kernel(dpn);
    let energy = asm.assemble(&mut g, Some(&mut vals), &kernel).unwrap();

    // naive dense assembly
    let mut dg = vec![0.0; n];
    let mut dk = vec![0.0; n * n];
    let mut de = 0.0;
    for (e, nodes) in els.iter().enumerate() {
        let nd = nodes.len() * dpn;
        let mut loc = LocalContribution {
            nodes: nodes.clone(),
            energy: 0.0,
            gradient: vec![0.0; nd],
            hessian: vec![0.0; nd * nd],
            want_hessian: true,
        };
        kernel(e, &mut loc).unwrap();
        de += loc.energy;
        for (p, &a) in nodes.iter().enumerate() {
            for i in 0..dpn {
                dg[a * dpn + i] += loc.gradient[p * dpn + i];
                for (q, &b) in nodes.iter().enumerate() {
                    for j in 0..dpn {
                        dk[(a * dpn + i) * n + b * dpn + j] +=
                            loc.hessian[(p * dpn + i) * nd + q * dpn + j];
                    }
                }
            }
        }
    }
    assert!((energy - de).abs() < 1e-12);
    for i in 0..n {
        assert!((g[i] - dg[i]).abs() < 1e-12);
    }
    let m = SymmetricMatrix {
        pattern: pat.clone(),
        values: vals.clone(),
    };
    let full = m.to_dense();
    for i in 0..n {
        for j in 0..n {
            assert!((full[i * n + j] - dk[i * n + j]).abs() < 1e-12, "({i},{j})");
        }
    }
    // mul_vec vs dense
    let x: Vec<f64> = (0..n).map(|i| rnd(i as u64 + 99) - 0.5).collect();
    let mut y = vec![0.0; n];
    m.mul_vec(&x, &mut y);
    for i in 0..n {
        let yi: f64 = (0..n).map(|j| dk[i * n + j] * x[j]).sum();
        assert!((y[i] - yi).abs() < 1e-12);
    }
    // diagonal, add_to
    let d = m.diagonal();
    for i in 0..n {
        assert_eq!(d[i], full[i * n + i]);
    }
    let mut m2 = m.clone();
    assert!(m2.add_to(5, 1, 2.5));
    assert_eq!(
        m2.values[pat.position(1, 5).unwrap()],
        vals[pat.position(1, 5).unwrap()] + 2.5
    );
    assert!(!m2.add_to(0, n - 1, 1.0));

    // gradient-only assembly
    let mut g2 = vec![0.0; n];
    let e2 = asm
        .assemble(&mut g2, None, |e, loc: &mut LocalContribution| {
            assert!(!loc.want_hessian);
            kernel(e, loc)
        })
        .unwrap();
    assert_eq!(e2.to_bits(), energy.to_bits());
    assert_eq!(g2, g);
}

#[test]
fn assembly_deterministic_across_thread_counts() {
    let dpn = 3;
    let (nx, ny) = (40, 30);
    let asm = Assembler::new(nx * ny, dpn, tri_grid(nx, ny));
    let n = asm.pattern().n();
    let nnz = asm.pattern().nnz();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut g = vec![0.0; n];
            let mut v = vec![0.0; nnz];
            let e = asm
                .assemble(&mut g, Some(&mut v), random_kernel(dpn))
                .unwrap();
            (
                e.to_bits(),
                g.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            )
        })
    };
    let a = run(1);
    let b = run(2);
    let c = run(3);
    assert!(a == b, "1 vs 2 threads differ");
    assert!(a == c, "1 vs 3 threads differ");
    let limited = crate::with_assembly_threads(1, || run(3));
    assert!(
        a == limited,
        "a thread limited to one assembly thread differs"
    );

    // the split assembly (this grid is split: 2262 elements) against a serial sum
    let els = tri_grid(nx, ny);
    let kernel = random_kernel(dpn);
    let (mut g, mut v) = (vec![0.0; n], vec![0.0; nnz]);
    for (e, nodes) in els.iter().enumerate() {
        let nd = nodes.len() * dpn;
        let mut loc = LocalContribution {
            nodes: nodes.clone(),
            gradient: vec![0.0; nd],
            hessian: vec![0.0; nd * nd],
            want_hessian: true,
            ..Default::default()
        };
        kernel(e, &mut loc).unwrap();
        for (p, &na) in nodes.iter().enumerate() {
            for (q, &nb) in nodes.iter().enumerate() {
                for i in 0..dpn {
                    g[na * dpn + i] += if q == 0 {
                        loc.gradient[p * dpn + i]
                    } else {
                        0.0
                    };
                    for j in 0..dpn {
                        let (row, col) = (na * dpn + i, nb * dpn + j);
                        if row <= col {
                            let k = asm.pattern().position(row, col).unwrap();
                            v[k] += loc.hessian[(p * dpn + i) * nd + q * dpn + j];
                        }
                    }
                }
            }
        }
    }
    let worst = |bits: &[u64], reference: &[f64]| {
        bits.iter()
            .zip(reference)
            .map(|(&x, y)| (f64::from_bits(x) - y).abs())
            .fold(0.0_f64, f64::max)
    };
    assert!(
        worst(&a.1, &g) < 1e-12,
        "gradient differs from the serial sum"
    );
    assert!(
        worst(&a.2, &v) < 1e-12,
        "tangent differs from the serial sum"
    );
}

#[test]
fn assembly_returns_first_error() {
    let asm = Assembler::new(30, 2, tri_grid(6, 5));
    let mut g = vec![0.0; asm.pattern().n()];
    let r = asm.assemble(&mut g, None, |e, _loc| {
        if e == 17 || e == 5 || e == 33 {
            Err(e)
        } else {
            Ok(())
        }
    });
    assert_eq!(r, Err(5));
}

/// 2D grid "vector Laplacian" with 3 dofs per node plus a random positive diagonal.
fn grid_spd(nx: usize, ny: usize) -> SymmetricMatrix {
    let dpn = 3;
    let mut els = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = j * nx + i;
            els.push(vec![a, a + 1, a + nx + 1, a + nx]);
        }
    }
    let asm = Assembler::new(nx * ny, dpn, els);
    let b = [[2.0, 0.5, 0.0], [0.5, 2.0, 0.3], [0.0, 0.3, 1.0]];
    let mut g = vec![0.0; asm.pattern().n()];
    let mut v = vec![0.0; asm.pattern().nnz()];
    asm.assemble(
        &mut g,
        Some(&mut v),
        |_e, loc: &mut LocalContribution| -> Result<(), ()> {
            // 4-cycle graph Laplacian (x) B
            let l4 = |p: usize, q: usize| -> f64 {
                if p == q {
                    2.0
                } else if (p + 1) % 4 == q || (q + 1) % 4 == p {
                    -1.0
                } else {
                    0.0
                }
            };
            let nd = 12;
            for p in 0..4 {
                for q in 0..4 {
                    for i in 0..3 {
                        for j in 0..3 {
                            loc.hessian[(p * 3 + i) * nd + q * 3 + j] = l4(p, q) * b[i][j];
                        }
                    }
                }
            }
            Ok(())
        },
    )
    .unwrap();
    let mut m = SymmetricMatrix {
        pattern: asm.pattern().clone(),
        values: v,
    };
    for i in 0..m.n() {
        assert!(m.add_to(i, i, 0.01 + rnd(i as u64 + 5)));
    }
    m
}

#[test]
fn ldlt_solve_accuracy_spd_grid() {
    let m = grid_spd(32, 32);
    let n = m.n();
    assert_eq!(n, 3072);
    let b: Vec<f64> = (0..n).map(|i| rnd(i as u64 + 1234) - 0.5).collect();
    for kind in [
        FactorKind::Auto,
        FactorKind::Simplicial,
        FactorKind::Supernodal,
    ] {
        let mut s = LdltSolver::with_kind(&m.pattern, kind).unwrap();
        if kind == FactorKind::Supernodal {
            assert!(s.is_supernodal());
        }
        if kind == FactorKind::Simplicial {
            assert!(!s.is_supernodal());
        }
        assert!(matches!(
            s.solve_in_place(&mut b.clone()),
            Err(LinalgError::NotFactorized)
        ));
        let inertia = s.factorize(&m.values).unwrap();
        assert_eq!(
            inertia,
            Inertia {
                negative: 0,
                zero: 0,
                positive: n
            }
        );
        assert_eq!(s.inertia(), Some(inertia));
        let mut x = b.clone();
        s.solve_in_place(&mut x).unwrap();
        let mut ax = vec![0.0; n];
        m.mul_vec(&x, &mut ax);
        let r: f64 = ax
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let bn: f64 = b.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(r / bn < 1e-10, "{kind:?}: relative residual {}", r / bn);
        // refactorisation with new values reuses the symbolic analysis
        let vals2: Vec<f64> = m.values.iter().map(|v| 2.0 * v).collect();
        s.factorize(&vals2).unwrap();
        let mut x2 = b.clone();
        s.solve_in_place(&mut x2).unwrap();
        for i in 0..n {
            assert!((x2[i] - 0.5 * x[i]).abs() < 1e-9 * (1.0 + x[i].abs()));
        }
    }
}

/// 1D chain: element matrices [[1,-1],[-1,1]]; `dirichlet` adds 1 at both ends to get tridiag(-1,2,-1).
fn chain(n: usize, dirichlet: bool) -> SymmetricMatrix {
    let els: Vec<Vec<usize>> = (0..n - 1).map(|i| vec![i, i + 1]).collect();
    let asm = Assembler::new(n, 1, els);
    let mut g = vec![0.0; n];
    let mut v = vec![0.0; asm.pattern().nnz()];
    asm.assemble(
        &mut g,
        Some(&mut v),
        |_e, loc: &mut LocalContribution| -> Result<(), ()> {
            loc.hessian.copy_from_slice(&[1.0, -1.0, -1.0, 1.0]);
            Ok(())
        },
    )
    .unwrap();
    let mut m = SymmetricMatrix {
        pattern: asm.pattern().clone(),
        values: v,
    };
    if dirichlet {
        m.add_to(0, 0, 1.0);
        m.add_to(n - 1, n - 1, 1.0);
    }
    m
}

fn chain_eig(n: usize, k: usize) -> f64 {
    2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos()
}

#[test]
fn inertia_of_shifted_chain() {
    let n = 300;
    let m = chain(n, true);
    let exact: Vec<f64> = (1..=n).map(|k| chain_eig(n, k)).collect();
    for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
        let mut s = LdltSolver::with_kind(&m.pattern, kind).unwrap();
        for &sigma in &[-0.5, 0.0001, 0.013, 0.55, 1.05, 1.7, 2.9, 3.99, 4.5] {
            let mut a = m.clone();
            for i in 0..n {
                a.add_to(i, i, -sigma);
            }
            let expect = exact.iter().filter(|&&l| l < sigma).count();
            let min_gap = exact
                .iter()
                .map(|l| (l - sigma).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(min_gap > 1e-6, "test shift too close to an eigenvalue");
            let inertia = s.factorize(&a.values).unwrap();
            assert_eq!(inertia.negative, expect, "{kind:?} sigma={sigma}");
            assert_eq!(inertia.positive, n - expect);
            assert_eq!(inertia.zero, 0);
        }
    }
}

#[test]
fn singular_free_free_chain() {
    let n = 50;
    let m = chain(n, false);
    for kind in [
        FactorKind::Simplicial,
        FactorKind::Supernodal,
        FactorKind::Auto,
    ] {
        let mut s = LdltSolver::with_kind(&m.pattern, kind).unwrap();
        let err = s.factorize(&m.values).unwrap_err();
        match err {
            LinalgError::Singular {
                dof,
                relative_pivot,
            } => {
                assert!(dof < n);
                assert!(relative_pivot.abs() <= 1e-13);
            }
            other => panic!("expected Singular, got {other:?}"),
        }
        let msg = err.to_string();
        assert!(msg.starts_with("singular tangent: pivot"), "{msg}");
        assert!(msg.contains("rigid-body mode"), "{msg}");
        assert!(s.inertia().is_none());
        assert!(matches!(
            s.solve_in_place(&mut vec![0.0; n]),
            Err(LinalgError::NotFactorized)
        ));

        // fix one dof: now SPD
        let mut a = m.clone();
        let mut fixed = vec![false; n];
        fixed[17] = true;
        a.apply_fixed(&fixed, 1.0);
        let inertia = s.factorize(&a.values).unwrap();
        assert_eq!(
            inertia,
            Inertia {
                negative: 0,
                zero: 0,
                positive: n
            }
        );
        let mut x = vec![1.0; n];
        x[17] = 0.0;
        s.solve_in_place(&mut x).unwrap();
        assert!(x.iter().all(|v| v.is_finite()));
        assert_eq!(x[17], 0.0);
    }
}

#[test]
fn singular_message_format_and_bad_input() {
    let e = LinalgError::Singular {
        dof: 1234,
        relative_pivot: 3.1e-17,
    };
    let want = "singular tangent: pivot 3.1e-17 (relative) at dof 1234 (node 411, component 1): a rigid-body mode or missing support?";
    // the diagnostic dofs-per-node is process-global and other tests create solvers
    // concurrently, so retry a few times
    let ok = (0..1000).any(|_| {
        set_diagnostic_dofs_per_node(3);
        e.to_string() == want
    });
    assert!(ok, "{}", e);
    let m = chain(10, true);
    let mut s = LdltSolver::new(&m.pattern).unwrap();
    let mut v = m.values.clone();
    v[4] = f64::NAN;
    assert!(matches!(
        s.factorize(&v),
        Err(LinalgError::NotFinite { index: 4, .. })
    ));
    assert!(matches!(
        s.factorize(&v[..3]),
        Err(LinalgError::DimensionMismatch { .. })
    ));
    // exact zero matrix -> Singular, not panic
    assert!(matches!(
        s.factorize(&vec![0.0; v.len()]),
        Err(LinalgError::Singular { .. })
    ));
    s.factorize(&m.values).unwrap();
    let mut r = vec![0.0; 10];
    r[3] = f64::INFINITY;
    assert!(matches!(
        s.solve_in_place(&mut r),
        Err(LinalgError::NotFinite { .. })
    ));
    assert!(matches!(
        s.solve_in_place(&mut [0.0; 3]),
        Err(LinalgError::DimensionMismatch { .. })
    ));
}

fn dense_inertia(a: &[f64], n: usize) -> Inertia {
    let (w, _) = symmetric_eigen(a, n);
    let scale = w.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let mut i = Inertia::default();
    for l in w {
        if l.abs() <= 1e-12 * scale {
            i.zero += 1;
        } else if l < 0.0 {
            i.negative += 1;
        } else {
            i.positive += 1;
        }
    }
    i
}

#[test]
fn dense_jacobi_matches_chain() {
    let n = 20;
    let m = chain(n, true);
    let (w, v) = symmetric_eigen(&m.to_dense(), n);
    for k in 0..n {
        assert!((w[k] - chain_eig(n, k + 1)).abs() < 1e-12);
    }
    // orthonormal eigenvectors
    for a in 0..n {
        for b in 0..n {
            let d: f64 = (0..n).map(|i| v[i * n + a] * v[i * n + b]).sum();
            assert!((d - if a == b { 1.0 } else { 0.0 }).abs() < 1e-12);
        }
    }
}

#[test]
fn low_rank_solve_and_inertia_vs_dense() {
    let n = 30;
    let base = chain(n, true);
    for &sigma in &[0.3, 1.1] {
        let mut k = base.clone();
        for i in 0..n {
            k.add_to(i, i, -sigma);
        }
        let mut s = LdltSolver::new(&k.pattern).unwrap();
        let ki = s.factorize(&k.values).unwrap();
        assert_eq!(ki, dense_inertia(&k.to_dense(), n));
        let coef_sets: [&[f64]; 4] = [&[2.5], &[-3.0], &[1.5, -0.7, 40.0], &[-0.2, -5.0]];
        for (t, coefs) in coef_sets.iter().enumerate() {
            let terms: Vec<LowRankTerm> = coefs
                .iter()
                .enumerate()
                .map(|(r, &c)| LowRankTerm {
                    coefficient: c,
                    vector: (0..n)
                        .map(|i| rnd((t * 1000 + r * 100 + i) as u64 + 7) - 0.5)
                        .collect(),
                })
                .collect();
            let mut full = k.to_dense();
            for term in &terms {
                for i in 0..n {
                    for j in 0..n {
                        full[i * n + j] += term.coefficient * term.vector[i] * term.vector[j];
                    }
                }
            }
            let b: Vec<f64> = (0..n).map(|i| rnd(i as u64 + 555) - 0.5).collect();
            let mut x = b.clone();
            solve_low_rank_updated(&s, &terms, &mut x).unwrap();
            let res: f64 = (0..n)
                .map(|i| {
                    let r: f64 = (0..n).map(|j| full[i * n + j] * x[j]).sum::<f64>() - b[i];
                    r * r
                })
                .sum::<f64>()
                .sqrt();
            assert!(res < 1e-10, "sigma={sigma} coefs={coefs:?} residual {res}");
            let inertia = inertia_low_rank_updated(&s, &terms).unwrap();
            let expect = dense_inertia(&full, n);
            assert_eq!(inertia, expect, "sigma={sigma} coefs={coefs:?}");
        }
    }
}

#[test]
fn low_rank_changes_inertia_and_detects_singularity() {
    // K = I (n=5 chain with big diagonal is fine), c g g^T with g = e_0, c = -1 -> singular
    let n = 5;
    let els: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    let asm = Assembler::new(n, 1, els);
    let mut k = SymmetricMatrix::zeros(asm.pattern().clone());
    for i in 0..n {
        k.add_to(i, i, 1.0);
    }
    let mut s = LdltSolver::new(&k.pattern).unwrap();
    s.factorize(&k.values).unwrap();
    let mut g = vec![0.0; n];
    g[0] = 1.0;
    let neg = [LowRankTerm {
        coefficient: -3.0,
        vector: g.clone(),
    }];
    assert_eq!(
        inertia_low_rank_updated(&s, &neg).unwrap(),
        Inertia {
            negative: 1,
            zero: 0,
            positive: 4
        }
    );
    let sing = [LowRankTerm {
        coefficient: -1.0,
        vector: g.clone(),
    }];
    assert_eq!(
        inertia_low_rank_updated(&s, &sing).unwrap(),
        Inertia {
            negative: 0,
            zero: 1,
            positive: 4
        }
    );
    let mut r = vec![1.0; n];
    assert!(matches!(
        solve_low_rank_updated(&s, &sing, &mut r),
        Err(LinalgError::SingularLowRank { term: 0, .. })
    ));
    let zero = [LowRankTerm {
        coefficient: 0.0,
        vector: g,
    }];
    assert!(matches!(
        inertia_low_rank_updated(&s, &zero),
        Err(LinalgError::InvalidArgument(_))
    ));
}

#[test]
fn eigen_smallest_of_chain() {
    let n = 200;
    let m = chain(n, true);
    let mut s = LdltSolver::new(&m.pattern).unwrap();
    s.factorize(&m.values).unwrap();
    let est = eigenvalues_near_zero(&m, &s, None, None, 1, 30).unwrap();
    let exact = chain_eig(n, 1);
    assert!(
        ((est.values[0] - exact) / exact).abs() < 1e-8,
        "{} vs {exact}",
        est.values[0]
    );
    assert!(est.residuals[0] < 1e-8);
    // eigenvector ~ sin(i*pi/(n+1))
    let v = &est.vectors[0];
    let sign = v[n / 2].signum();
    let nrm = (2.0 / (n as f64 + 1.0)).sqrt();
    for (i, vi) in v.iter().enumerate() {
        let e = nrm * ((i + 1) as f64 * std::f64::consts::PI / (n as f64 + 1.0)).sin();
        assert!((sign * vi - e).abs() < 1e-5);
    }
    // several values, ascending
    let est = eigenvalues_near_zero(&m, &s, None, None, 3, 60).unwrap();
    for k in 0..3 {
        let ex = chain_eig(n, k + 1);
        assert!(
            ((est.values[k] - ex) / ex).abs() < 1e-8,
            "k={k}: {} vs {ex}",
            est.values[k]
        );
    }

    // uniform mass 2: lambda/2
    let mass = vec![2.0; n];
    let est = eigenvalues_near_zero(&m, &s, Some(&mass), None, 1, 30).unwrap();
    assert!(((est.values[0] - exact / 2.0) / (exact / 2.0)).abs() < 1e-8);
    let xm: f64 = est.vectors[0].iter().map(|x| 2.0 * x * x).sum();
    assert!((xm - 1.0).abs() < 1e-12);
}

#[test]
fn eigen_generalized_nonuniform_mass_and_fixed_vs_dense() {
    let n = 60;
    let base = chain(n, true);
    // indefinite: eigenvalues nearest zero of K - 0.5 I
    let mut m = base.clone();
    for i in 0..n {
        m.add_to(i, i, -0.5);
    }
    let mass: Vec<f64> = (0..n).map(|i| 0.5 + rnd(i as u64 + 3)).collect();
    let mut fixed = vec![false; n];
    fixed[10] = true;
    fixed[41] = true;
    let mut a = m.clone();
    a.apply_fixed(&fixed, 1.0);
    let mut s = LdltSolver::new(&a.pattern).unwrap();
    s.factorize(&a.values).unwrap();
    let est = eigenvalues_near_zero(&a, &s, Some(&mass), Some(&fixed), 2, 200).unwrap();

    // dense reference on free dofs: M^{-1/2} K M^{-1/2}
    let free: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
    let nf = free.len();
    let full = a.to_dense();
    let mut red = vec![0.0; nf * nf];
    for (p, &i) in free.iter().enumerate() {
        for (q, &j) in free.iter().enumerate() {
            red[p * nf + q] = full[i * n + j] / (mass[i] * mass[j]).sqrt();
        }
    }
    let (w, _) = symmetric_eigen(&red, nf);
    let mut near: Vec<f64> = w.clone();
    near.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    let mut want = near[..2].to_vec();
    want.sort_by(f64::total_cmp);
    for k in 0..2 {
        assert!(
            ((est.values[k] - want[k]) / want[k]).abs() < 1e-8,
            "k={k}: {} vs {}",
            est.values[k],
            want[k]
        );
        assert_eq!(est.vectors[k][10], 0.0);
        assert_eq!(est.vectors[k][41], 0.0);
    }
    assert!(est.values[0] <= est.values[1]);
}
