//! Classification map of dome cells over a (height, thickness) grid: every point is classified
//! by the indentation test (monostable / metastable / bistable), in parallel, each finished
//! point appended at once to `map.csv` so that a killed run resumes where it stopped.
//!
//! Files in the output directory:
//!
//! * `map.csv`: one row per finished point, in completion order (appended as they finish);
//! * `map_sorted.csv`: the points of this map sorted by `(height, thickness)`;
//! * `map.png`, `map.svg`: one coloured cell per point, with iso-lines of the shallow-shell
//!   parameter `lambda = 2 [3 (1 - nu^2)]^(1/4) sqrt(h / t)`;
//! * `map_meta.json`: the fixed cell parameters (material, mesh size, ...) the rows were
//!   computed with; resuming with different ones is refused.
//!
//! Maps use a coarser dome mesh than single-cell studies by default
//! ([`DEFAULT_MAP_MESH_SIZE`] = 1.2 mm instead of 0.8 mm).

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;

use manta_output::{format_f64, CsvAppender, IsoLine, MapCell, MapPlot};
use serde::{Deserialize, Serialize};

use super::cell::DomeCell;
use super::indentation::{self, IndentationOptions};
use crate::resumable::{run_grid, GridFiles, GridRecord, GridStore};
use crate::StudyError;

/// Default dome element size of maps (mm): coarser than the 0.8 mm of a single-cell study.
pub const DEFAULT_MAP_MESH_SIZE: f64 = 1.2;

/// Columns of `map.csv` / `map_sorted.csv`.
pub const MAP_COLUMNS: [&str; 11] = [
    "height_mm",
    "thickness_mm",
    "radius_mm",
    "cell_mm",
    "lambda",
    "classification",
    "peak_force_N",
    "zero_crossings",
    "termination",
    "path_completed",
    "wall_s",
];

/// Classes of a map point, with their fill colours (Okabe–Ito).
pub const MAP_CLASSES: [(&str, (u8, u8, u8)); 6] = [
    ("monostable", (86, 180, 233)),
    ("metastable", (230, 159, 0)),
    ("bistable", (0, 158, 115)),
    ("inconclusive", (120, 120, 120)),
    ("invalid", (200, 200, 200)),
    ("failed", (213, 94, 0)),
];

/// Grid values closer than this (mm) are the same value.
const MATCH_TOL: f64 = 1e-9;

/// The grid of a map: every `(height, thickness)` pair at fixed radius and cell size; the other
/// cell parameters (material, mesh size, ...) come from `base`.
#[derive(Clone, Debug)]
pub struct MapSpec {
    pub heights: Vec<f64>,
    pub thicknesses: Vec<f64>,
    pub radius: f64,
    pub cell: f64,
    pub base: DomeCell,
}

impl MapSpec {
    /// A map over `heights x thicknesses` with the default cell (R = 8, UC = 22) and the map
    /// mesh size [`DEFAULT_MAP_MESH_SIZE`].
    pub fn new(heights: Vec<f64>, thicknesses: Vec<f64>) -> Self {
        let base = DomeCell {
            mesh_size: DEFAULT_MAP_MESH_SIZE,
            ..DomeCell::default()
        };
        MapSpec {
            heights,
            thicknesses,
            radius: base.radius,
            cell: base.cell,
            base,
        }
    }

    /// The cell of every grid point, sorted by `(height, thickness)`.
    pub fn cells(&self) -> Vec<DomeCell> {
        let mut hs = self.heights.clone();
        let mut ts = self.thicknesses.clone();
        sort_dedup(&mut hs);
        sort_dedup(&mut ts);
        let mut out = Vec::with_capacity(hs.len() * ts.len());
        for &h in &hs {
            for &t in &ts {
                out.push(DomeCell {
                    height: h,
                    thickness: t,
                    radius: self.radius,
                    cell: self.cell,
                    ..self.base.clone()
                });
            }
        }
        out
    }

