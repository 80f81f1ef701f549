//! manta-output: result files for people and for post-processing tools.
//!
//! * [`write_vtu`] / [`PvdSeries`]: ParaView unstructured grids (VTK XML `.vtu`, ASCII)
//!   of triangle surfaces (and 10-node tetrahedra, [`write_vtu_solid`]) with named point and
//!   cell data, plus `.pvd` collections for time / load series.
//! * [`Table`] / [`CsvAppender`]: CSV tables whose header names carry units
//!   (e.g. `displacement_mm`), written with round-trip exact float formatting.
//! * [`write_plot`] / [`write_map`]: PNG (+ optional SVG) line plots and categorical maps
//!   rendered with an embedded DejaVu Sans font (no system font lookup).
//! * [`to_json_pretty`]: JSON summaries for stdout; non-finite floats become `null`.
//! * [`OutputDir`]: a result directory replaced as a whole (staging directory, lock, commit);
//!   [`ResumableDir`]: a locked directory that resumable sweeps add to; [`DirLock`]: the lock.
//! * [`write_file_atomic`]: one file written whole or not at all; [`shorten`]: user values
//!   cut down for error messages.
//!
//! Units throughout manta: mm, N, MPa, s. Every column name / label should carry its unit.
//!
//! All output is deterministic for the same input. I/O problems never panic: they are
//! reported as [`OutputError`] carrying the offending path. Every file is written to a temp
//! sibling and renamed into place, so no writer leaves a half-written file under its name.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod atomic;
mod lock;
mod output_dir;
mod plot;
mod resume_dir;
mod shorten;
mod stl;
mod table;
mod vtk;

pub(crate) use atomic::replace_with;
pub use atomic::write_file_atomic;
pub use lock::{lock_path, DirLock};
pub use output_dir::{OutputDir, MARKER};
pub use resume_dir::ResumableDir;
pub use shorten::{shorten, shorten_quoted, ECHO_CHARS};
pub use stl::write_stl;

pub use plot::{
    write_map, write_plot, IsoLine, LinePlot, MapCell, MapPlot, Series, SeriesStyle, PALETTE,
    PLOT_SIZE_PX,
};
pub use table::{read_rows, write_rows, CsvAppender, Table};
pub use vtk::{
    write_vtu, write_vtu_solid, PvdSeries, SolidFrame, SurfaceFrame, VTK_QUADRATIC_TETRA,
    VTK_TRIANGLE,
};

/// Errors of this crate. Every file-related variant carries the path involved.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An I/O operation on `path` failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Reading or writing CSV at `path` failed.
    #[error("CSV error on {}: {source}", path.display())]
    Csv { path: PathBuf, source: csv::Error },
    /// An existing CSV file (resume) has a different header than requested.
    #[error("CSV header mismatch in {}: file has {found:?}, expected {expected:?}", path.display())]
    HeaderMismatch {
        path: PathBuf,
        found: Vec<String>,
        expected: Vec<String>,
    },
    /// A row has the wrong number of values.
    #[error("row has {got} values but the table has {expected} columns")]
    RowLength { expected: usize, got: usize },
    /// Input data is inconsistent (array lengths, indices, empty plot, ...).
    #[error("invalid input: {0}")]
    Invalid(String),
    /// Rendering or saving a plot to `path` failed.
    #[error("plot error on {}: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    /// JSON serialization failed.
    #[error("JSON error: {0}")]
    Json(#[from] serde_json::Error),
    /// An output directory cannot be used; `message` says why (and names `path`).
    #[error("{message}")]
    OutDir { path: PathBuf, message: String },
    /// Another running process holds the lock of the output directory `dir`.
    #[error("{} is in use by another manta run ({}; lock file {}): wait for it to finish, \
             or remove the lock file if no such run is active",
        dir.display(),
        pid.map_or("pid unknown".to_string(), |p| format!("pid {p}")),
        lock.display())]
    Locked {
        dir: PathBuf,
        lock: PathBuf,
        pid: Option<u32>,
    },
}

