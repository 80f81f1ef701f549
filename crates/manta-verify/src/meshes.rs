//! Meshes of the verification problems: unstructured planar meshes of a parameter rectangle
//! or disk mapped onto the shell surface.

use std::f64::consts::PI;

use manta_geometry::Cap;
use manta_mesh::{
    circle_polygon, mesh_planar, rectangle_polygon, MeshError, PlanarDomain, TriMesh,
};

use crate::axisymmetric::Domain;

/// Unstructured mesh of the rectangle `[0, lx] x [0, ly]` with element size `size(x, y)`.
pub fn rectangle(
    lx: f64,
    ly: f64,
    size: impl Fn([f64; 2]) -> f64 + Sync,
) -> Result<TriMesh, MeshError> {
    let domain = PlanarDomain {
        outer: rectangle_polygon(0.0, 0.0, lx, ly),
        holes: vec![],
        constraints: vec![],
    };
    mesh_planar(&domain, &size, 2_000_000)
}

/// Snaps coordinates within `tol` of zero to exactly zero (nodes on symmetry planes).
pub fn snap_zero(mut mesh: TriMesh, tol: f64) -> TriMesh {
    for p in &mut mesh.nodes {
        for c in p.iter_mut() {
            if c.abs() < tol {
                *c = 0.0;
            }
        }
    }
    mesh
}

/// Rolls a planar mesh onto the cylinder of radius `r` about the y axis: `x` is the arc length
/// from the crown, `(x, y) -> (r sin(x/r), y, r cos(x/r))`; nodes on `x = 0` stay exactly on the
/// plane `x = 0`.
pub fn roll_onto_cylinder(flat: &TriMesh, r: f64) -> TriMesh {
    snap_zero(
        flat.map(|p| {
            let phi = p[0] / r;
            [r * phi.sin(), p[1], r * phi.cos()]
        }),
        1e-9,
    )
}

/// A spherical cap on a flat annulus, the shell of [`crate::axisymmetric::AxisymmetricShell`]
/// (a dome on its sheet, curved fold at the base circle), meshed unstructured.
///
/// **Geometry.** The cap of base radius `R` and rise `h` ([`Cap`]; `h = 0`: the flat disk)
/// over `r <= R`, joined along the base circle `r = R`, `z = 0` to the flat annulus
/// `R <= r <= outer` in the plane `z = 0` (`outer = R`: the cap alone).
/// [`Domain::AnnulusOnly`]: the annulus alone (the disk `r < R` is a hole).
///
/// **Mesh.** A planar mesh of the disk `u <= outer` conforming to the circle `u = R` (and to
/// the patch circle, if any) is mapped to the surface: `u < R` by the conformal chart
/// [`Cap::chart`] (`u -> (r(u), z(u))`, isotropic stretch `lambda(u)` =
/// [`Cap::chart_stretch`]), `u >= R` by the identity. The planar element size is
/// `h_loc / lambda(u)` on the cap and `h_loc` on the annulus, so the triangles are isotropic
/// of physical size `h_loc` also on tall caps: `h_loc = size`, or `f size` where
/// `|u - R| < band` with `fold_refinement = Some((f, band))`. Circles are polygons of
/// `max(12, ceil(2 pi r / size))` segments (`r`: the circle's radius; for the patch circle its
/// chart radius `u_b` times `lambda(0)`).
///
/// **Nodes on circles.** Nodes of the base circle lie exactly on `r = R`, `z = 0`, and those
/// of the patch circle on `r = b` of the cap: the nodes of the circle's polygon, with the
/// points the mesher inserts on its sides, are moved onto the circle (else those would lie on
/// the chords, inside the fold); [`Domain::AnnulusOnly`]: the inner circle is the base
/// circle. The outer circle is not moved: its polygon's vertices lie on `r = outer` up to
/// rounding, but a point the mesher inserts on a side stays on the chord (seen once: patch
/// radius 2, rise 6.5, size 0.56, one boundary node at `r = 11.99675` of 12), so a support
/// selected by `|r - outer| < tol` misses it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapAnnulus {
    /// Base radius `R` of the cap, the radius of the fold (mm).
    pub base_radius: f64,
    /// Rise `h` of the cap (mm); 0: the flat disk.
    pub rise: f64,
    /// Outer radius of the annulus (mm), `>= base_radius`.
    pub outer_radius: f64,
    /// Cap and annulus, or the annulus alone.
    pub domain: Domain,
    /// Physical element size (mm).
    pub size: f64,
    /// `(f, band)`: element size `f * size` within `band` mm of the base circle.
    pub fold_refinement: Option<(f64, f64)>,
    /// Horizontal radius `b` of a circle on the cap the mesh also conforms to (mm), e.g.
    /// the edge of an indentation patch.
    pub patch_radius: Option<f64>,
}