    /// The cell of the grid point `[height, thickness, radius, cell]` (see [`grid_point`]).
    fn cell_at(&self, p: &[f64]) -> DomeCell {
        DomeCell {
            height: p[0],
            thickness: p[1],
            radius: p[2],
            cell: p[3],
            ..self.base.clone()
        }
    }

    /// Checks the grid values (non-empty, finite, > 0). Feasibility of each point's geometry is
    /// checked per point (an infeasible point is recorded as `invalid`).
    pub fn validate(&self) -> Result<(), StudyError> {
        for (name, values) in [
            ("heights", &self.heights),
            ("thicknesses", &self.thicknesses),
        ] {
            if values.is_empty() {
                return Err(StudyError::Invalid(format!(
                    "invalid {name}: expected at least one value"
                )));
            }
            if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(StudyError::invalid(name, v, "finite values > 0 mm"));
            }
        }
        for (name, v) in [("radius", self.radius), ("cell", self.cell)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(StudyError::invalid(name, v, "a finite value > 0 mm"));
            }
        }
        Ok(())
    }
}

fn sort_dedup(v: &mut Vec<f64>) {
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= MATCH_TOL);
}

/// The shallow-shell parameter `lambda = 2 [3 (1 - nu^2)]^(1/4) sqrt(h / t)`.
pub fn shell_lambda(height: f64, thickness: f64, poisson: f64) -> f64 {
    lambda_factor(poisson) * (height / thickness).sqrt()
}

fn lambda_factor(poisson: f64) -> f64 {
    2.0 * (3.0 * (1.0 - poisson * poisson)).powf(0.25)
}

/// One classified point of the map (one CSV row).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapPoint {
    pub height_mm: f64,
    pub thickness_mm: f64,
    pub radius_mm: f64,
    pub cell_mm: f64,
    pub lambda: f64,
    /// `monostable`, `metastable`, `bistable`, `invalid` (geometry rejected) or `failed`
    /// (the study stopped with an error; the message is in `termination`).
    pub classification: String,
    pub peak_force_n: Option<f64>,
    pub zero_crossings_mm: Vec<f64>,
    /// Why the indentation path ended (`completed`), or the error message.
    pub termination: String,
    /// Whether the indentation path reached the final depth (`None`: no path was traced,
    /// the point is `invalid` or `failed`).
    pub path_completed: Option<bool>,
    pub wall_s: f64,
}

impl MapPoint {
    /// A classified point whose indentation path did not reach the final depth (its class
    /// rests on the part of the path that was traced).
    pub fn ended_early(&self) -> bool {
        self.path_completed == Some(false)
    }

    fn from_row(row: &[String], path: &Path, line: usize) -> Result<Self, StudyError> {
        let bad = |col: &str, v: &str| {
            StudyError::Invalid(format!(
                "{}: data row {line}: {col} = '{v}' is not a number (delete the file or use \
                 another output directory)",
                path.display()
            ))
        };
        let num = |i: usize| -> Result<f64, StudyError> {
            row[i]
                .trim()
                .parse::<f64>()
                .map_err(|_| bad(MAP_COLUMNS[i], &row[i]))
        };
        let peak = row[6].trim();
        let zeros = row[7].trim();
        let completed = row[9].trim();
        Ok(MapPoint {
            height_mm: num(0)?,
            thickness_mm: num(1)?,
            radius_mm: num(2)?,
            cell_mm: num(3)?,
            lambda: num(4)?,
            classification: row[5].clone(),
            peak_force_n: if peak.is_empty() {
                None
            } else {
                Some(peak.parse().map_err(|_| bad(MAP_COLUMNS[6], peak))?)
            },
            zero_crossings_mm: if zeros.is_empty() {
                Vec::new()
            } else {
                zeros
                    .split(';')
                    .map(|z| z.trim().parse().map_err(|_| bad(MAP_COLUMNS[7], z)))
                    .collect::<Result<_, _>>()?
            },
            termination: row[8].clone(),
            path_completed: match completed {
                "" => None,
                c => Some(c.parse().map_err(|_| {
                    StudyError::Invalid(format!(
                        "{}: data row {line}: {} = '{c}' is not true, false or empty (delete \
                         the file or use another output directory)",
                        path.display(),
                        MAP_COLUMNS[9]
                    ))
                })?),
            },
            wall_s: num(10)?,
        })
    }
}

