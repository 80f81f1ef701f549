//! External loads. Each load is either scaled by the load factor `lambda` or constant ("dead").

/// An external load on a shell model.
#[derive(Clone, Debug)]
pub enum Load {
    /// Force (N) at a node in a fixed direction.
    NodalForce {
        node: usize,
        force: [f64; 3],
        scaled: bool,
    },
    /// Uniform dead traction per unit reference area (N/mm^2) on the listed elements (all when
    /// `None`), lumped a third to each vertex — e.g. a self-weight given per unit area.
    AreaLoad {
        traction: [f64; 3],
        elements: Option<Vec<usize>>,
        scaled: bool,
    },
    /// Gravity: acceleration (mm/s^2) acting on density * thickness * area, lumped to vertices.
    Gravity {
        acceleration: [f64; 3],
        scaled: bool,
    },
    /// Follower moment (N mm) about a fixed axis, applied through the rotation of the end of
    /// node rows: `Pi = -M sum_r w_r theta_r` with `theta_r` the continuous angle of the row's end
    /// tangent in the plane `(axes.0, axes.1)`, measured from `axes.0` towards `axes.1`,
    /// extrapolated to the end node from the last two chords (`1.5 theta_1 - 0.5 theta_2`, exact
    /// for constant curvature). Rows run from the supported end to the loaded end; the angle is
    /// unwrapped along the whole row so it may exceed pi.
    RowMoment {
        rows: Vec<Vec<usize>>,
        weights: Vec<f64>,
        moment: f64,
        axes: (usize, usize),
        scaled: bool,
    },
}

impl Load {
    pub fn is_scaled(&self) -> bool {
        match self {
            Load::NodalForce { scaled, .. }
            | Load::AreaLoad { scaled, .. }
            | Load::Gravity { scaled, .. }
            | Load::RowMoment { scaled, .. } => *scaled,
        }
    }
}

/// Angle of the 2D vector `(d0, d1)` and its first and second derivatives.
pub fn planar_angle(d: [f64; 2]) -> (f64, [f64; 2], [[f64; 2]; 2]) {
    let r2 = d[0] * d[0] + d[1] * d[1];
    let theta = d[1].atan2(d[0]);
    let g = [-d[1] / r2, d[0] / r2];
    let r4 = r2 * r2;
    let h01 = (d[1] * d[1] - d[0] * d[0]) / r4;
    let h = [
        [2.0 * d[0] * d[1] / r4, h01],
        [h01, -2.0 * d[0] * d[1] / r4],
    ];
    (theta, g, h)
}

/// Continuous angle of the last chord of a row in the plane `axes`, unwrapped chord by chord.
pub fn unwrapped_end_angles(
    positions: &[[f64; 3]],
    row: &[usize],
    axes: (usize, usize),
) -> (f64, f64) {
    let chord = |k: usize| {
        let (p, q) = (positions[row[k]], positions[row[k + 1]]);
        [q[axes.0] - p[axes.0], q[axes.1] - p[axes.1]]
    };
    let mut theta = planar_angle(chord(0)).0;
    let mut previous = theta;
    for k in 1..row.len() - 1 {
        let (a, b) = (chord(k - 1), chord(k));
        let relative = (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1]);
        previous = theta;
        theta += relative;
    }
    (theta, previous)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_angle_derivatives_match_finite_differences() {
        let d = [0.3, -1.2];
        let (_, g, h) = planar_angle(d);
        let eps = 1e-6;
        for i in 0..2 {
            let mut p = d;
            let mut m = d;
            p[i] += eps;
            m[i] -= eps;
            let (tp, gp, _) = planar_angle(p);
            let (tm, gm, _) = planar_angle(m);
            assert!(((tp - tm) / (2.0 * eps) - g[i]).abs() < 1e-8);
            for j in 0..2 {
                assert!(((gp[j] - gm[j]) / (2.0 * eps) - h[j][i]).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn unwrapped_angle_passes_pi() {
        // points on a circle going more than half way round
        let n = 40;
        let pts: Vec<[f64; 3]> = (0..=n)
            .map(|k| {
                let a = 1.6 * std::f64::consts::PI * k as f64 / n as f64;
                [a.sin(), 0.0, 1.0 - a.cos()]
            })
            .collect();
        let row: Vec<usize> = (0..=n).collect();
        let (theta, _) = unwrapped_end_angles(&pts, &row, (0, 2));
        let expected = 1.6 * std::f64::consts::PI * (n as f64 - 0.5) / n as f64;
        assert!((theta - expected).abs() < 1e-12, "{theta} vs {expected}");
    }
}
