//! Mesh convergence of the dome cell study: the curve features and the inversion pressure on a
//! sequence of dome element sizes, and their relative change from one mesh to the next.
//!
//! For a quantity `q_k` on mesh `k` (sizes decreasing) the change reported is
//! `(q_k - q_{k-1}) / |q_{k-1}|`; a study is called converged in `q` when the change over the
//! last two meshes is below the tolerance (1 % by default, the goal of the dome issue).
//!
//! [`run`] is the resumable study: every finished mesh is appended to `OUT/convergence.csv`
//! at once (with a key naming the cell parameters, [`study_key`]), so a killed run resumes
//! at the first unfinished mesh; each mesh's own result files go to `OUT/mesh_<size>/`
//! (written by the caller's study, which replaces that directory as a whole once its study
//! is done). `convergence.csv` gets one flushed row per finished mesh (a row cut off by a
//! kill is dropped on resume, see [`manta_output::CsvAppender`]); `convergence.json` and
//! the plot are written to a temp file and renamed. Rerunning the same study on `OUT`
//! resumes it; another cell on the same `OUT` is refused. Locking `OUT` is the caller's
//! (see [`manta_output::ResumableDir`]).

use std::path::Path;

use manta_output::{write_json_pretty, LinePlot, OutputError, Series, SeriesStyle};
use serde::{Deserialize, Serialize};

use super::report::DomeSummary;
use super::DomeCell;
use crate::resumable::{GridFiles, GridRecord, GridStore};
use crate::StudyError;

/// Default convergence tolerance on the relative change over the last two meshes.
pub const DEFAULT_TOLERANCE: f64 = 0.01;

/// The finished meshes of a study, one row each.
pub const CSV_FILE: &str = "convergence.csv";
/// The study key of the directory (see [`study_key`]).
pub const META_FILE: &str = "convergence_meta.json";

/// Columns of `convergence.csv`.
pub const COLUMNS: [&str; 13] = [
    "study_key",
    "mesh_size_mm",
    "nodes",
    "dofs",
    "classification",
    "peak_force_N",
    "peak_displacement_mm",
    "min_force_N",
    "zero_crossings_mm",
    "inversion_pressure_kPa",
    "vented_final_state",
    "newton_iterations",
    "wall_s",
];

/// One mesh of a convergence study (one row of `convergence.csv`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceRow {
    pub mesh_size_mm: f64,
    pub nodes: usize,
    pub dofs: usize,
    pub classification: String,
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: Option<f64>,
    pub peak_displacement_mm: Option<f64>,
    #[serde(rename = "min_force_N")]
    pub min_force_n: Option<f64>,
    /// Zero-force crossings in path order (the barrier state, then the inverted state).
    pub zero_crossings_mm: Vec<f64>,
    #[serde(rename = "inversion_pressure_kPa")]
    pub inversion_pressure_kpa: Option<f64>,
    pub vented_final_state: Option<String>,
    pub newton_iterations: usize,
    pub wall_s: Option<f64>,
}

impl ConvergenceRow {
    /// The row of one finished dome study on mesh size `mesh_size_mm`.
    pub fn from_summary(mesh_size_mm: f64, s: &DomeSummary) -> Self {
        ConvergenceRow {
            mesh_size_mm,
            nodes: s.nodes,
            dofs: s.dofs,
            classification: s.classification.clone(),
            peak_force_n: s.peak_force_n,
            peak_displacement_mm: s.peak_displacement_mm,
            min_force_n: s.min_force_n,
            zero_crossings_mm: s.zero_crossings_mm.clone(),
            inversion_pressure_kpa: s.pneumatic.as_ref().and_then(|p| p.inversion_pressure_kpa),
            vented_final_state: s
                .pneumatic
                .as_ref()
                .and_then(|p| p.vented_final_state.clone()),
            newton_iterations: s.newton_iterations,
            wall_s: s.wall_s,
        }
    }

    /// The named quantities compared between meshes (`None` where a mesh lacks it).
    pub fn quantities(&self) -> Vec<(String, Option<f64>)> {
        let mut q = vec![
            ("peak_force_N".to_string(), self.peak_force_n),
            (
                "peak_displacement_mm".to_string(),
                self.peak_displacement_mm,
            ),
            ("min_force_N".to_string(), self.min_force_n),
        ];
        for (k, z) in self.zero_crossings_mm.iter().enumerate() {
            q.push((format!("zero_crossing_{}_mm", k + 1), Some(*z)));
        }
        q.push((
            "inversion_pressure_kPa".to_string(),
            self.inversion_pressure_kpa,
        ));
        q
    }
}

