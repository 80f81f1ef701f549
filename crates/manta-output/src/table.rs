//! CSV tables with unit-carrying column names.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use crate::{format_f64, write_atomic, OutputError};

/// A CSV table of floats. Column names carry their unit (`pressure_mpa`, `tip_z_mm`).
///
/// Values are written with [`format_f64`] (shortest round-trip exact form; `NaN`, `inf`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table with the given header.
    pub fn new(columns: &[&str]) -> Self {
        Table {
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row; it must have exactly one value per column.
    pub fn push(&mut self, row: Vec<f64>) -> Result<(), OutputError> {
        if row.len() != self.columns.len() {
            return Err(OutputError::RowLength {
                expected: self.columns.len(),
                got: row.len(),
            });
        }
        self.rows.push(row);
        Ok(())
    }

    /// The values of column `name`, if present.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// Render as CSV text (header line, then one line per row, `\n` line ends).
    pub fn to_csv_string(&self) -> Result<String, OutputError> {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        let csv_err = |source| OutputError::Csv {
            path: PathBuf::from("<memory>"),
            source,
        };
        w.write_record(&self.columns).map_err(csv_err)?;
        for row in &self.rows {
            w.write_record(row.iter().map(|v| format_f64(*v)))
                .map_err(csv_err)?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| OutputError::Invalid(e.to_string()))?;
        String::from_utf8(bytes).map_err(|e| OutputError::Invalid(e.to_string()))
    }

    /// Write the table to `path` (atomically: temp file + rename).
    pub fn write_csv(&self, path: &Path) -> Result<(), OutputError> {
        let text = self.to_csv_string()?;
        write_atomic(path, text.as_bytes())
    }

    /// Read a CSV of floats written by [`Table::write_csv`] (or any CSV with a header row and
    /// numeric cells).
    pub fn read_csv(path: &Path) -> Result<Self, OutputError> {
        let csv_err = |source| OutputError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut r = csv::Reader::from_path(path).map_err(csv_err)?;
        let columns = r
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for (i, rec) in r.records().enumerate() {
            let rec = rec.map_err(csv_err)?;
            let row = rec
                .iter()
                .map(|f| {
                    f.trim().parse::<f64>().map_err(|_| {
                        OutputError::Invalid(format!(
                            "{}: data row {}: '{f}' is not a number",
                            path.display(),
                            i + 1
                        ))
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            rows.push(row);
        }
        Ok(Table { columns, rows })
    }
}

/// The data rows of a CSV written by [`CsvAppender`] (as strings), after checking that its
/// header is `columns`; a trailing partial line (a row cut off by a kill) is left out.
pub fn read_rows(path: &Path, columns: &[&str]) -> Result<Vec<Vec<String>>, OutputError> {
    let bytes = std::fs::read(path).map_err(|e| OutputError::io(path, e))?;
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    rows_under_header(path, &bytes[..complete], columns)
}

/// The data rows of the CSV text `bytes` (of the file `path`), whose header must be `columns`.
fn rows_under_header(
    path: &Path,
    bytes: &[u8],
    columns: &[&str],
) -> Result<Vec<Vec<String>>, OutputError> {
    let csv_err = |source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(bytes);
    let found: Vec<String> = r
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(str::to_string)
        .collect();
    if found != columns {
        return Err(OutputError::HeaderMismatch {
            path: path.to_path_buf(),
            found,
            expected: columns.iter().map(|c| c.to_string()).collect(),
        });
    }
    r.records()
        .map(|rec| Ok(rec.map_err(csv_err)?.iter().map(str::to_string).collect()))
        .collect()
}

/// Writes string rows under `columns` as one CSV, atomically (quoted where a field needs it).
pub fn write_rows(path: &Path, columns: &[&str], rows: &[Vec<String>]) -> Result<(), OutputError> {
    let csv_err = |source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.write_record(columns).map_err(csv_err)?;
    for row in rows {
        w.write_record(row).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| OutputError::Invalid(format!("{}: {e}", path.display())))?;
    write_atomic(path, &bytes)
}

/// Append-as-you-go CSV: the header is written once and every row is flushed to the OS
/// immediately, so a killed long run keeps all finished rows.
///
/// [`CsvAppender::create_or_resume`] reopens an existing file, checks its header and returns
/// the rows already present (for resuming a sweep). A trailing partial line (a row cut off by
/// a kill mid-write) is truncated away before appending.
#[derive(Debug)]
pub struct CsvAppender {
    path: PathBuf,
    n_columns: usize,
    writer: csv::Writer<File>,
}

impl CsvAppender {
    /// Create `path` with the given header, or, if it already exists and is non-empty, resume
    /// it: the header must equal `columns` ([`OutputError::HeaderMismatch`] otherwise) and the
    /// existing data rows are returned as strings (all rows have `columns.len()` fields).
    pub fn create_or_resume(
        path: &Path,
        columns: &[&str],
    ) -> Result<(Self, Vec<Vec<String>>), OutputError> {
        let io_err = |e| OutputError::io(path, e);
        let csv_err = |source| OutputError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io_err)?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io_err)?;

        // Drop a trailing partial line (killed mid-write).
        let complete = match bytes.iter().rposition(|&b| b == b'\n') {
            Some(i) => i + 1,
            None => 0,
        };
        if complete < bytes.len() {
            file.set_len(complete as u64).map_err(io_err)?;
            bytes.truncate(complete);
        }
        file.seek(SeekFrom::End(0)).map_err(io_err)?;

        let fresh = bytes.is_empty();
        let existing = if fresh {
            Vec::new()
        } else {
            rows_under_header(path, &bytes, columns)?
        };

        let writer = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(file);
        let mut app = CsvAppender {
            path: path.to_path_buf(),
            n_columns: columns.len(),
            writer,
        };
        if fresh {
            app.writer.write_record(columns).map_err(csv_err)?;
            app.writer.flush().map_err(io_err)?;
        }
        Ok((app, existing))
    }

    /// Path of the file being appended to.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append one row (exactly one field per column) and flush it.
    pub fn append(&mut self, row: &[String]) -> Result<(), OutputError> {
        if row.len() != self.n_columns {
            return Err(OutputError::RowLength {
                expected: self.n_columns,
                got: row.len(),
            });
        }
        self.writer
            .write_record(row)
            .map_err(|source| OutputError::Csv {
                path: self.path.clone(),
                source,
            })?;
        self.writer
            .flush()
            .map_err(|e| OutputError::io(&self.path, e))
    }

    /// Convenience: append a row of floats formatted with [`format_f64`].
    pub fn append_f64(&mut self, row: &[f64]) -> Result<(), OutputError> {
        let row: Vec<String> = row.iter().map(|v| format_f64(*v)).collect();
        self.append(&row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::temp_dir;

    #[test]
    fn table_csv_header_rows_and_exact_floats() {
        let dir = temp_dir("csv");
        let mut t = Table::new(&["pressure_mpa", "tip_z_mm"]);
        t.push(vec![0.0, 0.1 + 0.2]).unwrap();
        t.push(vec![1.0 / 3.0, -2.5e-7]).unwrap();
        t.push(vec![f64::NAN, 1e300]).unwrap();
        assert!(matches!(
            t.push(vec![1.0]),
            Err(OutputError::RowLength {
                expected: 2,
                got: 1
            })
        ));
        let p = dir.join("t.csv");
        t.write_csv(&p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0], "pressure_mpa,tip_z_mm");
        assert_eq!(lines[1], "0,0.30000000000000004");
        assert_eq!(lines[2], "0.3333333333333333,-2.5e-7");
        assert_eq!(lines[3], "NaN,1e300");
        // Deterministic.
        let p2 = dir.join("t2.csv");
        t.write_csv(&p2).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&p2).unwrap());
        // Round trip exact.
        let back = Table::read_csv(&p).unwrap();
        assert_eq!(back.columns, t.columns);
        assert_eq!(back.rows.len(), 3);
        for (a, b) in back.rows.iter().flatten().zip(t.rows.iter().flatten()) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
        assert_eq!(t.column("tip_z_mm").unwrap()[1], -2.5e-7);
        assert!(t.column("nope").is_none());
        // I/O error with path.
        let e = t.write_csv(&dir.join("missing/t.csv")).unwrap_err();
        assert!(e.to_string().contains("missing"), "{e}");
    }

    #[test]
    fn appender_creates_and_resumes() {
        let dir = temp_dir("append");
        let p = dir.join("sweep.csv");
        let cols = ["case", "pressure_mpa", "tip_z_mm"];
        {
            let (mut a, existing) = CsvAppender::create_or_resume(&p, &cols).unwrap();
            assert!(existing.is_empty());
            a.append(&["a".into(), "0.1".into(), "1.5".into()]).unwrap();
            // Visible on disk immediately (flushed), before drop.
            let text = std::fs::read_to_string(&p).unwrap();
            assert_eq!(text, "case,pressure_mpa,tip_z_mm\na,0.1,1.5\n");
            a.append(&["b, with comma".into(), "0.2".into(), "3".into()])
                .unwrap();
            assert!(a.append(&["short".into()]).is_err());
        }
        // Simulate a kill mid-row.
        {
            use std::io::Write;
            let mut f = OpenOptions::new().append(true).open(&p).unwrap();
            f.write_all(b"c,0.3").unwrap();
        }
        let (mut a, existing) = CsvAppender::create_or_resume(&p, &cols).unwrap();
        assert_eq!(
            existing,
            vec![
                vec!["a".to_string(), "0.1".into(), "1.5".into()],
                vec!["b, with comma".to_string(), "0.2".into(), "3".into()],
            ]
        );
        a.append_f64(&[3.0, 0.3, f64::INFINITY]).unwrap();
        drop(a);
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(
            text,
            "case,pressure_mpa,tip_z_mm\na,0.1,1.5\n\"b, with comma\",0.2,3\n3,0.3,inf\n"
        );
        assert_eq!(text.matches("case,").count(), 1, "header written once");

        // Header mismatch is an error, not a silent append.
        let e = CsvAppender::create_or_resume(&p, &["x_mm"]).unwrap_err();
        assert!(matches!(e, OutputError::HeaderMismatch { .. }), "{e}");
        // Missing directory: I/O error with path.
        let e = CsvAppender::create_or_resume(&dir.join("nope/x.csv"), &cols).unwrap_err();
        assert!(e.to_string().contains("nope"), "{e}");
    }
}
