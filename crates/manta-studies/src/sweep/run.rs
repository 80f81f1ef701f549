//! Running a sweep into a result directory that keeps every finished design, and joining the
//! directories of its shards.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::grid::{design_at, grid_points, Shard, SweepParam};
use super::record::{DesignRecord, DesignStatus, RECORD_COLUMNS};
use crate::fin::{self, FinDesign, FinOptions};
use crate::protocols::{InflationOptions, SnapModel};
use crate::resumable::{run_grid, GridFiles, GridRecord, GridStore, PointIndex};
use crate::StudyError;

/// Most swept fields (the map is drawn over two).
const MAX_PARAMS: usize = 2;

/// The file that says which sweep a directory holds.
pub const META_FILE: &str = "sweep_meta.json";
/// Finished designs, one row each, in the order they finished.
pub const CSV_FILE: &str = "sweep.csv";

/// What a sweep computes: the base design, the swept fields and the fin study's settings.
/// A directory holds the designs of one spec; a run with another is refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    pub base: FinDesign,
    pub params: Vec<SweepParam>,
    /// Every activation subset of each design, not only the all-active one.
    pub all_states: bool,
    /// Nominal pressure step and highest pressure of the actuation (kPa).
    pub step_kpa: f64,
    pub max_pressure_kpa: f64,
    /// How the snaps under pressure control land (absent in directories of earlier builds,
    /// which all minimised).
    #[serde(default)]
    pub snap: SnapModel,
}

impl SweepSpec {
    /// The paper's sweep (UC 20 to 24 mm by 1, h1 5 to 7 mm by 0.5) over `base`.
    pub fn paper(base: FinDesign) -> Self {
        let inflation = InflationOptions::default();
        SweepSpec {
            base,
            params: vec![
                SweepParam::parse("uc=20:24:1").expect("a valid range"),
                SweepParam::parse("h1=5:7:0.5").expect("a valid range"),
            ],
            all_states: false,
            step_kpa: inflation.step_kpa,
            max_pressure_kpa: inflation.max_pressure_kpa,
            snap: inflation.snap,
        }
    }

    pub fn inflation(&self) -> InflationOptions {
        InflationOptions {
            step_kpa: self.step_kpa,
            max_pressure_kpa: self.max_pressure_kpa,
            snap: self.snap,
            ..InflationOptions::default()
        }
    }

    pub fn validate(&self) -> Result<(), StudyError> {
        if self.params.is_empty() || self.params.len() > MAX_PARAMS {
            return Err(StudyError::invalid(
                "swept fields",
                self.params.len(),
                &format!("1 to {MAX_PARAMS} fields (--param)"),
            ));
        }
        if self.params.len() == 2 && self.params[0].field == self.params[1].field {
            return Err(StudyError::invalid(
                "swept fields",
                &self.params[0].field,
                "two different fields",
            ));
        }
        self.inflation().validate()?;
        self.some_design_valid()
    }

    /// A grid none of whose designs is a valid fin is the user's error (a bad fixed field),
    /// not a sweep of invalid designs; single invalid designs are recorded as such.
    fn some_design_valid(&self) -> Result<(), StudyError> {
        let mut first_error = None;
        for p in self.points() {
            match design_at(&self.base, &self.params, &p).and_then(|d| d.validate()) {
                Ok(()) => return Ok(()),
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        Err(StudyError::Invalid(format!(
            "no design of the sweep is a valid fin: {}",
            first_error.map_or("empty grid".into(), |e| e.to_string())
        )))
    }

    /// Column names of `sweep.csv`.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.params.iter().map(SweepParam::column).collect();
        c.extend(RECORD_COLUMNS.iter().map(|s| s.to_string()));
        c
    }

    pub fn points(&self) -> Vec<Vec<f64>> {
        grid_points(&self.params)
    }
}

/// The designs of a directory (or of a merge), in grid order, and what this run added.
#[derive(Clone, Debug)]
pub struct SweepRun {
    pub records: Vec<DesignRecord>,
    /// Designs computed by this run and designs found finished.
    pub computed: usize,
    pub resumed: usize,
    /// Designs of the grid outside this shard.
    pub other_shards: usize,
    pub wall_s: f64,
}

/// Computes one design: the fin study of its all-active subset (every subset with
/// `all_states`), one thread. Never panics: an invalid design or a failed solve is recorded.
fn compute(spec: &SweepSpec, values: &[f64]) -> DesignRecord {
    let start = Instant::now();
    let unsolved = |status, reason: String| {
        DesignRecord::unsolved(values, status, reason, start.elapsed().as_secs_f64())
    };
    let design = match design_at(&spec.base, &spec.params, values).and_then(|d| {
        d.validate()?;
        Ok(d)
    }) {
        Ok(d) if d.bistable_rows == 0 => {
            let why = "invalid bistable_rows = 0: expected at least one row to activate";
            return unsolved(DesignStatus::Invalid, why.into());
        }
        Ok(d) => d,
        Err(e) => return unsolved(DesignStatus::Invalid, e.to_string()),
    };
    let opts = FinOptions {
        inflation: spec.inflation(),
        subsets: if spec.all_states {
            vec![]
        } else {
            vec![(0..design.bistable_rows).collect()]
        },
        jobs: 1,
    };
    let run = catch_unwind(AssertUnwindSafe(|| {
        fin::run(&design, &opts, &[], &mut |_, _, _| Ok(()))
    }));
    match run {
        Ok(Ok(result)) => DesignRecord::of(values, &result, spec.all_states),
        Ok(Err(e @ StudyError::Invalid(_))) => unsolved(DesignStatus::Invalid, e.to_string()),
        Ok(Err(e)) => unsolved(DesignStatus::Failed, e.to_string()),
        Err(panic) => unsolved(
            DesignStatus::Failed,
            format!("panic: {}", crate::error::panic_text(panic.as_ref())),
        ),
    }
}

/// Where the sweep of `dir` lives.
fn files(dir: &Path) -> GridFiles<'_> {
    GridFiles {
        dir,
        meta: META_FILE,
        csv: CSV_FILE,
        what: "sweep",
    }
}