/// Relative change of one quantity over the last two meshes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct QuantityChange {
    pub quantity: String,
    /// Values on every mesh, coarsest first.
    pub values: Vec<Option<f64>>,
    /// `(q_k - q_{k-1}) / |q_{k-1}|` for k = 1.. (None where either value is missing).
    pub changes: Vec<Option<f64>>,
    /// The change over the last two meshes is below the tolerance.
    pub converged: Option<bool>,
}

fn relative_change(previous: Option<f64>, next: Option<f64>) -> Option<f64> {
    match (previous, next) {
        (Some(a), Some(b)) if a.abs() > 0.0 => Some((b - a) / a.abs()),
        _ => None,
    }
}

/// Changes of every quantity that some mesh has, rows ordered from the coarsest mesh.
pub fn quantity_changes(rows: &[ConvergenceRow], tolerance: f64) -> Vec<QuantityChange> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        for (name, v) in r.quantities() {
            if v.is_some() && !names.contains(&name) {
                names.push(name);
            }
        }
    }
    names
        .into_iter()
        .map(|name| {
            let values: Vec<Option<f64>> = rows
                .iter()
                .map(|r| {
                    r.quantities()
                        .into_iter()
                        .find(|(n, _)| *n == name)
                        .and_then(|(_, v)| v)
                })
                .collect();
            let changes: Vec<Option<f64>> = values
                .windows(2)
                .map(|w| relative_change(w[0], w[1]))
                .collect();
            let converged = changes
                .last()
                .copied()
                .flatten()
                .map(|c| c.abs() < tolerance);
            QuantityChange {
                quantity: name,
                values,
                changes,
                converged,
            }
        })
        .collect()
}

/// Mesh sizes checked for a study: finite, positive, strictly decreasing (coarse to fine),
/// at least two.
pub fn validate_mesh_sizes(sizes: &[f64]) -> Result<(), String> {
    if sizes.len() < 2 {
        return Err(format!(
            "invalid meshes = {sizes:?}: expected at least two element sizes (mm), coarse to fine"
        ));
    }
    for (k, &m) in sizes.iter().enumerate() {
        if !(m.is_finite() && m > 0.0) {
            return Err(format!(
                "invalid meshes[{k}] = {m}: expected a finite element size > 0 mm"
            ));
        }
        if k > 0 && m >= sizes[k - 1] {
            return Err(format!(
                "invalid meshes[{k}] = {m}: expected sizes decreasing from coarse to fine (after {})",
                sizes[k - 1]
            ));
        }
    }
    Ok(())
}

/// A key naming every cell parameter except the mesh size (and whether the pneumatic test
/// ran), so that resumed rows are known to belong to the same study.
pub fn study_key(cell: &DomeCell, pneumatic: bool) -> String {
    format!(
        "h={} t={} R={} UC={} E={} nu={} {:?} {:?} patch={} rho={} pneumatic={}",
        cell.height,
        cell.thickness,
        cell.radius,
        cell.cell,
        cell.youngs,
        cell.poisson,
        cell.material,
        cell.edge,
        cell.patch_radius,
        cell.density,
        pneumatic
    )
}

/// The directory of one mesh's result files in the study directory.
pub fn mesh_dir(out: &Path, mesh_size: f64) -> std::path::PathBuf {
    out.join(format!("mesh_{mesh_size}"))
}

/// Options of a convergence study (the other cell parameters come from the base cell).
#[derive(Clone, Debug, PartialEq)]
pub struct ConvergenceOptions {
    /// Dome element sizes (mm), coarse to fine.
    pub meshes: Vec<f64>,
    /// Also run the pneumatic inversion test on every mesh.
    pub pneumatic: bool,
    /// Converged when the change over the last two meshes is below this (percent).
    pub tolerance_percent: f64,
}

impl Default for ConvergenceOptions {
    fn default() -> Self {
        ConvergenceOptions {
            meshes: vec![0.8, 0.56, 0.4],
            pneumatic: false,
            tolerance_percent: 100.0 * DEFAULT_TOLERANCE,
        }
    }
}