/// The grid coordinates of a map cell: `[height, thickness, radius, cell]` (mm).
fn grid_point(c: &DomeCell) -> Vec<f64> {
    vec![c.height, c.thickness, c.radius, c.cell]
}

impl GridRecord for MapPoint {
    fn point(&self) -> Vec<f64> {
        vec![
            self.height_mm,
            self.thickness_mm,
            self.radius_mm,
            self.cell_mm,
        ]
    }

    fn to_row(&self) -> Vec<String> {
        vec![
            format_f64(self.height_mm),
            format_f64(self.thickness_mm),
            format_f64(self.radius_mm),
            format_f64(self.cell_mm),
            format_f64(self.lambda),
            self.classification.clone(),
            self.peak_force_n.map(format_f64).unwrap_or_default(),
            self.zero_crossings_mm
                .iter()
                .map(|d| format_f64(*d))
                .collect::<Vec<_>>()
                .join(";"),
            // one line per row: the file is read back line by line on resume
            self.termination.replace(['\n', '\r'], " "),
            self.path_completed
                .map(|c| c.to_string())
                .unwrap_or_default(),
            format_f64(self.wall_s),
        ]
    }
}

/// What a map run produced.
#[derive(Clone, Debug, Serialize)]
pub struct MapResult {
    /// Every point of the spec, sorted by `(height, thickness)`.
    pub points: Vec<MapPoint>,
    /// Points computed by this run.
    pub computed: usize,
    /// Points taken from an existing `map.csv` (resumed).
    pub resumed: usize,
    /// Number of points per classification (over `points`).
    pub counts: BTreeMap<String, usize>,
    /// Wall time of this run (s).
    pub wall_s: f64,
    pub files: Vec<PathBuf>,
}

/// Fixed parameters of a map directory (everything a CSV row does not record).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct MapMeta {
    youngs: f64,
    poisson: f64,
    material: super::cell::MaterialLaw,
    edge: super::cell::EdgeSupport,
    patch_radius: f64,
    mesh_size: f64,
    density: f64,
}

impl MapMeta {
    fn of(c: &DomeCell) -> Self {
        MapMeta {
            youngs: c.youngs,
            poisson: c.poisson,
            material: c.material,
            edge: c.edge,
            patch_radius: c.patch_radius,
            mesh_size: c.mesh_size,
            density: c.density,
        }
    }
}

/// Whether a validation error is about this point's geometry (`invalid` point) rather than a
/// parameter shared by the whole map (abort).
fn is_point_error(e: &StudyError) -> bool {
    match e {
        StudyError::Design(_) => true,
        StudyError::Invalid(m) => {
            m.starts_with("invalid height") || m.starts_with("invalid thickness")
        }
        _ => false,
    }
}