/// The record of one data row of `path` (`line` counts data rows from 1).
fn record_of_row(
    spec: &SweepSpec,
    row: &[String],
    path: &Path,
    line: usize,
) -> Result<DesignRecord, StudyError> {
    DesignRecord::from_row(row, spec.params.len())
        .map_err(|e| StudyError::Invalid(format!("{} line {}: {e}", path.display(), line + 1)))
}

impl GridRecord for DesignRecord {
    fn point(&self) -> Vec<f64> {
        self.values.clone()
    }

    fn to_row(&self) -> Vec<String> {
        DesignRecord::to_row(self)
    }
}

/// Runs the designs of `shard` not yet in `dir/sweep.csv`, `jobs` at a time (0: one per
/// core), appending each as it finishes; `progress(done, failed, total)` hears of every
/// design of the shard (the resumed ones first).
pub fn run_sweep(
    spec: &SweepSpec,
    dir: &Path,
    shard: Shard,
    jobs: usize,
    progress: &mut dyn FnMut(usize, usize, usize),
) -> Result<SweepRun, StudyError> {
    let start = Instant::now();
    spec.validate()?;
    let columns = spec.columns();
    let column_refs: Vec<&str> = columns.iter().map(String::as_str).collect();
    let read = |row: &[String], path: &Path, line| record_of_row(spec, row, path, line);
    let mut store = GridStore::open(&files(dir), spec, &column_refs, read)?;
    let all = spec.points();
    let mine: Vec<Vec<f64>> = all
        .iter()
        .enumerate()
        .filter(|(k, _)| shard.holds(*k))
        .map(|(_, p)| p.clone())
        .collect();
    let is_failed = |r: &DesignRecord| r.status != DesignStatus::Ok;
    let mut failed = mine
        .iter()
        .filter_map(|p| store.found(p))
        .filter(|r| is_failed(r))
        .count();
    let compute = |p: &[f64]| compute(spec, p);
    let run = run_grid(
        &mut store,
        &mine,
        jobs,
        compute,
        &mut |done, total, record| {
            failed += usize::from(record.is_some_and(is_failed));
            progress(done, failed, total)
        },
    )?;
    Ok(SweepRun {
        records: run.records,
        computed: run.computed,
        resumed: run.resumed,
        other_shards: all.len() - mine.len(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Joins the result directories of a sweep's shards: they must hold the same sweep; each
/// grid point is taken from the last directory that has it. Returns the spec and the designs
/// found, in grid order (points that no directory has are missing).
pub fn merge_dirs(dirs: &[&Path]) -> Result<(SweepSpec, SweepRun), StudyError> {
    let start = Instant::now();
    let mut spec: Option<SweepSpec> = None;
    let mut found: Vec<DesignRecord> = Vec::new();
    for dir in dirs {
        let meta = dir.join(META_FILE);
        let text = std::fs::read_to_string(&meta).map_err(|e| {
            StudyError::Invalid(format!("{}: not a sweep directory ({e})", meta.display()))
        })?;
        let this: SweepSpec = serde_json::from_str(&text)
            .map_err(|e| StudyError::Invalid(format!("{}: {e}", meta.display())))?;
        match &spec {
            Some(s) if *s != this => {
                return Err(StudyError::Invalid(format!(
                    "{} holds another sweep than {}: only shards of one sweep can be merged",
                    dir.display(),
                    dirs[0].display()
                )))
            }
            _ => spec = Some(this.clone()),
        }
        let csv = dir.join(CSV_FILE);
        let columns = this.columns();
        let column_refs: Vec<&str> = columns.iter().map(String::as_str).collect();
        let rows = manta_output::read_rows(&csv, &column_refs)?;
        for (k, row) in rows.iter().enumerate() {
            found.push(record_of_row(&this, row, &csv, k + 1)?);
        }
    }
    let spec = spec.ok_or_else(|| StudyError::Invalid("no directory to merge".into()))?;
    let by_point = PointIndex::new(&found);
    let records: Vec<DesignRecord> = spec
        .points()
        .iter()
        .filter_map(|p| by_point.get(p).cloned())
        .collect();
    let run = SweepRun {
        computed: 0,
        resumed: records.len(),
        other_shards: spec.points().len() - records.len(),
        records,
        wall_s: start.elapsed().as_secs_f64(),
    };
    Ok((spec, run))
}