impl ConvergenceOptions {
    /// The cell of every mesh: `base` with its mesh size.
    pub fn cells(&self, base: &DomeCell) -> Vec<DomeCell> {
        self.meshes
            .iter()
            .map(|&m| DomeCell {
                mesh_size: m,
                ..base.clone()
            })
            .collect()
    }

    /// Checks the mesh sizes, the tolerance and the cell on every mesh.
    pub fn validate(&self, base: &DomeCell) -> Result<(), StudyError> {
        validate_mesh_sizes(&self.meshes).map_err(StudyError::Invalid)?;
        if !(self.tolerance_percent.is_finite() && self.tolerance_percent > 0.0) {
            return Err(StudyError::Invalid(format!(
                "invalid tolerance = {}: expected a finite percentage > 0",
                self.tolerance_percent
            )));
        }
        for cell in self.cells(base) {
            cell.validate(self.pneumatic)?;
        }
        Ok(())
    }
}

/// The result of a convergence study (`convergence.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConvergenceSummary {
    pub study_key: String,
    pub tolerance_percent: f64,
    /// The finished meshes, coarsest first.
    pub rows: Vec<ConvergenceRow>,
    pub quantities: Vec<QuantityChange>,
    /// Every mesh finished and every quantity present on the last two meshes (except the
    /// peak displacement and the minimum force) changed by less than the tolerance.
    pub converged: bool,
}

impl ConvergenceSummary {
    /// The changes of `rows` (of `meshes` sizes asked for) against `tolerance_percent`.
    pub fn new(
        study_key: String,
        tolerance_percent: f64,
        rows: Vec<ConvergenceRow>,
        meshes: usize,
    ) -> Self {
        let quantities = quantity_changes(&rows, tolerance_percent / 100.0);
        let converged = rows.len() == meshes
            && quantities
                .iter()
                .filter(|q| q.quantity != "peak_displacement_mm" && q.quantity != "min_force_N")
                .all(|q| q.converged != Some(false));
        ConvergenceSummary {
            study_key,
            tolerance_percent,
            rows,
            quantities,
            converged,
        }
    }
}

/// One mesh's study as the caller ran it: its summary and its exit code (1 when a part
/// failed after the indentation test, which keeps the row).
pub struct MeshStudy {
    pub summary: DomeSummary,
    pub code: i32,
}

/// Where [`run`] is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeshProgress {
    /// The study of this mesh size starts.
    Running(f64),
    /// This mesh size is done (computed, or read back from `convergence.csv`).
    Finished(f64),
}

/// What [`run`] ends with.
pub struct ConvergenceOutcome {
    pub summary: ConvergenceSummary,
    /// 0, or 1 when a mesh's study failed (the study stops there) or a part of one failed,
    /// or the plot could not be written.
    pub code: i32,
    /// Why the plot was not written (the rest was).
    pub plot_error: Option<OutputError>,
}

/// The dome study of one mesh: the cell and its result directory in, the mesh's figures out
/// (`Ok(None)`: it failed and said why).
pub type MeshStudyFn<'a, E> = dyn FnMut(&DomeCell, &Path) -> Result<Option<MeshStudy>, E> + 'a;