impl CapAnnulus {
    /// The cap and annulus of radii `base_radius` and `outer_radius`, element size `size`,
    /// no fold refinement, no patch circle.
    pub fn new(base_radius: f64, rise: f64, outer_radius: f64, size: f64) -> Self {
        CapAnnulus {
            base_radius,
            rise,
            outer_radius,
            domain: Domain::CapAndAnnulus,
            size,
            fold_refinement: None,
            patch_radius: None,
        }
    }

    /// The mesh and the smooth-region id of every triangle, 0 on the cap and 1 on the annulus
    /// (by the centroid of the planar triangle): as `ShellSpec::regions` the fold at the base
    /// circle is a crease, not smoothed across.
    ///
    /// # Errors
    /// [`MeshError::InvalidParameter`] naming the field out of its range, or the mesher's
    /// error.
    pub fn mesh(&self) -> Result<(TriMesh, Vec<usize>), MeshError> {
        self.validate()?;
        let (a, outer, h) = (self.base_radius, self.outer_radius, self.size);
        let cap = Cap::new(a, self.rise);
        let seg = |r: f64| ((2.0 * PI * r / h).ceil() as usize).max(12);
        // chart parameter of the patch circle (the chart of the flat disk is the identity)
        let patch_u = match self.patch_radius {
            Some(b) if self.rise == 0.0 => Some(b),
            Some(b) => Some(cap.chart_parameter_of_radius(b).ok_or_else(|| {
                MeshError::InvalidParameter {
                    name: "patch_radius",
                    value: b.to_string(),
                    reason: "must lie on the upper part of the cap".into(),
                }
            })?),
            None => None,
        };
        let patch_segments = |ub: f64| seg(ub * cap.chart_stretch(0.0));
        let base_circle = || circle_polygon([0.0, 0.0], a, seg(a));
        let annulus_only = self.domain == Domain::AnnulusOnly;
        let domain = PlanarDomain {
            outer: circle_polygon([0.0, 0.0], outer, seg(outer)),
            holes: if annulus_only {
                vec![base_circle()]
            } else {
                vec![]
            },
            constraints: (outer > a && !annulus_only)
                .then(base_circle)
                .into_iter()
                .chain(patch_u.map(|ub| circle_polygon([0.0, 0.0], ub, patch_segments(ub))))
                .collect(),
        };
        let (fold_factor, band) = self.fold_refinement.unwrap_or((1.0, 0.0));
        let size = |p: [f64; 2]| {
            let u = p[0].hypot(p[1]);
            let local = if (u - a).abs() < band {
                fold_factor * h
            } else {
                h
            };
            if u < a {
                local / cap.chart_stretch(u)
            } else {
                local
            }
        };
        let flat = mesh_planar(&domain, &size, 4_000_000)?;
        let flat = onto_circle(flat, a, seg(a));
        let flat = match patch_u {
            Some(ub) => onto_circle(flat, ub, patch_segments(ub)),
            None => flat,
        };
        let region = regions_outside_circle(&flat, a);
        let mesh = flat.map(|p| {
            let u = p[0].hypot(p[1]);
            if u >= a * (1.0 - 1e-12) || self.rise == 0.0 {
                return [p[0], p[1], 0.0];
            }
            let (r, z) = cap.chart(u);
            if u > 0.0 {
                [p[0] * r / u, p[1] * r / u, z]
            } else {
                [0.0, 0.0, z]
            }
        });
        Ok((mesh, region))
    }

    fn validate(&self) -> Result<(), MeshError> {
        let (a, outer) = (self.base_radius, self.outer_radius);
        let annulus_only = self.domain == Domain::AnnulusOnly;
        let check = |name: &'static str, value: f64, ok: bool, reason: &str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(MeshError::InvalidParameter {
                    name,
                    value: value.to_string(),
                    reason: reason.into(),
                })
            }
        };
        check("base_radius", a, a > 0.0, "must be in (0, inf) mm")?;
        check(
            "rise",
            self.rise,
            self.rise >= 0.0,
            "must be in [0, inf) mm",
        )?;
        if annulus_only {
            check(
                "outer_radius",
                outer,
                outer > a,
                "must be in (base_radius, inf) mm for the annulus alone",
            )?;
        } else {
            check(
                "outer_radius",
                outer,
                outer >= a,
                "must be in [base_radius, inf) mm",
            )?;
        }
        check("size", self.size, self.size > 0.0, "must be in (0, inf) mm")?;
        if let Some((f, band)) = self.fold_refinement {
            check("fold size factor", f, f > 0.0, "must be in (0, inf)")?;
            check("fold band", band, band >= 0.0, "must be in [0, inf) mm")?;
        }
        if let Some(b) = self.patch_radius {
            check(
                "patch_radius",
                b,
                b > 0.0 && b < a && !annulus_only,
                "must be in (0, base_radius) mm, on the cap (not with the annulus alone)",
            )?;
        }
        Ok(())
    }
}

