//! A resumable grid of independent points, the runner of `dome map`, `dome convergence` and
//! `sweep`. Every finished point is appended to the directory's CSV file at once, so a killed
//! run loses no finished point; a rerun skips the points the file holds (the last row of a
//! point wins). A meta file records what the directory holds (the parameters its rows do
//! not), and a run of other parameters is refused instead of mixed in.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use manta_output::CsvAppender;
use serde::{de::DeserializeOwned, Serialize};

use crate::parallel::{run_jobs, thread_count};
use crate::StudyError;

/// A finished point of a grid: one CSV row.
pub trait GridRecord: Clone + Send {
    /// The grid point it answers (what it is found by on resume).
    fn point(&self) -> Vec<f64>;
    /// Its CSV row.
    fn to_row(&self) -> Vec<String>;
}

/// Where a grid lives, and what it is called in messages.
#[derive(Clone, Copy, Debug)]
pub struct GridFiles<'a> {
    pub dir: &'a Path,
    /// File name of the meta file (JSON).
    pub meta: &'a str,
    /// File name of the CSV file of finished points.
    pub csv: &'a str,
    /// What the directory holds ("map", "sweep", "convergence study").
    pub what: &'a str,
}

impl GridFiles<'_> {
    pub fn meta_path(&self) -> PathBuf {
        self.dir.join(self.meta)
    }

    pub fn csv_path(&self) -> PathBuf {
        self.dir.join(self.csv)
    }

    /// Records `meta` in the directory, or refuses a directory that holds another grid (its
    /// meta file differs, or it has finished points without one).
    pub fn claim<M>(&self, meta: &M) -> Result<(), StudyError>
    where
        M: Serialize + DeserializeOwned + PartialEq,
    {
        let path = self.meta_path();
        let (dir, what) = (self.dir.display(), self.what);
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                let found: M = serde_json::from_str(&text)
                    .map_err(|e| StudyError::Invalid(format!("{}: {e}", path.display())))?;
                if found == *meta {
                    return Ok(());
                }
                Err(StudyError::Invalid(format!(
                    "{dir} holds a {what} of other parameters ({}) than requested ({}); use \
                     another output directory or the same parameters",
                    manta_output::shorten(&serde_json::to_string(&found).unwrap_or_default()),
                    manta_output::shorten(&serde_json::to_string(meta).unwrap_or_default()),
                )))
            }
            Err(_) if std::fs::metadata(self.csv_path()).is_ok_and(|m| m.len() > 0) => {
                Err(StudyError::Invalid(format!(
                    "{dir} holds {} without {}: cannot tell which {what} its rows belong to; \
                     use another output directory",
                    self.csv, self.meta
                )))
            }
            Err(_) => Ok(manta_output::write_json_pretty(&path, meta)?),
        }
    }
}

/// The bits of a point's coordinates (-0 and 0 are the same point).
fn key(point: &[f64]) -> Vec<u64> {
    point.iter().map(|v| (v + 0.0).to_bits()).collect()
}

/// Records by their grid point (the last record of a point wins).
pub struct PointIndex<'a, R>(HashMap<Vec<u64>, &'a R>);

impl<'a, R: GridRecord> PointIndex<'a, R> {
    pub fn new(records: &'a [R]) -> Self {
        PointIndex(records.iter().map(|r| (key(&r.point()), r)).collect())
    }

    /// The record of `point`, if any.
    pub fn get(&self, point: &[f64]) -> Option<&'a R> {
        self.0.get(&key(point)).copied()
    }
}

/// The finished points of a claimed directory, and the file new ones are appended to.
pub struct GridStore<R> {
    appender: CsvAppender,
    found: Vec<R>,
    by_point: HashMap<Vec<u64>, usize>,
}

impl<R: GridRecord> GridStore<R> {
    /// Claims `files.dir` for `meta` and reads its finished points; `read(row, path, line)`
    /// parses one data row (`line` counts data rows from 1).
    pub fn open<M>(
        files: &GridFiles,
        meta: &M,
        columns: &[&str],
        read: impl Fn(&[String], &Path, usize) -> Result<R, StudyError>,
    ) -> Result<Self, StudyError>
    where
        M: Serialize + DeserializeOwned + PartialEq,
    {
        files.claim(meta)?;
        let path = files.csv_path();
        let (appender, rows) = CsvAppender::create_or_resume(&path, columns)?;
        let found: Vec<R> = rows
            .iter()
            .enumerate()
            .map(|(i, row)| read(row, &path, i + 1))
            .collect::<Result<_, _>>()?;
        let by_point = found
            .iter()
            .enumerate()
            .map(|(i, r)| (key(&r.point()), i))
            .collect();
        Ok(GridStore {
            appender,
            found,
            by_point,
        })
    }

    /// The finished record of `point` (its last row), if any.
    pub fn found(&self, point: &[f64]) -> Option<&R> {
        self.by_point.get(&key(point)).map(|&i| &self.found[i])
    }

