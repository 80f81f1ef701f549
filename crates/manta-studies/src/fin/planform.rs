//! The fin's outline in its plane: `x` chordwise (downstream), `y` spanwise (out from the
//! body), the root edge on `y = 0` against the body.
//!
//! The paper does not print its outline. The default is a half manta disc: manta discs are
//! about 2.2–2.3 times as broad as long, so a half fin spans about 1.1 root chords; its leading
//! edge is swept back to a rounded tip and its trailing edge runs back to the body. With root
//! chord `c` and span `s` the default polygon is (counter-clockwise, from the root's leading
//! edge): `(0, 0)`, `(c, 0)`, `(0.90c, 0.35s)`, `(0.80c, 0.70s)`, `(0.72c, 0.95s)`,
//! `(0.62c, s)` (the tip), `(0.30c, 0.97s)`, `(0.18c, 0.80s)`, `(0.06c, 0.45s)`.

use manta_mesh::polygon::point_in_polygon;

/// The default half-manta outline for root chord `c` and span `s` (mm).
pub fn default_outline(c: f64, s: f64) -> Vec<[f64; 2]> {
    vec![
        [0.0, 0.0],
        [c, 0.0],
        [0.90 * c, 0.35 * s],
        [0.80 * c, 0.70 * s],
        [0.72 * c, 0.95 * s],
        [0.62 * c, s],
        [0.30 * c, 0.97 * s],
        [0.18 * c, 0.80 * s],
        [0.06 * c, 0.45 * s],
    ]
}

/// Chordwise extent `(leading edge, trailing edge)` of the outline at span `y`: the smallest
/// and largest `x` where the line `y = const` meets it (`None` outside the span).
pub fn chord_at(y: f64, poly: &[[f64; 2]]) -> Option<(f64, f64)> {
    let mut range: Option<(f64, f64)> = None;
    for (i, &a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        let (lo, hi) = (a[1].min(b[1]), a[1].max(b[1]));
        if y < lo || y > hi {
            continue;
        }
        let xs: Vec<f64> = if hi == lo {
            vec![a[0], b[0]]
        } else {
            vec![a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1])]
        };
        for x in xs {
            range = Some(range.map_or((x, x), |(l, t)| (l.min(x), t.max(x))));
        }
    }
    range
}

/// Whether the axis-aligned square `[x0, x0 + a] x [y0, y0 + a]` lies inside the polygon: its
/// corners and edge midpoints inside, and no outline vertex inside it.
pub fn square_inside(x0: f64, y0: f64, a: f64, poly: &[[f64; 2]]) -> bool {
    let samples = [0.0, 0.5, 1.0];
    let edges_in = samples.iter().all(|&s| {
        samples
            .iter()
            .all(|&t| point_in_polygon([x0 + s * a, y0 + t * a], poly))
    });
    let vertex_in = poly
        .iter()
        .any(|v| v[0] > x0 && v[0] < x0 + a && v[1] > y0 && v[1] < y0 + a);
    edges_in && !vertex_in
}

/// The leading edge's furthest downstream point over the span band `[y0, y1]` (its vertices
/// in the band and the band's ends), so that a cell placed behind it clears the edge.
pub fn leading_edge_over(y0: f64, y1: f64, poly: &[[f64; 2]]) -> Option<f64> {
    let mut ys = vec![y0, y1];
    ys.extend(poly.iter().map(|v| v[1]).filter(|&y| y > y0 && y < y1));
    ys.iter()
        .filter_map(|&y| chord_at(y, poly).map(|c| c.0))
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use manta_mesh::polygon::signed_area;

    #[test]
    fn the_default_outline_is_counter_clockwise_with_the_tip_at_the_span() {
        let p = default_outline(140.0, 150.0);
        assert!(signed_area(&p) > 0.0);
        let tip = p.iter().map(|v| v[1]).fold(f64::MIN, f64::max);
        assert_eq!(tip, 150.0);
        let (le, te) = chord_at(0.0, &p).unwrap();
        assert_eq!((le, te), (0.0, 140.0));
        let (le, te) = chord_at(75.0, &p).unwrap();
        assert!(le > 0.0 && te < 140.0 && le < te, "{le} {te}");
        assert!(chord_at(151.0, &p).is_none());
    }

    #[test]
    fn squares_inside_and_across_the_edge() {
        let p = default_outline(140.0, 150.0);
        assert!(square_inside(10.0, 2.0, 24.0, &p));
        assert!(
            !square_inside(120.0, 2.0, 24.0, &p),
            "past the trailing edge"
        );
        assert!(!square_inside(60.0, 140.0, 24.0, &p), "past the tip");
    }
}