/// Smooth-region id of every triangle for a crease along the circle `r = radius` about the
/// `z` axis (as `ShellSpec::regions`): 1 where the centroid of the triangle's `(x, y)` lies
/// outside the circle, 0 inside.
pub fn regions_outside_circle(mesh: &TriMesh, radius: f64) -> Vec<usize> {
    mesh.triangles
        .iter()
        .map(|tri| {
            let c = tri.iter().fold([0.0, 0.0], |s, &n| {
                [s[0] + mesh.nodes[n][0] / 3.0, s[1] + mesh.nodes[n][1] / 3.0]
            });
            usize::from(c[0].hypot(c[1]) > radius)
        })
        .collect()
}

/// Moves the nodes within the sagitta of the `segments`-gon of radius `r` (centred at the
/// origin; the mesher's split points of its sides) onto the circle, `z = 0`.
fn onto_circle(flat: TriMesh, r: f64, segments: usize) -> TriMesh {
    let sagitta = r * (1.0 - (PI / segments as f64).cos());
    flat.map(|p| {
        let u = p[0].hypot(p[1]);
        if (u - r).abs() <= 1.01 * sagitta {
            [p[0] * r / u, p[1] * r / u, 0.0]
        } else {
            p
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(shell: CapAnnulus) -> &'static str {
        match shell.mesh() {
            Err(MeshError::InvalidParameter { name, .. }) => name,
            other => panic!(
                "expected InvalidParameter, got {:?}",
                other.map(|m| m.1.len())
            ),
        }
    }

    /// Mean edge length of the triangles of `region` (physical, mm).
    fn mean_edge(mesh: &TriMesh, region: &[usize], which: usize) -> f64 {
        let (mut sum, mut n) = (0.0, 0);
        for (tri, _) in mesh
            .triangles
            .iter()
            .zip(region)
            .filter(|(_, &r)| r == which)
        {
            for k in 0..3 {
                let (a, b) = (mesh.nodes[tri[k]], mesh.nodes[tri[(k + 1) % 3]]);
                sum +=
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                n += 1;
            }
        }
        sum / n as f64
    }

    #[test]
    fn cap_and_annulus_conform_to_the_fold() {
        let (a, rise, outer, h) = (8.0, 6.5, 12.0, 0.8);
        let (mesh, region) = CapAnnulus::new(a, rise, outer, h).mesh().unwrap();
        let rho = Cap::new(a, rise).sphere_radius();
        // fold nodes: those of both a cap and an annulus triangle
        let (mut on_cap, mut on_sheet) =
            (vec![false; mesh.nodes.len()], vec![false; mesh.nodes.len()]);
        for (tri, &r) in mesh.triangles.iter().zip(&region) {
            for &n in tri {
                if r == 0 {
                    on_cap[n] = true;
                } else {
                    on_sheet[n] = true;
                }
            }
        }
        let fold: Vec<usize> = (0..mesh.nodes.len())
            .filter(|&n| on_cap[n] && on_sheet[n])
            .collect();
        // at least the 63 vertices of the base polygon (measured: exactly those)
        assert!(fold.len() >= 63, "{} fold nodes", fold.len());
        for &n in &fold {
            let p = mesh.nodes[n];
            assert!(
                (p[0].hypot(p[1]) - a).abs() < 1e-12 * a && p[2] == 0.0,
                "{p:?}"
            );
        }
        for (n, p) in mesh.nodes.iter().enumerate() {
            let r = p[0].hypot(p[1]);
            if on_cap[n] {
                // on the sphere of radius rho centred at z = rise - rho
                let d = (r * r + (p[2] - (rise - rho)).powi(2)).sqrt();
                assert!((d - rho).abs() < 1e-12 * rho, "{p:?}");
            } else {
                assert!(p[2] == 0.0 && r > a && r <= outer * (1.0 + 1e-12), "{p:?}");
            }
        }
        // isotropic physical size on the tall cap as on the sheet (measured 0.784 / 0.800 mm)
        let (cap_edge, sheet_edge) = (mean_edge(&mesh, &region, 0), mean_edge(&mesh, &region, 1));
        assert!(
            (cap_edge / sheet_edge - 1.0).abs() < 0.05,
            "{cap_edge} {sheet_edge}"
        );
    }

    #[test]
    fn patch_circle_and_fold_refinement() {
        let (a, rise, b, h) = (8.0, 6.5, 2.0, 0.8);
        let plain = CapAnnulus::new(a, rise, 12.0, h);
        let (mesh, region) = CapAnnulus {
            patch_radius: Some(b),
            fold_refinement: Some((0.5, 1.5)),
            ..plain
        }
        .mesh()
        .unwrap();
        // no triangle straddles the patch circle r = b, and nodes lie on it
        let radius = |n: usize| mesh.nodes[n][0].hypot(mesh.nodes[n][1]);
        for tri in &mesh.triangles {
            let inside = tri.iter().all(|&n| radius(n) <= b * (1.0 + 1e-12));
            let outside = tri.iter().all(|&n| radius(n) >= b * (1.0 - 1e-12));
            assert!(inside || outside, "{tri:?}");
        }
        let on_patch = (0..mesh.nodes.len())
            .filter(|&n| (radius(n) - b).abs() < 1e-12 * b)
            .count();
        assert!(on_patch >= 12, "{on_patch}"); // measured 16
                                               // the size halved on the annulus within 1 mm of the fold (measured edge ratio 0.49)
        let (plain_mesh, plain_region) = plain.mesh().unwrap();
        let near_fold = |m: &TriMesh, region: &[usize]| {
            let near: Vec<usize> = m
                .triangles
                .iter()
                .zip(region)
                .map(|(t, &r)| {
                    let c = t.iter().map(|&n| m.nodes[n][0].hypot(m.nodes[n][1]));
                    usize::from(r == 1 && c.sum::<f64>() / 3.0 < a + 1.0)
                })
                .collect();
            mean_edge(m, &near, 1)
        };
        let ratio = near_fold(&mesh, &region) / near_fold(&plain_mesh, &plain_region);
        assert!(ratio > 0.4 && ratio < 0.65, "{ratio}");
    }

    #[test]
    fn flat_disk_and_annulus_alone() {
        let (disk, region) = CapAnnulus::new(8.0, 0.0, 12.0, 0.8).mesh().unwrap();
        assert!(disk.nodes.iter().all(|p| p[2] == 0.0));
        assert!(region.contains(&0) && region.contains(&1));
        let annulus = CapAnnulus {
            domain: Domain::AnnulusOnly,
            ..CapAnnulus::new(8.0, 6.5, 12.0, 0.8)
        };
        let (mesh, region) = annulus.mesh().unwrap();
        assert!(region.iter().all(|&r| r == 1));
        assert!(mesh
            .nodes
            .iter()
            .all(|p| p[2] == 0.0 && p[0].hypot(p[1]) >= 8.0 * (1.0 - 1e-12)));
    }

    #[test]
    fn bad_input_names_the_field() {
        let good = CapAnnulus::new(8.0, 6.5, 12.0, 0.8);
        assert_eq!(field(CapAnnulus { size: 0.0, ..good }), "size");
        assert_eq!(field(CapAnnulus { rise: -1.0, ..good }), "rise");
        assert_eq!(
            field(CapAnnulus {
                base_radius: f64::NAN,
                ..good
            }),
            "base_radius"
        );
        assert_eq!(
            field(CapAnnulus {
                outer_radius: 7.0,
                ..good
            }),
            "outer_radius"
        );
        let annulus = CapAnnulus {
            domain: Domain::AnnulusOnly,
            outer_radius: 8.0,
            ..good
        };
        assert_eq!(field(annulus), "outer_radius");
        let patch = |b| CapAnnulus {
            patch_radius: Some(b),
            ..good
        };
        assert_eq!(field(patch(8.0)), "patch_radius");
        assert_eq!(field(patch(0.0)), "patch_radius");
        let fold = |f, band| CapAnnulus {
            fold_refinement: Some((f, band)),
            ..good
        };
        assert_eq!(field(fold(0.0, 1.0)), "fold size factor");
        assert_eq!(field(fold(0.5, -1.0)), "fold band");
    }
}