/// Runs the convergence study of `base` over `opts.meshes` in `out` (an existing directory),
/// resuming the meshes `convergence.csv` already holds. `study` runs the dome study of one
/// cell with its result files in the directory given ([`mesh_dir`]); `Ok(None)`: it failed
/// (and said why), so the study stops with the finished meshes kept. Writes
/// `convergence.csv`, `convergence.json` and `convergence.png` / `.svg`. `opts` must be
/// valid ([`ConvergenceOptions::validate`]).
pub fn run<E>(
    base: &DomeCell,
    opts: &ConvergenceOptions,
    out: &Path,
    progress: &mut dyn FnMut(MeshProgress),
    study: &mut MeshStudyFn<'_, E>,
) -> Result<ConvergenceOutcome, E>
where
    E: From<StudyError> + From<OutputError>,
{
    let key = study_key(base, opts.pneumatic);
    let files = GridFiles {
        dir: out,
        meta: META_FILE,
        csv: CSV_FILE,
        what: "convergence study",
    };
    let read = |f: &[String], path: &Path, _| MeshRow::read(&key, f, path);
    let mut store = GridStore::open(&files, &key, &COLUMNS, read)?;
    let mut code = 0;
    let mut rows = Vec::with_capacity(opts.meshes.len());
    for cell in opts.cells(base) {
        let m = cell.mesh_size;
        if let Some(r) = store.found(&[m]) {
            rows.push(r.row.clone());
            progress(MeshProgress::Finished(m));
            continue;
        }
        progress(MeshProgress::Running(m));
        let Some(mesh) = study(&cell, &mesh_dir(out, m))? else {
            code = 1;
            break;
        };
        code = code.max(mesh.code);
        let row = ConvergenceRow::from_summary(m, &mesh.summary);
        store.append(&MeshRow {
            key: key.clone(),
            row: row.clone(),
        })?;
        rows.push(row);
        progress(MeshProgress::Finished(m));
    }
    let summary = ConvergenceSummary::new(key, opts.tolerance_percent, rows, opts.meshes.len());
    write_json_pretty(&out.join("convergence.json"), &summary)?;
    let plot_error = write_plot(&summary, base, out).err();
    if plot_error.is_some() {
        code = code.max(1);
    }
    Ok(ConvergenceOutcome {
        summary,
        code,
        plot_error,
    })
}

/// `convergence.png` / `.svg`: each quantity divided by its value on the finest mesh,
/// against the element size (nothing when no quantity has two values).
pub fn write_plot(s: &ConvergenceSummary, cell: &DomeCell, out: &Path) -> Result<(), OutputError> {
    let sizes: Vec<f64> = s.rows.iter().map(|r| r.mesh_size_mm).collect();
    let series: Vec<Series> = s
        .quantities
        .iter()
        .filter_map(|q| {
            let last = q.values.last().copied().flatten()?;
            let points: Vec<(f64, f64)> = sizes
                .iter()
                .zip(&q.values)
                .filter_map(|(&m, v)| v.map(|v| (m, v / last)))
                .collect();
            (points.len() >= 2).then(|| Series {
                label: q.quantity.clone(),
                points,
                style: SeriesStyle::SolidWithMarkers,
            })
        })
        .collect();
    if series.is_empty() {
        return Ok(());
    }
    let p = LinePlot {
        title: format!(
            "mesh convergence, dome h = {} mm, t = {} mm, R = {} mm",
            cell.height, cell.thickness, cell.radius
        ),
        x_label: "dome element size (mm)".into(),
        y_label: "value / value on the finest mesh (-)".into(),
        series,
        hlines: vec![
            (1.0 + s.tolerance_percent / 100.0, String::new()),
            (1.0 - s.tolerance_percent / 100.0, String::new()),
        ],
        ..LinePlot::default()
    };
    manta_output::write_plot(
        &p,
        &out.join("convergence.png"),
        Some(&out.join("convergence.svg")),
    )
}

fn opt_text(v: Option<f64>) -> String {
    v.map(manta_output::format_f64).unwrap_or_default()
}

fn opt_number(text: &str, column: &str, path: &Path) -> Result<Option<f64>, StudyError> {
    if text.is_empty() {
        return Ok(None);
    }
    text.parse::<f64>().map(Some).map_err(|_| {
        StudyError::Invalid(format!(
            "{}: column {column}: '{text}' is not a number",
            path.display()
        ))
    })
}

/// A row of `convergence.csv`: the study it belongs to and its mesh.
#[derive(Clone, Debug)]
struct MeshRow {
    key: String,
    row: ConvergenceRow,
}

impl MeshRow {
    /// The row of fields `f` of `path`, which must belong to the study `key`.
    fn read(key: &str, f: &[String], path: &Path) -> Result<Self, StudyError> {
        if f[0] != key {
            return Err(StudyError::Invalid(format!(
                "{} holds a study of other parameters ({}); this one is ({key}): use another --out",
                path.display(),
                manta_output::shorten(&f[0])
            )));
        }
        Ok(MeshRow {
            key: key.to_string(),
            row: parse_row(f, path)?,
        })
    }
}

impl GridRecord for MeshRow {
    fn point(&self) -> Vec<f64> {
        vec![self.row.mesh_size_mm]
    }

    fn to_row(&self) -> Vec<String> {
        csv_row(&self.key, &self.row)
    }
}

