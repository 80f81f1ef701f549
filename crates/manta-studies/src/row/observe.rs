//! What is measured on a row: the free-end midpoint and the curvature of its long edges.

use manta_geometry::DesignMesh;

/// Nodes a row's (or a strip of rows') observables are measured on.
#[derive(Clone, Debug)]
pub struct RowFrame {
    nodes: Vec<[f64; 3]>,
    /// Outline node at the middle of the free end.
    tip: usize,
    /// Outline nodes of the two long edges.
    edges: Vec<usize>,
    /// `y` of the strip's midline.
    mid_y: f64,
}

impl RowFrame {
    /// The frame of a row of `cells` cells of size `cell` (outline `[-cell/2, (cells - 1/2)
    /// cell] x [-cell/2, cell/2]`).
    pub fn new(mesh: &DesignMesh, cells: usize, cell: f64) -> Self {
        Self::strip(mesh, cells, 1, cell)
    }

    /// The frame of `rows` such rows side by side along `y` (outline `[-cell/2, (cells - 1/2)
    /// cell] x [-cell/2, (rows - 1/2) cell]`).
    pub fn strip(mesh: &DesignMesh, cells: usize, rows: usize, cell: f64) -> Self {
        let nodes = mesh.mesh.nodes.clone();
        let half = 0.5 * cell;
        let x_end = (cells as f64 - 0.5) * cell;
        let mid_y = 0.5 * (rows as f64 - 1.0) * cell;
        let tip = *mesh
            .outline_nodes
            .iter()
            .min_by(|&&a, &&b| {
                let d = |k: usize| (nodes[k][0] - x_end).hypot(nodes[k][1] - mid_y);
                d(a).total_cmp(&d(b))
            })
            .expect("an outline");
        let tol = 1e-9 * cell.max(1.0);
        let edges = mesh
            .outline_nodes
            .iter()
            .copied()
            .filter(|&k| ((nodes[k][1] - mid_y).abs() - (mid_y + half)).abs() <= tol)
            .collect();
        RowFrame {
            nodes,
            tip,
            edges,
            mid_y,
        }
    }

    /// Vertical displacement of the free-end midpoint (mm).
    pub fn tip_displacement(&self, u: &[f64]) -> f64 {
        u[3 * self.tip + 2]
    }

    /// Deformed `(x, z)` of the free-end midpoint (mm).
    pub fn tip_position(&self, u: &[f64]) -> (f64, f64) {
        let (p, k) = (self.nodes[self.tip], self.tip);
        (p[0] + u[3 * k], p[2] + u[3 * k + 2])
    }

    /// Deformed `(x, z)` of the long edge `y = -UC/2`, by reference `x` (a side view).
    pub fn edge_profile(&self, u: &[f64]) -> Vec<(f64, f64)> {
        let mut edge: Vec<usize> = self
            .edges
            .iter()
            .copied()
            .filter(|&k| self.nodes[k][1] < self.mid_y)
            .collect();
        edge.sort_by(|&a, &b| self.nodes[a][0].total_cmp(&self.nodes[b][0]));
        edge.iter()
            .map(|&k| (self.nodes[k][0] + u[3 * k], self.nodes[k][2] + u[3 * k + 2]))
            .collect()
    }

    /// Signed curvature (1/mm) of the least-squares circle through the deformed long edges in
    /// the `x–z` plane (positive: centre above, the row curves towards `+z`).
    pub fn curvature(&self, u: &[f64]) -> f64 {
        let pts: Vec<(f64, f64)> = self
            .edges
            .iter()
            .map(|&k| (self.nodes[k][0] + u[3 * k], self.nodes[k][2] + u[3 * k + 2]))
            .collect();
        circle_curvature(&pts)
    }
}

/// Signed curvature of the algebraic least-squares circle (Kåsa) through `points` `(x, z)`:
/// minimises `Σ (x² + z² + D x + E z + F)²`; centre `(-D/2, -E/2)`, radius
/// `sqrt(D²/4 + E²/4 − F)`; positive when the centre lies above the points' mean height. A
/// straight line (singular fit or radius beyond 1e9 times the spread) has curvature 0.
pub fn circle_curvature(points: &[(f64, f64)]) -> f64 {
    if points.len() < 3 {
        return 0.0;
    }
    let n = points.len() as f64;
    let (mx, mz) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    // centred coordinates keep the normal equations well conditioned
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    let mut spread = 0.0_f64;
    for &(x, z) in points {
        let (x, z) = (x - mx, z - mz);
        spread = spread.max(x.abs()).max(z.abs());
        let row = [x, z, 1.0];
        let rhs = -(x * x + z * z);
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * rhs;
        }
    }
    let Some([d, e, f]) = solve3(a, b) else {
        return 0.0;
    };
    let r2 = 0.25 * (d * d + e * e) - f;
    if r2.is_nan() || r2 <= 0.0 || r2.sqrt() > 1e9 * spread.max(1e-300) {
        return 0.0;
    }
    let centre_z = -0.5 * e;
    centre_z.signum() / r2.sqrt()
}

/// Solves the 3x3 system by Cramer's rule (`None` when singular).
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a.iter().flatten().fold(0.0_f64, |s, v| s.max(v.abs()));
    if d.is_nan() || d.abs() <= 1e-14 * scale.powi(3) {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        *o = det(m) / d;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::circle_curvature;

    #[test]
    fn the_curvature_of_points_on_a_circle_is_its_inverse_radius_with_the_sign_of_its_centre() {
        for (radius, above) in [(50.0, true), (50.0, false), (7.5, true)] {
            let c = if above { radius } else { -radius };
            // an arc of 60 degrees through the origin, centre at (0, c)
            let pts: Vec<(f64, f64)> = (0..25)
                .map(|k| {
                    let t = -0.5 + k as f64 / 24.0;
                    let (s, co) = (t.sin(), t.cos());
                    (radius * s, c - c * co)
                })
                .collect();
            let k = circle_curvature(&pts);
            let expected = if above { 1.0 } else { -1.0 } / radius;
            assert!(
                (k - expected).abs() < 1e-10 * expected.abs(),
                "{k} {expected}"
            );
        }
        let line: Vec<(f64, f64)> = (0..10).map(|k| (k as f64, 0.3 * k as f64)).collect();
        assert_eq!(circle_curvature(&line), 0.0);
    }
}
