//! The fin design: outline, dome rows and zones, targeted points, material and mesh.

use manta_geometry::{ChamberSpec, DomeSpec, SheetDesign};
use manta_mesh::polygon::signed_area;
use manta_model::Material;
use serde::{Deserialize, Serialize};

use super::planform::{chord_at, default_outline, leading_edge_over, square_inside};
use crate::checks::positive;
use crate::sheet::SheetSetup;
use crate::StudyError;

/// Standard gravity (mm/s^2).
const GRAVITY: f64 = 9806.65;

/// A half manta fin (mm, MPa, tonne/mm^3). See the module docs of [`crate::fin`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FinDesign {
    /// Outline polygon `[x, y]` (mm), `x` chordwise, `y` spanwise, root edge on `y = 0`;
    /// empty: the default half-manta outline of `root_chord` and `span`.
    pub outline: Vec<[f64; 2]>,
    /// Root chord of the default outline (mm).
    pub root_chord: f64,
    /// Span of the default outline (mm).
    pub span: f64,
    /// Unit-cell size UC (mm): the dome grid's pitch.
    pub cell: f64,
    /// Rows of domes, counted from the leading edge; each row one inlet.
    pub rows: usize,
    /// The first `bistable_rows` rows are bistable (heights `h1`, `h2`), the others metastable.
    pub bistable_rows: usize,
    /// Dome height of bistable zone 1 (the root side), mm.
    pub h1: f64,
    /// `h2 = h1 + h2_offset` (mm): the paper's text gives +1; its caption says `h1 > h2`, which
    /// a negative offset expresses.
    pub h2_offset: f64,
    /// Spanwise fraction of the fin's span where zone 1 ends (cells with their centre nearer
    /// the root are zone 1).
    pub zone_split: f64,
    /// Dome height of the metastable rows (mm).
    pub metastable_height: f64,
    /// Gap between the dome grid and the root edge and leading edge (mm).
    pub margin: f64,
    pub thickness: f64,
    pub radius: f64,
    /// `Rc = R + chamber_radius_offset`, `hc = h + chamber_height_offset` (mm).
    pub chamber_radius_offset: f64,
    pub chamber_height_offset: f64,
    pub youngs: f64,
    pub poisson: f64,
    pub density: f64,
    /// Element size on the domes and at the rims (mm). Default 1.6: at 2.4 a two-dome fin
    /// vented to another state (its outboard dome snapped back) than at 1.6 and 1.2.
    pub mesh_size: f64,
    /// Element size on the sheet far from the domes, as a multiple of `mesh_size`.
    pub sheet_size_factor: f64,
    /// Gravity along -z (the fin horizontal).
    pub gravity: bool,
    /// Width of the robot's body between the two fins (mm): `RS = 2 span + body_width`.
    pub body_width: f64,
    /// Spanwise fractions of the targeted points P1 and P2, each on the leading edge.
    pub p1_span_fraction: f64,
    pub p2_span_fraction: f64,
}

impl Default for FinDesign {
    fn default() -> Self {
        FinDesign {
            outline: Vec::new(),
            root_chord: 140.0,
            span: 150.0,
            cell: 24.0,
            rows: 5,
            bistable_rows: 3,
            h1: 5.5,
            h2_offset: 1.0,
            zone_split: 0.5,
            metastable_height: 3.2,
            margin: 2.0,
            thickness: 0.75,
            radius: 8.0,
            chamber_radius_offset: 1.5,
            chamber_height_offset: 1.0,
            youngs: 26.0,
            poisson: 0.45,
            density: 1.2e-9,
            mesh_size: 1.6,
            sheet_size_factor: 1.0,
            gravity: false,
            body_width: 80.0,
            p1_span_fraction: 0.5,
            p2_span_fraction: 1.0,
        }
    }
}

/// One dome of the fin's grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FinDome {
    /// Row from the leading edge (0-based; row `k` is on inlet `k`).
    pub row: usize,
    /// Cell from the root along the row (0-based).
    pub column: usize,
    pub centre: [f64; 2],
    #[serde(rename = "height_mm")]
    pub height: f64,
    /// 1 or 2 for the bistable zones, 0 for the metastable rows.
    pub zone: usize,
}

fn fraction(field: &str, v: f64) -> Result<(), StudyError> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(StudyError::invalid(field, v, "0 <= fraction <= 1"))
    }
}

impl FinDesign {
    /// The outline used (the given one or the default).
    pub fn planform(&self) -> Vec<[f64; 2]> {
        if self.outline.is_empty() {
            default_outline(self.root_chord, self.span)
        } else {
            self.outline.clone()
        }
    }

    /// Span of the outline (largest `y`, mm).
    pub fn fin_span(&self) -> f64 {
        self.planform().iter().map(|p| p[1]).fold(0.0, f64::max)
    }