fn classify_point(cell: &DomeCell) -> MapPoint {
    let start = Instant::now();
    let mut p = MapPoint {
        height_mm: cell.height,
        thickness_mm: cell.thickness,
        radius_mm: cell.radius,
        cell_mm: cell.cell,
        lambda: shell_lambda(cell.height, cell.thickness, cell.poisson),
        classification: String::new(),
        peak_force_n: None,
        zero_crossings_mm: Vec::new(),
        termination: String::new(),
        path_completed: None,
        wall_s: 0.0,
    };
    if let Err(e) = cell.validate(false) {
        p.classification = "invalid".into();
        p.termination = e.to_string();
        p.wall_s = start.elapsed().as_secs_f64();
        return p;
    }
    let run = catch_unwind(AssertUnwindSafe(|| {
        indentation::run(cell, &IndentationOptions::default())
    }));
    match run {
        Ok(Ok(r)) => {
            p.classification = r.classification.as_str().into();
            p.peak_force_n = r.features.peak.map(|(_, f)| f);
            p.zero_crossings_mm = r.features.zero_crossings.clone();
            p.termination = r.termination.clone();
            p.path_completed = Some(r.path_end.completed());
        }
        Ok(Err(e)) => {
            p.classification = if is_point_error(&e) {
                "invalid"
            } else {
                "failed"
            }
            .into();
            p.termination = e.to_string();
        }
        Err(panic) => {
            p.classification = "failed".into();
            p.termination = format!("panic: {}", crate::error::panic_text(panic.as_ref()));
        }
    }
    p.wall_s = start.elapsed().as_secs_f64();
    p
}

/// Runs the map: classifies every grid point not yet in `out_dir/map.csv` on a pool of
/// `threads` threads (`0` = the available cores), appending each finished point at once;
/// then writes `map_sorted.csv`, `map.png`, `map.svg`. `progress(done, total)` is called
/// with the resumed points counted as done (once at the start and after every point).
pub fn run_map(
    spec: &MapSpec,
    out_dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
    threads: usize,
) -> Result<MapResult, StudyError> {
    let start = Instant::now();
    spec.validate()?;
    let cells = spec.cells();
    // parameters shared by every point must be valid (point geometry may be infeasible)
    for c in &cells {
        if let Err(e) = c.validate(false) {
            if !is_point_error(&e) {
                return Err(e);
            }
        }
    }
    std::fs::create_dir_all(out_dir)?;
    let files = GridFiles {
        dir: out_dir,
        meta: "map_meta.json",
        csv: "map.csv",
        what: "map",
    };
    let meta = MapMeta::of(&spec.base);
    let mut store = GridStore::open(&files, &meta, &MAP_COLUMNS, MapPoint::from_row)?;
    let points: Vec<Vec<f64>> = cells.iter().map(grid_point).collect();
    let compute = |p: &[f64]| classify_point(&spec.cell_at(p));
    let run = run_grid(
        &mut store,
        &points,
        threads,
        compute,
        &mut |done, total, _| progress(done, total),
    )?;
    let (n_computed, resumed) = (run.computed, run.resumed);
    let mut done_points = run.records;
    done_points.sort_by(|a, b| {
        a.height_mm
            .total_cmp(&b.height_mm)
            .then(a.thickness_mm.total_cmp(&b.thickness_mm))
    });

    let sorted_path = out_dir.join("map_sorted.csv");
    write_sorted_csv(&sorted_path, &done_points)?;
    let png = out_dir.join("map.png");
    let svg = out_dir.join("map.svg");
    manta_output::write_map(&map_plot(spec, &done_points), &png, Some(&svg))?;

    let mut counts = BTreeMap::new();
    for p in &done_points {
        *counts.entry(p.classification.clone()).or_insert(0) += 1;
    }
    Ok(MapResult {
        points: done_points,
        computed: n_computed,
        resumed,
        counts,
        wall_s: start.elapsed().as_secs_f64(),
        files: vec![files.csv_path(), sorted_path, png, svg, files.meta_path()],
    })
}