    /// Appends a finished record to the CSV file (flushed at once).
    pub fn append(&mut self, record: &R) -> Result<(), StudyError> {
        Ok(self.appender.append(&record.to_row())?)
    }
}

/// The records of a grid run, in the order of its points.
#[derive(Clone, Debug)]
pub struct GridRun<R> {
    pub records: Vec<R>,
    /// Points computed by this run, and points found finished.
    pub computed: usize,
    pub resumed: usize,
}

/// Computes the points of `points` that `store` does not hold, `jobs` at a time (0: one per
/// core), appending each to the store as it finishes. `progress(done, total, record)` hears of
/// the resumed points first (`record` `None`), then of every finished one.
pub fn run_grid<R: GridRecord>(
    store: &mut GridStore<R>,
    points: &[Vec<f64>],
    jobs: usize,
    compute: impl Fn(&[f64]) -> R + Sync,
    progress: &mut dyn FnMut(usize, usize, Option<&R>),
) -> Result<GridRun<R>, StudyError> {
    let todo: Vec<&Vec<f64>> = points.iter().filter(|p| store.found(p).is_none()).collect();
    let resumed = points.len() - todo.len();
    let mut done = resumed;
    progress(done, points.len(), None);
    let computed = run_jobs(
        todo.len(),
        thread_count(jobs, todo.len()),
        || Ok::<(), StudyError>(()),
        |_, k| compute(todo[k]),
        &mut |_, record: &R| {
            store.append(record)?;
            done += 1;
            progress(done, points.len(), Some(record));
            Ok(())
        },
    )?;
    let fresh = PointIndex::new(&computed);
    let records = points
        .iter()
        .filter_map(|p| fresh.get(p).or_else(|| store.found(p)))
        .cloned()
        .collect();
    Ok(GridRun {
        records,
        computed: computed.len(),
        resumed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[derive(Clone, Debug, PartialEq)]
    struct Square {
        x: f64,
        y: f64,
    }

    impl GridRecord for Square {
        fn point(&self) -> Vec<f64> {
            vec![self.x]
        }
        fn to_row(&self) -> Vec<String> {
            vec![self.x.to_string(), self.y.to_string()]
        }
    }

    fn read(row: &[String], _: &Path, line: usize) -> Result<Square, StudyError> {
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| StudyError::Invalid(format!("row {line}: '{s}'")))
        };
        Ok(Square {
            x: num(&row[0])?,
            y: num(&row[1])?,
        })
    }

    fn files(dir: &Path) -> GridFiles<'_> {
        GridFiles {
            dir,
            meta: "meta.json",
            csv: "grid.csv",
            what: "test grid",
        }
    }

    fn run(dir: &Path, meta: &str, points: &[Vec<f64>], calls: &AtomicUsize) -> GridRun<Square> {
        let mut store = GridStore::open(&files(dir), &meta.to_string(), &["x", "y"], read).unwrap();
        let mut heard = Vec::new();
        let compute = |p: &[f64]| {
            calls.fetch_add(1, Ordering::SeqCst);
            Square {
                x: p[0],
                y: p[0] * p[0],
            }
        };
        let r = run_grid(&mut store, points, 2, compute, &mut |d, t, _| {
            heard.push((d, t))
        })
        .unwrap();
        assert_eq!(heard.first(), Some(&(r.resumed, points.len())));
        assert_eq!(heard.last(), Some(&(points.len(), points.len())));
        r
    }

    #[test]
    fn a_rerun_computes_only_the_missing_points_and_keeps_the_order() {
        let dir = manta_testkit::ScratchDir::new("grid");
        let calls = AtomicUsize::new(0);
        let first = run(&dir, "a", &[vec![1.0], vec![2.0]], &calls);
        assert_eq!((first.computed, first.resumed), (2, 0));
        let points = [vec![3.0], vec![2.0], vec![-0.0], vec![1.0]];
        let again = run(&dir, "a", &points, &calls);
        assert_eq!((again.computed, again.resumed), (2, 2));
        assert_eq!(calls.load(Ordering::SeqCst), 4);
        let xs: Vec<f64> = again.records.iter().map(|r| r.x).collect();
        assert_eq!(xs, vec![3.0, 2.0, -0.0, 1.0]);
        assert!(again.records.iter().all(|r| r.y == r.x * r.x));
        let csv = std::fs::read_to_string(dir.join("grid.csv")).unwrap();
        assert_eq!(csv.lines().count(), 5, "{csv}");
    }

    #[test]
    fn another_grid_in_the_same_directory_is_refused() {
        let dir = manta_testkit::ScratchDir::new("grid-other");
        let calls = AtomicUsize::new(0);
        run(&dir, "a", &[vec![1.0]], &calls);
        let e = GridStore::<Square>::open(&files(&dir), &"b".to_string(), &["x", "y"], read)
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains("holds a test grid of other parameters"), "{e}");
        std::fs::remove_file(dir.join("meta.json")).unwrap();
        let e = files(&dir).claim(&"a".to_string()).unwrap_err().to_string();
        assert!(e.contains("holds grid.csv without meta.json"), "{e}");
    }
}
