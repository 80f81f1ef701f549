use crate::{MeshError, TriMesh};

/// How each rectangular cell of [`rectangle_structured`] is split into triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiagonalPattern {
    /// Every cell split along its "/" diagonal (lower-left to upper-right).
    Right,
    /// Every cell split along its "\" diagonal (lower-right to upper-left).
    Left,
    /// Checkerboard: "/" where `(i + j)` is even, "\" where odd.
    Alternating,
    /// Crossed: both diagonals; a centre node is added per cell (4 triangles per cell).
    Union,
}

fn check_len(name: &'static str, v: f64) -> Result<(), MeshError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(MeshError::InvalidParameter {
            name,
            value: format!("{v}"),
            reason: "must be finite and > 0".into(),
        });
    }
    Ok(())
}

fn check_coord(name: &'static str, v: f64) -> Result<(), MeshError> {
    if !v.is_finite() {
        return Err(MeshError::InvalidParameter {
            name,
            value: format!("{v}"),
            reason: "must be finite".into(),
        });
    }
    Ok(())
}

/// Structured triangulation of the rectangle `[x0, x0+lx] x [y0, y0+ly]` (z = 0,
/// normal +z, counter-clockwise triangles) with `nx` x `ny` cells.
///
/// Grid node `(i, j)` (0 <= i <= nx, 0 <= j <= ny) has index `j * (nx + 1) + i` and
/// coordinates `(x0 + lx*i/nx, y0 + ly*j/ny, 0)` (last row/column exactly at `x0+lx`,
/// `y0+ly`). For [`DiagonalPattern::Union`] the centre node of cell `(i, j)` follows
/// with index `(nx+1)(ny+1) + j*nx + i`. Triangles are listed cell by cell
/// (row-major), 2 per cell (4 for `Union`).
///
/// # Errors
/// [`MeshError::InvalidParameter`] if `lx`, `ly` are not finite and positive, `x0`, `y0`
/// not finite, `nx`/`ny` is 0, or the node count overflows.
pub fn rectangle_structured(
    x0: f64,
    y0: f64,
    lx: f64,
    ly: f64,
    nx: usize,
    ny: usize,
    pattern: DiagonalPattern,
) -> Result<TriMesh, MeshError> {
    check_coord("x0", x0)?;
    check_coord("y0", y0)?;
    check_len("lx", lx)?;
    check_len("ly", ly)?;
    for (name, n) in [("nx", nx), ("ny", ny)] {
        if n == 0 || n > 1 << 24 {
            return Err(MeshError::InvalidParameter {
                name,
                value: n.to_string(),
                reason: "must be in 1..=16777216".into(),
            });
        }
    }
    let cells = nx
        .checked_mul(ny)
        .filter(|&c| c <= 1 << 28)
        .ok_or_else(|| MeshError::InvalidParameter {
            name: "nx*ny",
            value: format!("{nx}*{ny}"),
            reason: "too many cells (limit 2^28)".into(),
        })?;
    let xc = |i: usize| {
        if i == nx {
            x0 + lx
        } else {
            x0 + lx * (i as f64 / nx as f64)
        }
    };
    let yc = |j: usize| {
        if j == ny {
            y0 + ly
        } else {
            y0 + ly * (j as f64 / ny as f64)
        }
    };
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            nodes.push([xc(i), yc(j), 0.0]);
        }
    }
    let ngrid = nodes.len();
    if pattern == DiagonalPattern::Union {
        for j in 0..ny {
            for i in 0..nx {
                nodes.push([0.5 * (xc(i) + xc(i + 1)), 0.5 * (yc(j) + yc(j + 1)), 0.0]);
            }
        }
    }
    let per = if pattern == DiagonalPattern::Union {
        4
    } else {
        2
    };
    let mut triangles = Vec::with_capacity(per * cells);
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let slash = match pattern {
                DiagonalPattern::Right => true,
                DiagonalPattern::Left => false,
                DiagonalPattern::Alternating => (i + j) % 2 == 0,
                DiagonalPattern::Union => {
                    let m = ngrid + j * nx + i;
                    triangles.extend_from_slice(&[[a, b, m], [b, c, m], [c, d, m], [d, a, m]]);
                    continue;
                }
            };
            if slash {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    Ok(TriMesh { nodes, triangles })
}