fn write_sorted_csv(path: &Path, points: &[MapPoint]) -> Result<(), StudyError> {
    let tmp = path.with_extension("csv.tmp");
    let _ = std::fs::remove_file(&tmp);
    {
        let (mut a, _) = CsvAppender::create_or_resume(&tmp, &MAP_COLUMNS)?;
        for p in points {
            a.append(&p.to_row())?;
        }
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Cell extents along one axis: half-way to the neighbours (a single value gets 10% of itself).
fn widths(values: &[f64]) -> Vec<(f64, f64)> {
    let n = values.len();
    (0..n)
        .map(|i| {
            let v = values[i];
            let lo = if i > 0 { values[i - 1] } else { f64::NAN };
            let hi = if i + 1 < n { values[i + 1] } else { f64::NAN };
            let half_lo = if lo.is_finite() {
                0.5 * (v - lo)
            } else if hi.is_finite() {
                0.5 * (hi - v)
            } else {
                0.05 * v.abs().max(1e-3)
            };
            let half_hi = if hi.is_finite() {
                0.5 * (hi - v)
            } else {
                half_lo
            };
            (v - half_lo, v + half_hi)
        })
        .collect()
}

fn ended_early(p: &MapPoint) -> bool {
    p.ended_early()
}

/// The plot of a map: one cell per point (x = h, y = t), iso-lines of lambda.
fn map_plot(spec: &MapSpec, points: &[MapPoint]) -> MapPlot {
    let mut hs: Vec<f64> = points.iter().map(|p| p.height_mm).collect();
    let mut ts: Vec<f64> = points.iter().map(|p| p.thickness_mm).collect();
    sort_dedup(&mut hs);
    sort_dedup(&mut ts);
    let hw = widths(&hs);
    let tw = widths(&ts);
    let find = |vals: &[f64], v: f64| vals.iter().position(|x| (x - v).abs() <= MATCH_TOL);
    let with_text = points.len() <= 300;
    let cells: Vec<MapCell> = points
        .iter()
        .filter_map(|p| {
            let (i, j) = (find(&hs, p.height_mm)?, find(&ts, p.thickness_mm)?);
            let ((x0, x1), (y0, y1)) = (hw[i], tw[j]);
            let category = MAP_CLASSES
                .iter()
                .position(|(n, _)| *n == p.classification)
                .unwrap_or(4);
            Some(MapCell {
                x: 0.5 * (x0 + x1),
                y: 0.5 * (y0 + y1),
                w: x1 - x0,
                h: y1 - y0,
                category,
                text: if with_text {
                    let star = if ended_early(p) { "*" } else { "" };
                    match p.peak_force_n {
                        Some(f) => Some(format!("{f:.2} N{star}")),
                        None if ended_early(p) => Some(star.to_string()),
                        None => None,
                    }
                } else {
                    None
                },
            })
        })
        .collect();
    let (xmin, xmax) = (hw[0].0, hw[hw.len() - 1].1);
    let (ymin, ymax) = (tw[0].0, tw[tw.len() - 1].1);
    let c = lambda_factor(spec.base.poisson);
    // iso-lines t = h (c / lambda)^2, every 2 (every 4 if that gives too many), clipped
    let clip = |lambda: f64| -> Option<Vec<(f64, f64)>> {
        let k = (c / lambda).powi(2);
        let h0 = xmin.max(ymin / k);
        let h1 = xmax.min(ymax / k);
        (h1 > h0 + 1e-9 * (xmax - xmin)).then(|| vec![(h0, k * h0), (h1, k * h1)])
    };
    let mut lambdas: Vec<f64> = (1..=30)
        .map(|k| 2.0 * k as f64)
        .filter(|&l| clip(l).is_some())
        .collect();
    if lambdas.len() > 7 {
        lambdas.retain(|l| (*l as usize).is_multiple_of(4));
    }
    let iso_lines = lambdas
        .iter()
        .filter_map(|&l| {
            Some(IsoLine {
                label: format!("λ = {l}"),
                points: clip(l)?,
            })
        })
        .collect();
    let b = &spec.base;
    let note = if with_text && points.iter().any(ended_early) {
        " (* path ended early)"
    } else {
        ""
    };
    MapPlot {
        title: format!(
            "Dome classes: R = {} mm, UC = {} mm, E = {} MPa, ν = {}, mesh {} mm{note}",
            spec.radius, spec.cell, b.youngs, b.poisson, b.mesh_size
        ),
        x_label: "dome height h [mm]".into(),
        y_label: "thickness t [mm]".into(),
        cells,
        categories: MAP_CLASSES
            .iter()
            .map(|(n, c)| (n.to_string(), *c))
            .collect(),
        iso_lines,
    }
}

/// Parses a list of values: `start:stop:step` (inclusive of `stop` within 1e-9 of a step) or a
/// comma-separated list. Values are rounded to 1e-9 to drop float noise of the steps.
pub fn parse_values(s: &str) -> Result<Vec<f64>, String> {
    let s = s.trim();
    let num = |x: &str| -> Result<f64, String> {
        let v: f64 = x
            .trim()
            .parse()
            .map_err(|_| format!("'{}' is not a number", x.trim()))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("'{}' is not finite", x.trim()))
        }
    };
    let values = if s.contains(':') {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err("expected start:stop:step or a comma-separated list".into());
        }
        let (a, b, step) = (num(parts[0])?, num(parts[1])?, num(parts[2])?);
        if step <= 0.0 {
            return Err(format!("step {step} must be > 0"));
        }
        if b < a {
            return Err(format!("stop {b} is below start {a}"));
        }
        let n = ((b - a) / step + 1e-9).floor() as usize + 1;
        if n > 100_000 {
            return Err(format!("{n} values are too many (at most 100000)"));
        }
        (0..n)
            .map(|i| ((a + i as f64 * step) * 1e9).round() / 1e9)
            .collect()
    } else {
        s.split(',').map(num).collect::<Result<Vec<_>, _>>()?
    };
    if values.is_empty() {
        return Err("no values".into());
    }
    if let Some(v) = values.iter().find(|v| **v <= 0.0) {
        return Err(format!("value {v} must be > 0"));
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambda_and_iso_lines_agree() {
        let nu = 0.45;
        let l = shell_lambda(6.5, 0.75, nu);
        let c = lambda_factor(nu);
        assert!((0.75 - 6.5 * (c / l).powi(2)).abs() < 1e-12);
    }

    #[test]
    fn csv_row_round_trip() {
        let p = MapPoint {
            height_mm: 6.5,
            thickness_mm: 0.75,
            radius_mm: 8.0,
            cell_mm: 22.0,
            lambda: 7.1,
            classification: "bistable".into(),
            peak_force_n: Some(1.25),
            zero_crossings_mm: vec![7.5, 12.25],
            termination: "completed".into(),
            path_completed: Some(true),
            wall_s: 3.5,
        };
        let back = MapPoint::from_row(&p.to_row(), Path::new("x"), 1).unwrap();
        assert_eq!(back, p);
        let q = MapPoint {
            peak_force_n: None,
            zero_crossings_mm: vec![],
            ..p.clone()
        };
        assert_eq!(
            MapPoint::from_row(&q.to_row(), Path::new("x"), 1).unwrap(),
            q
        );
        // the typed end, not the text, says whether the path ended early
        for (completed, early) in [(Some(true), false), (Some(false), true), (None, false)] {
            let r = MapPoint {
                termination: "completed as text".into(),
                path_completed: completed,
                ..p.clone()
            };
            let back = MapPoint::from_row(&r.to_row(), Path::new("x"), 1).unwrap();
            assert_eq!(back, r);
            assert_eq!(back.ended_early(), early, "{completed:?}");
        }
    }

    #[test]
    fn a_bad_path_completed_cell_names_the_column_and_value() {
        let mut row = MapPoint::from_row(
            &[
                "6.5",
                "0.75",
                "8",
                "22",
                "7.1",
                "bistable",
                "",
                "",
                "completed",
                "true",
                "1",
            ]
            .map(String::from),
            Path::new("x"),
            1,
        )
        .unwrap()
        .to_row();
        row[9] = "maybe".into();
        let e = MapPoint::from_row(&row, Path::new("map.csv"), 4)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("data row 4") && e.contains("path_completed = 'maybe'"),
            "{e}"
        );
    }
}