/// The `convergence.csv` fields of `r` (see [`COLUMNS`]).
pub fn csv_row(key: &str, r: &ConvergenceRow) -> Vec<String> {
    let crossings: Vec<String> = r
        .zero_crossings_mm
        .iter()
        .map(|z| manta_output::format_f64(*z))
        .collect();
    vec![
        key.to_string(),
        manta_output::format_f64(r.mesh_size_mm),
        r.nodes.to_string(),
        r.dofs.to_string(),
        r.classification.clone(),
        opt_text(r.peak_force_n),
        opt_text(r.peak_displacement_mm),
        opt_text(r.min_force_n),
        crossings.join(";"),
        opt_text(r.inversion_pressure_kpa),
        r.vented_final_state.clone().unwrap_or_default(),
        r.newton_iterations.to_string(),
        opt_text(r.wall_s),
    ]
}

/// The row of `convergence.csv` fields `f` (read from `path`, named in errors).
pub fn parse_row(f: &[String], path: &Path) -> Result<ConvergenceRow, StudyError> {
    let count = |k: usize| -> Result<usize, StudyError> {
        f[k].parse().map_err(|_| {
            StudyError::Invalid(format!(
                "{}: column {}: '{}' is not a count",
                path.display(),
                COLUMNS[k],
                f[k]
            ))
        })
    };
    let number = |k: usize| opt_number(&f[k], COLUMNS[k], path);
    let mut crossings = Vec::new();
    for z in f[8].split(';').filter(|z| !z.is_empty()) {
        crossings.push(opt_number(z, COLUMNS[8], path)?.unwrap_or(f64::NAN));
    }
    Ok(ConvergenceRow {
        mesh_size_mm: number(1)?.unwrap_or(f64::NAN),
        nodes: count(2)?,
        dofs: count(3)?,
        classification: f[4].clone(),
        peak_force_n: number(5)?,
        peak_displacement_mm: number(6)?,
        min_force_n: number(7)?,
        zero_crossings_mm: crossings,
        inversion_pressure_kpa: number(9)?,
        vented_final_state: (!f[10].is_empty()).then(|| f[10].clone()),
        newton_iterations: count(11)?,
        wall_s: number(12)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_round_trip_for_resuming() {
        let row = ConvergenceRow {
            mesh_size_mm: 0.56,
            nodes: 1495,
            dofs: 4485,
            classification: "bistable".into(),
            peak_force_n: Some(3.0486123456789),
            peak_displacement_mm: Some(3.28),
            min_force_n: None,
            zero_crossings_mm: vec![5.748, 6.591],
            inversion_pressure_kpa: Some(35.6181888),
            vented_final_state: Some("inverted".into()),
            newton_iterations: 503,
            wall_s: None,
        };
        let fields = csv_row("key", &row);
        assert_eq!(fields.len(), COLUMNS.len());
        let back = parse_row(&fields, Path::new("convergence.csv")).unwrap();
        assert_eq!(back, row);
        let mut bad = fields.clone();
        bad[2] = "many".into();
        let e = parse_row(&bad, Path::new("convergence.csv")).unwrap_err();
        assert!(e.to_string().contains("column nodes: 'many'"), "{e}");
    }

    fn fake_summary(cell: &DomeCell) -> DomeSummary {
        DomeSummary {
            classification: "bistable".into(),
            peak_force_n: Some(3.0 + cell.mesh_size),
            peak_displacement_mm: Some(3.3),
            min_force_n: Some(-1.0),
            min_force_displacement_mm: Some(5.0),
            zero_crossings_mm: vec![5.7, 6.5],
            inverted_state_stable: true,
            energy_barrier_mj: None,
            inverted_energy_mj: None,
            pneumatic: None,
            nodes: 100,
            dofs: 300,
            newton_iterations: 10,
            wall_s: Some(1.0),
            termination: "completed".into(),
            reached_final_depth: true,
            min_angle_deg: None,
            input: cell.clone(),
        }
    }

    /// A killed or failed study resumes at the first unfinished mesh; the finished ones are
    /// read back, not rerun; another cell on the same directory is refused.
    #[test]
    fn a_failed_mesh_is_resumed_and_the_finished_ones_are_kept() {
        let out = manta_testkit::ScratchDir::new("convergence");
        let base = DomeCell::default();
        let opts = ConvergenceOptions {
            meshes: vec![2.0, 1.6, 1.2],
            ..ConvergenceOptions::default()
        };
        opts.validate(&base).unwrap();
        let mut ran = Vec::new();
        let mut fail_at = Some(1.6);
        let go = |ran: &mut Vec<f64>, fail_at: Option<f64>| {
            run::<StudyError>(&base, &opts, &out, &mut |_| {}, &mut |cell, dir| {
                assert_eq!(dir, mesh_dir(&out, cell.mesh_size));
                ran.push(cell.mesh_size);
                Ok((Some(cell.mesh_size) != fail_at).then(|| MeshStudy {
                    summary: fake_summary(cell),
                    code: 0,
                }))
            })
        };
        let first = go(&mut ran, fail_at.take()).unwrap();
        assert_eq!((ran.clone(), first.code), (vec![2.0, 1.6], 1));
        assert_eq!(first.summary.rows.len(), 1);
        assert!(!first.summary.converged);
        ran.clear();
        let second = go(&mut ran, None).unwrap();
        assert_eq!((ran.clone(), second.code), (vec![1.6, 1.2], 0));
        let sizes: Vec<f64> = second.summary.rows.iter().map(|r| r.mesh_size_mm).collect();
        assert_eq!(sizes, vec![2.0, 1.6, 1.2]);
        let peak = &second.summary.quantities[0];
        assert_eq!(peak.quantity, "peak_force_N");
        assert!((peak.changes[1].unwrap() - (4.2 - 4.6) / 4.6).abs() < 1e-12);
        ran.clear();
        let third = go(&mut ran, None).unwrap();
        assert!(ran.is_empty());
        assert_eq!(third.summary, second.summary);
        assert!(out.join("convergence.json").exists());
        let other = DomeCell {
            height: 3.2,
            ..base.clone()
        };
        let e = run::<StudyError>(&other, &opts, &out, &mut |_| {}, &mut |_, _| Ok(None))
            .err()
            .unwrap();
        assert!(
            e.to_string()
                .contains("holds a convergence study of other parameters"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&out);
    }

    fn row(m: f64, peak: f64, crossings: Vec<f64>, p: Option<f64>) -> ConvergenceRow {
        ConvergenceRow {
            mesh_size_mm: m,
            nodes: 0,
            dofs: 0,
            classification: "bistable".into(),
            peak_force_n: Some(peak),
            peak_displacement_mm: Some(1.0),
            min_force_n: Some(-1.0),
            zero_crossings_mm: crossings,
            inversion_pressure_kpa: p,
            vented_final_state: None,
            newton_iterations: 0,
            wall_s: None,
        }
    }

    #[test]
    fn changes_are_relative_to_the_coarser_mesh_and_judged_on_the_last_pair() {
        let rows = vec![
            row(1.2, 2.0, vec![5.0, 6.0], Some(30.0)),
            row(0.8, 2.2, vec![5.0, 6.03], None),
            row(0.56, 2.21, vec![5.1], Some(31.0)),
        ];
        let c = quantity_changes(&rows, 0.01);
        let get = |n: &str| c.iter().find(|q| q.quantity == n).unwrap().clone();
        let peak = get("peak_force_N");
        assert!((peak.changes[0].unwrap() - 0.1).abs() < 1e-12);
        assert!((peak.changes[1].unwrap() - 0.01 / 2.2).abs() < 1e-12);
        assert_eq!(peak.converged, Some(true));
        let z2 = get("zero_crossing_2_mm");
        assert!((z2.changes[0].unwrap() - 0.005).abs() < 1e-12);
        // the finest mesh lost the second crossing: no verdict
        assert_eq!(z2.changes[1], None);
        assert_eq!(z2.converged, None);
        let z1 = get("zero_crossing_1_mm");
        assert_eq!(z1.converged, Some(false));
        let p = get("inversion_pressure_kPa");
        assert_eq!(p.changes, vec![None, None]);
    }

    #[test]
    fn mesh_sizes_must_decrease() {
        assert!(validate_mesh_sizes(&[1.2, 0.8]).is_ok());
        let e = validate_mesh_sizes(&[0.8, 1.2]).unwrap_err();
        assert!(e.contains("meshes[1] = 1.2"), "{e}");
        assert!(validate_mesh_sizes(&[0.8]).is_err());
        let e = validate_mesh_sizes(&[1.0, f64::NAN]).unwrap_err();
        assert!(e.contains("meshes[1] = NaN"), "{e}");
    }
}