impl OutputError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Deterministic, round-trip exact text form of an `f64`, used in every text file this crate
/// writes (CSV, VTU, PVD).
///
/// Values with `1e-5 <= |v| < 1e15` (and zero) use Rust's `Display` (`0.25`, `-3`, `120.5`);
/// others use Rust's shortest exponent form (`1e-7`, `2.5e20`). Both are the shortest string
/// that parses back to the identical `f64`. Non-finite values print as `NaN`, `inf`, `-inf`
/// (Rust's `str::parse::<f64>` reads them back).
pub fn format_f64(v: f64) -> String {
    let mut s = String::new();
    push_f64(&mut s, v);
    s
}

pub(crate) fn push_f64(buf: &mut String, v: f64) {
    let a = v.abs();
    // `write!` into a String cannot fail.
    if !v.is_finite() || a == 0.0 || (1e-5..1e15).contains(&a) {
        let _ = write!(buf, "{v}");
    } else {
        let _ = write!(buf, "{v:e}");
    }
}

/// Escape text for use inside XML attribute values or text nodes.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// Write `bytes` to `path` atomically (see [`write_file_atomic`]).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_file_atomic(path, bytes)
}

/// Pretty JSON for summaries on stdout.
///
/// Non-finite floats (`NaN`, `±inf`) serialize as JSON `null` (serde_json's behaviour for
/// `f64`), so the output is always valid JSON. If `v` cannot be serialized at all (e.g. a map
/// with non-string keys) this does not panic: it returns `{"error": "<message>"}`; use
/// [`try_to_json_pretty`] to get the error instead.
pub fn to_json_pretty<T: serde::Serialize + ?Sized>(v: &T) -> String {
    match try_to_json_pretty(v) {
        Ok(s) => s,
        Err(e) => serde_json::json!({ "error": e.to_string() }).to_string(),
    }
}

/// Like [`to_json_pretty`] but reports serialization failure.
pub fn try_to_json_pretty<T: serde::Serialize + ?Sized>(v: &T) -> Result<String, OutputError> {
    Ok(serde_json::to_string_pretty(v)?)
}

/// Write `v` as pretty JSON (plus a trailing newline) to `path` (atomically).
pub fn write_json_pretty<T: serde::Serialize + ?Sized>(
    path: &Path,
    v: &T,
) -> Result<(), OutputError> {
    let mut s = try_to_json_pretty(v)?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}

#[cfg(test)]
pub(crate) mod test_util {
    use manta_testkit::ScratchDir;

    /// A fresh, empty directory under the system temp dir, removed when the test is done.
    pub fn temp_dir(tag: &str) -> ScratchDir {
        ScratchDir::new(&format!("output-test-{tag}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_f64_round_trips() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-7,
            6.02e23,
            1e15,
            9.99e14,
            1e-5,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            let s = format_f64(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
        assert_eq!(format_f64(0.25), "0.25");
        assert_eq!(format_f64(-3.0), "-3");
        assert_eq!(format_f64(1e-7), "1e-7");
        assert_eq!(format_f64(2.5e20), "2.5e20");
        assert_eq!(format_f64(f64::NAN), "NaN");
        assert!(format_f64(f64::NAN).parse::<f64>().unwrap().is_nan());
        assert_eq!(format_f64(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn json_non_finite_is_null() {
        #[derive(serde::Serialize)]
        struct S {
            load_n: f64,
            bad_mm: f64,
            worse: Vec<f64>,
        }
        let s = to_json_pretty(&S {
            load_n: 1.5,
            bad_mm: f64::NAN,
            worse: vec![f64::INFINITY, 2.0],
        });
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["load_n"], 1.5);
        assert!(v["bad_mm"].is_null());
        assert!(v["worse"][0].is_null());
        assert_eq!(v["worse"][1], 2.0);
        assert!(s.contains('\n'), "pretty output expected");
    }

    #[test]
    fn json_error_does_not_panic() {
        let mut m = std::collections::BTreeMap::new();
        m.insert(vec![1u8], 1.0);
        let s = to_json_pretty(&m);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert!(v["error"].is_string());
        assert!(try_to_json_pretty(&m).is_err());
    }

    #[test]
    fn io_error_carries_path() {
        let p = Path::new("/nonexistent-dir-manta/x.json");
        let e = write_json_pretty(p, &1.0).unwrap_err();
        assert!(e.to_string().contains("/nonexistent-dir-manta/"), "{e}");
    }
}
