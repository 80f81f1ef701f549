//! Pressure on the 6-node faces of 10-node tetrahedra, written as the volume a set of faces
//! encloses (DESIGN.md, "Pressure and cavities").
//!
//! A face is the quadratic map `x(s, t) = sum_a N_a(s, t) x_a` (6 nodes, ABAQUS order, whose
//! right-handed normal `x_s x x_t` points into the solid, i.e. out of the gas on the other side).
//! Its volume share is `V_f = 1/3 int x . (x_s x x_t) ds dt`, integrated by the degree-4 rule
//! (exact: the integrand is a polynomial of degree 4). For a closed set of faces the sum is
//! exactly the enclosed volume of the piecewise quadratic surface, and `p dV/dx_a =
//! p int N_a n dA` is exactly the follower pressure load, with the exactly symmetric stiffness
//! `p d2V/dx2`. Planar rigid walls through the origin (symmetry planes) add nothing, so a cavity
//! may be closed by them without faces.
//!
//! Open face sets: the same potential is used. Its gradient equals the follower load
//! `p int N_a n dA` plus a term on the nodes of the set's boundary curve (`1/3 p` times the
//! derivative of `int_rim x . (x x dx)`-like terms) that vanishes when the rim lies in
//! planes through the origin or its nodes are fixed; elsewhere the rim nodes receive an
//! origin-dependent error force. [`open_rim_nodes`] reports such rims so the caller can check.
//!
//! Per quadrature point, `V_q = X . (X_s x X_t)`:
//! `dV_q/dx_a = N_a X_s x X_t + N_a,s X_t x X + N_a,t X x X_s`,
//! `d2V_q/dx_a dx_b = [X_t]x (N_a,s N_b - N_a N_b,s) + [X_s]x (N_a N_b,t - N_a,t N_b)
//!  + [X]x (N_a,t N_b,s - N_a,s N_b,t)` with `[v]x w = v x w`.

use super::tet10::{face_rule, triangle6};
use manta_mesh::vec3::cross;

struct FacePoint {
    n: [f64; 6],
    d: [[f64; 2]; 6],
    w: f64,
    x: [f64; 3],
    xs: [f64; 3],
    xt: [f64; 3],
}

fn face_points(x: &[[f64; 3]]) -> impl Iterator<Item = FacePoint> + '_ {
    face_rule().into_iter().map(move |(p, w)| {
        let (n, d) = triangle6(p[0], p[1]);
        let mut xq = [0.0; 3];
        let mut xs = [0.0; 3];
        let mut xt = [0.0; 3];
        for a in 0..6 {
            for i in 0..3 {
                xq[i] += n[a] * x[a][i];
                xs[i] += d[a][0] * x[a][i];
                xt[i] += d[a][1] * x[a][i];
            }
        }
        FacePoint {
            n,
            d,
            w,
            x: xq,
            xs,
            xt,
        }
    })
}

/// Volume share `V_f` of one face (positions of its 6 nodes).
pub fn face_volume(x: &[[f64; 3]]) -> f64 {
    face_points(x)
        .map(|q| {
            let c = cross(q.xs, q.xt);
            q.w * (q.x[0] * c[0] + q.x[1] * c[1] + q.x[2] * c[2])
        })
        .sum::<f64>()
        / 3.0
}

/// Adds `scale * dV_f/dx` (18 entries, node-major) to `out`.
pub fn add_face_volume_gradient(x: &[[f64; 3]], scale: f64, out: &mut [f64]) {
    for q in face_points(x) {
        let c = cross(q.xs, q.xt);
        let tx = cross(q.xt, q.x);
        let xs = cross(q.x, q.xs);
        let s = scale * q.w / 3.0;
        for a in 0..6 {
            for i in 0..3 {
                out[3 * a + i] += s * (q.n[a] * c[i] + q.d[a][0] * tx[i] + q.d[a][1] * xs[i]);
            }
        }
    }
}

/// Adds `scale * d2V_f/dx2` (18 x 18 row-major) to `out`.
pub fn add_face_volume_hessian(x: &[[f64; 3]], scale: f64, out: &mut [f64]) {
    // [v]x as a matrix: rows r, cols c, ([v]x)_rc w_c = (v x w)_r
    let skew = |v: [f64; 3]| [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    for q in face_points(x) {
        let (kt, ks, kx) = (skew(q.xt), skew(q.xs), skew(q.x));
        let s = scale * q.w / 3.0;
        for a in 0..6 {
            for b in 0..6 {
                let ct = q.d[a][0] * q.n[b] - q.n[a] * q.d[b][0];
                let cs = q.n[a] * q.d[b][1] - q.d[a][1] * q.n[b];
                let cx = q.d[a][1] * q.d[b][0] - q.d[a][0] * q.d[b][1];
                for r in 0..3 {
                    for c in 0..3 {
                        out[(3 * a + r) * 18 + 3 * b + c] +=
                            s * (ct * kt[r][c] + cs * ks[r][c] + cx * kx[r][c]);
                    }
                }
            }
        }
    }
}

/// Nodes on the boundary curve of a set of 6-node faces (corner and mid-edge nodes of the face
/// edges used by exactly one face), sorted; empty for a closed set.
pub fn open_rim_nodes(faces: &[[usize; 6]]) -> Vec<usize> {
    use std::collections::HashMap;
    let mut count: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
    for f in faces {
        for k in 0..3 {
            let (a, b, m) = (f[k], f[(k + 1) % 3], f[3 + k]);
            let key = (a.min(b), a.max(b));
            count.entry(key).or_insert((0, m)).0 += 1;
        }
    }
    let mut nodes: Vec<usize> = count
        .into_iter()
        .filter(|(_, (c, _))| *c == 1)
        .flat_map(|((a, b), (_, m))| [a, b, m])
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}
