//! The 10-node tetrahedron (ABAQUS/CalculiX C3D10): shape functions, quadrature rules and the
//! 6-node triangular faces.
//!
//! Node order: corners 1-4, then mid-edge nodes 5:(1-2), 6:(2-3), 7:(3-1), 8:(1-4), 9:(2-4),
//! 10:(3-4) (0-based here: corners 0..=3, mid-edge nodes 4..=9). Reference coordinates
//! `(xi, eta, zeta)` with barycentric `L = (1 - xi - eta - zeta, xi, eta, zeta)`:
//! `N_a = L_a (2 L_a - 1)` at the corners and `N_ab = 4 L_a L_b` at the mid-edge nodes.

/// Corner pairs of the mid-edge nodes 4..=9.
pub const EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)];

/// The four faces as 6-node triangles (3 corners then the mid-edge nodes of edges 1-2, 2-3,
/// 3-1 of the face), in the ABAQUS face order S1 = (1-2-3), S2 = (1-4-2), S3 = (2-4-3),
/// S4 = (3-4-1). For a positively oriented tetrahedron (see [`orientation`]) the right-handed
/// normal of each face points INTO the element.
pub const FACES: [[usize; 6]; 4] = [
    [0, 1, 2, 4, 5, 6],
    [0, 3, 1, 7, 8, 4],
    [1, 3, 2, 8, 9, 5],
    [2, 3, 0, 9, 7, 6],
];

/// `(x2 - x1) . ((x3 - x1) x (x4 - x1))` of the corners: six times the signed volume of the
/// straight tetrahedron. Positive for the orientation this element expects.
pub fn orientation(x: &[[f64; 3]]) -> f64 {
    let d = |a: usize| [x[a][0] - x[0][0], x[a][1] - x[0][1], x[a][2] - x[0][2]];
    let (a, b, c) = (d(1), d(2), d(3));
    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
}

/// Shape functions at `(xi, eta, zeta)`.
pub fn shape(p: [f64; 3]) -> [f64; 10] {
    let l = [1.0 - p[0] - p[1] - p[2], p[0], p[1], p[2]];
    let mut n = [0.0; 10];
    for a in 0..4 {
        n[a] = l[a] * (2.0 * l[a] - 1.0);
    }
    for (k, &(a, b)) in EDGES.iter().enumerate() {
        n[4 + k] = 4.0 * l[a] * l[b];
    }
    n
}

/// Shape function derivatives `dN_a / d(xi, eta, zeta)`.
pub fn shape_derivatives(p: [f64; 3]) -> [[f64; 3]; 10] {
    let l = [1.0 - p[0] - p[1] - p[2], p[0], p[1], p[2]];
    let dl = [
        [-1.0, -1.0, -1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let mut d = [[0.0; 3]; 10];
    for a in 0..4 {
        for j in 0..3 {
            d[a][j] = (4.0 * l[a] - 1.0) * dl[a][j];
        }
    }
    for (k, &(a, b)) in EDGES.iter().enumerate() {
        for j in 0..3 {
            d[4 + k][j] = 4.0 * (l[b] * dl[a][j] + l[a] * dl[b][j]);
        }
    }
    d
}

/// The 4-point rule of C3D10 (degree 2, weights 1/24 on the reference volume 1/6): exact
/// stiffness of straight-sided elements in the small-strain limit.
pub fn stiffness_rule() -> Vec<([f64; 3], f64)> {
    let a = 0.585_410_196_624_968_5;
    let b = 0.138_196_601_125_010_5;
    vec![
        ([b, b, b], 1.0 / 24.0),
        ([a, b, b], 1.0 / 24.0),
        ([b, a, b], 1.0 / 24.0),
        ([b, b, a], 1.0 / 24.0),
    ]
}

/// Gauss–Legendre points and weights on `[0, 1]` (Newton on the Legendre recurrence).
pub fn gauss_legendre_unit(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Collapsed (Duffy) product rule on the reference tetrahedron with `n` Gauss points per
/// direction: `xi = u`, `eta = v (1 - u)`, `zeta = w (1 - u)(1 - v)`, Jacobian
/// `(1 - u)^2 (1 - v)`; positive weights, exact for polynomials of degree `2n - 3`.
pub fn collapsed_rule(n: usize) -> Vec<([f64; 3], f64)> {
    let g = gauss_legendre_unit(n);
    let mut out = Vec::with_capacity(n * n * n);
    for &(u, wu) in &g {
        for &(v, wv) in &g {
            for &(w, ww) in &g {
                let p = [u, v * (1.0 - u), w * (1.0 - u) * (1.0 - v)];
                out.push((p, wu * wv * ww * (1.0 - u) * (1.0 - u) * (1.0 - v)));
            }
        }
    }
    out
}

/// 6-node triangle shape functions and their `(s, t)` derivatives (corners, then mid-edge
/// nodes of edges 1-2, 2-3, 3-1).
pub fn triangle6(s: f64, t: f64) -> ([f64; 6], [[f64; 2]; 6]) {
    let l = [1.0 - s - t, s, t];
    let dl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
    let mut n = [0.0; 6];
    let mut d = [[0.0; 2]; 6];
    for a in 0..3 {
        n[a] = l[a] * (2.0 * l[a] - 1.0);
        for j in 0..2 {
            d[a][j] = (4.0 * l[a] - 1.0) * dl[a][j];
        }
    }
    for (k, (a, b)) in [(0usize, 1usize), (1, 2), (2, 0)].into_iter().enumerate() {
        n[3 + k] = 4.0 * l[a] * l[b];
        for j in 0..2 {
            d[3 + k][j] = 4.0 * (l[b] * dl[a][j] + l[a] * dl[b][j]);
        }
    }
    (n, d)
}

/// The 6-point triangle rule (Strang–Fix / Dunavant, degree 4, weights sum to the reference
/// area 1/2): integrates `x . (x_s x x_t)` of a quadratic face exactly.
pub fn face_rule() -> [([f64; 2], f64); 6] {
    let (a1, w1) = (0.445_948_490_915_965, 0.223_381_589_678_011 / 2.0);
    let (a2, w2) = (0.091_576_213_509_771, 0.109_951_743_655_322 / 2.0);
    let (b1, b2) = (1.0 - 2.0 * a1, 1.0 - 2.0 * a2);
    [
        ([a1, a1], w1),
        ([b1, a1], w1),
        ([a1, b1], w1),
        ([a2, a2], w2),
        ([b2, a2], w2),
        ([a2, b2], w2),
    ]
}