    /// Total span of the robot `RS = 2 span + body width` (mm).
    pub fn robot_span(&self) -> f64 {
        2.0 * self.fin_span() + self.body_width
    }

    /// `h2 = h1 + h2_offset` (mm).
    pub fn h2(&self) -> f64 {
        self.h1 + self.h2_offset
    }

    /// Checks every field; the geometry then checks that the domes fit.
    pub fn validate(&self) -> Result<(), StudyError> {
        for (field, v) in [
            ("root-chord", self.root_chord),
            ("span", self.span),
            ("cell", self.cell),
            ("h1", self.h1),
            ("metastable-height", self.metastable_height),
            ("thickness", self.thickness),
            ("radius", self.radius),
            ("chamber-radius-offset", self.chamber_radius_offset),
            ("chamber-height-offset", self.chamber_height_offset),
            ("youngs", self.youngs),
        ] {
            positive(field, v, "mm (MPa for youngs)")?;
        }
        if !(self.h2().is_finite() && self.h2() > 0.0) {
            return Err(StudyError::invalid(
                "h2-offset",
                self.h2_offset,
                &format!("h2 = h1 + offset > 0 (h1 = {} mm)", self.h1),
            ));
        }
        if !(1..=12).contains(&self.rows) {
            return Err(StudyError::invalid("rows", self.rows, "1 to 12 rows"));
        }
        if self.bistable_rows > self.rows {
            return Err(StudyError::invalid(
                "bistable-rows",
                self.bistable_rows,
                &format!("0 to rows = {}", self.rows),
            ));
        }
        if self.bistable_rows > 6 {
            return Err(StudyError::invalid(
                "bistable-rows",
                self.bistable_rows,
                "at most 6 (2^6 activation subsets)",
            ));
        }
        fraction("zone-split", self.zone_split)?;
        fraction("p1-span-fraction", self.p1_span_fraction)?;
        fraction("p2-span-fraction", self.p2_span_fraction)?;
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(StudyError::invalid(
                "margin",
                self.margin,
                "a finite value >= 0 mm",
            ));
        }
        if !(self.body_width.is_finite() && self.body_width >= 0.0) {
            return Err(StudyError::invalid(
                "body-width",
                self.body_width,
                "a finite value >= 0 mm",
            ));
        }
        if self.radius + self.chamber_radius_offset >= 0.5 * self.cell {
            return Err(StudyError::invalid(
                "cell",
                self.cell,
                &format!(
                    "UC > 2 Rc = {} mm (the chamber must fit its cell)",
                    2.0 * (self.radius + self.chamber_radius_offset)
                ),
            ));
        }
        crate::checks::sheet_fields(
            self.youngs,
            self.poisson,
            self.density,
            self.mesh_size,
            self.radius,
        )?;
        self.validate_outline()?;
        let domes = self.domes();
        for row in 0..self.bistable_rows {
            if !domes.iter().any(|d| d.row == row) {
                return Err(StudyError::invalid(
                    "cell",
                    self.cell,
                    &format!(
                        "a grid whose bistable row {} has at least one cell inside the outline",
                        row + 1
                    ),
                ));
            }
        }
        self.sheet_design().validate()?;
        Ok(())
    }

    fn validate_outline(&self) -> Result<(), StudyError> {
        let poly = self.planform();
        if poly.len() < 3 || poly.iter().any(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(StudyError::invalid(
                "outline",
                format!("{} points", poly.len()),
                "at least 3 finite points (mm)",
            ));
        }
        if signed_area(&poly) <= 0.0 {
            return Err(StudyError::invalid(
                "outline",
                "a clockwise or degenerate polygon",
                "a counter-clockwise polygon",
            ));
        }
        let min_y = poly.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        if min_y != 0.0 || self.root_segment().is_none() {
            return Err(StudyError::invalid(
                "outline",
                format!("lowest y = {min_y} mm"),
                "a root edge: one segment along y = 0, the rest of the outline at y > 0",
            ));
        }
        Ok(())
    }

    /// The outline segment on `y = 0` (the root, clamped to the body).
    pub fn root_segment(&self) -> Option<usize> {
        let poly = self.planform();
        let n = poly.len();
        let on_root: Vec<usize> = (0..n)
            .filter(|&i| poly[i][1] == 0.0 && poly[(i + 1) % n][1] == 0.0)
            .collect();
        let others_above = poly.iter().filter(|p| p[1] == 0.0).count() == 2;
        match on_root.as_slice() {
            [i] if others_above => Some(*i),
            _ => None,
        }
    }

    /// The dome grid: column `j` covers the span band `[m + j UC, m + (j + 1) UC]` (`m` the
    /// margin); along it the rows follow the leading edge, row `k` at `x = le + m + k UC`
    /// with `le` the leading edge's furthest downstream point over the band; a cell is kept
    /// when its square lies inside the outline, and a row stops at its first cell that does
    /// not (so each row is one connected actuator from the root).
    pub fn domes(&self) -> Vec<FinDome> {
        let poly = self.planform();
        let (uc, m) = (self.cell, self.margin);
        let span = self.fin_span();
        let mut out = Vec::new();
        for row in 0..self.rows {
            for column in 0.. {
                let y0 = m + column as f64 * uc;
                if y0 + uc > span {
                    break;
                }
                let Some(le) = leading_edge_over(y0, y0 + uc, &poly) else {
                    break;
                };
                let x0 = le + m + row as f64 * uc;
                if !square_inside(x0, y0, uc, &poly) {
                    break;
                }
                let centre = [x0 + 0.5 * uc, y0 + 0.5 * uc];
                let (height, zone) = if row >= self.bistable_rows {
                    (self.metastable_height, 0)
                } else if centre[1] < self.zone_split * span {
                    (self.h1, 1)
                } else {
                    (self.h2(), 2)
                };
                out.push(FinDome {
                    row,
                    column,
                    centre,
                    height,
                    zone,
                });
            }
        }
        out
    }

    /// The sheet design: the outline, one dome with its chamber per grid cell, row `k` on
    /// inlet `k`.
    pub fn sheet_design(&self) -> SheetDesign {
        let domes = self
            .domes()
            .iter()
            .map(|d| {
                let mut spec = DomeSpec::new(self.radius, d.height).at(d.centre);
                spec.chamber = Some(ChamberSpec {
                    radius: self.radius + self.chamber_radius_offset,
                    height: d.height + self.chamber_height_offset,
                });
                spec.inlet = d.row;
                spec
            })
            .collect();
        SheetDesign {
            outline: self.planform(),
            thickness: self.thickness,
            domes,
        }
    }

    /// What to build: the root edge clamped, every other edge free.
    pub fn setup(&self) -> SheetSetup {
        SheetSetup {
            design: self.sheet_design(),
            material: Material::StVenantKirchhoff {
                youngs: self.youngs,
                poisson: self.poisson,
            },
            density: self.density,
            mesh_size: self.mesh_size,
            sheet_size_factor: self.sheet_size_factor,
            clamped_segments: self.root_segment().into_iter().collect(),
            gravity: self.gravity.then_some([0.0, 0.0, -GRAVITY]),
            liquid_density: 0.0,
        }
    }

    /// The targeted point at spanwise fraction `f`: the leading edge at `y = f span`.
    pub fn target_point(&self, f: f64) -> [f64; 2] {
        let poly = self.planform();
        let span = self.fin_span();
        let y = f * span;
        let x = chord_at(y, &poly).map_or(0.0, |c| c.0);
        [x, y]
    }

    /// The outline's tip: its point of largest `y` (the first such vertex).
    pub fn tip_point(&self) -> [f64; 2] {
        self.planform()
            .into_iter()
            .fold([0.0, f64::NEG_INFINITY], |best, p| {
                if p[1] > best[1] {
                    p
                } else {
                    best
                }
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_fin_has_twenty_domes_in_five_rows() {
        let d = FinDesign::default();
        d.validate().unwrap();
        let domes = d.domes();
        let per_row: Vec<usize> = (0..5)
            .map(|r| domes.iter().filter(|x| x.row == r).count())
            .collect();
        assert_eq!(per_row, vec![6, 5, 5, 3, 1]);
        assert!(domes
            .iter()
            .all(|x| (x.row < 3) == (x.zone > 0) && (x.zone != 2 || x.height == 6.5)));
        assert_eq!(d.robot_span(), 380.0);
        assert_eq!(d.root_segment(), Some(0));
    }

    #[test]
    fn bad_fields_are_named() {
        let bad = |d: FinDesign, field: &str| {
            let e = d.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        };
        bad(
            FinDesign {
                cell: 18.0,
                ..FinDesign::default()
            },
            "cell",
        );
        bad(
            FinDesign {
                bistable_rows: 6,
                ..FinDesign::default()
            },
            "bistable-rows",
        );
        bad(
            FinDesign {
                zone_split: 1.5,
                ..FinDesign::default()
            },
            "zone-split",
        );
        bad(
            FinDesign {
                outline: vec![[0.0, 0.0], [0.0, 50.0], [50.0, 0.0]],
                ..FinDesign::default()
            },
            "outline",
        );
        bad(
            FinDesign {
                outline: vec![[0.0, 10.0], [50.0, 10.0], [0.0, 60.0]],
                ..FinDesign::default()
            },
            "outline",
        );
        bad(
            FinDesign {
                h1: 2.0,
                h2_offset: -3.0,
                ..FinDesign::default()
            },
            "h2-offset",
        );
        bad(
            FinDesign {
                span: 20.0,
                ..FinDesign::default()
            },
            "cell",
        );
    }
}
