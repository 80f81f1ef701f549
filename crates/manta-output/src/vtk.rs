//! VTK XML unstructured grid (`.vtu`, ASCII) and ParaView collection (`.pvd`) writers.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::{push_f64, write_atomic, xml_escape, OutputError};

/// VTK cell type id of a linear triangle.
pub const VTK_TRIANGLE: u8 = 5;
/// VTK cell type id of a 10-node (quadratic) tetrahedron.
pub const VTK_QUADRATIC_TETRA: u8 = 24;

/// A triangle surface with named data, for ParaView.
///
/// `point_vectors` / `point_scalars` need one entry per node, `cell_scalars` one per triangle.
/// Names should carry units (`displacement_mm`, `thickness_mm`, `von_mises_mpa`).
/// The first point vector / scalar is marked as the active one.
#[derive(Debug, Clone, Default)]
pub struct SurfaceFrame<'a> {
    pub nodes: &'a [[f64; 3]],
    pub triangles: &'a [[usize; 3]],
    pub point_vectors: Vec<(&'a str, &'a [[f64; 3]])>,
    pub point_scalars: Vec<(&'a str, &'a [f64])>,
    pub cell_scalars: Vec<(&'a str, &'a [f64])>,
}

/// A 10-node tetrahedron mesh with named data, for ParaView.
///
/// Node order per tet is VTK's `VTK_QUADRATIC_TETRA` (24) order: corners 0..3, then the
/// mid-edge nodes of edges (0,1), (1,2), (0,2), (0,3), (1,3), (2,3).
#[derive(Debug, Clone, Default)]
pub struct SolidFrame<'a> {
    pub nodes: &'a [[f64; 3]],
    pub tets: &'a [[usize; 10]],
    pub point_vectors: Vec<(&'a str, &'a [[f64; 3]])>,
    pub point_scalars: Vec<(&'a str, &'a [f64])>,
    pub cell_scalars: Vec<(&'a str, &'a [f64])>,
}

struct Grid<'a, 'b, C: AsRef<[usize]>> {
    nodes: &'a [[f64; 3]],
    cells: &'a [C],
    cell_type: u8,
    point_vectors: &'b [(&'a str, &'a [[f64; 3]])],
    point_scalars: &'b [(&'a str, &'a [f64])],
    cell_scalars: &'b [(&'a str, &'a [f64])],
}

/// Write a triangle surface as an ASCII VTK XML unstructured grid (`.vtu`).
///
/// Fails with [`OutputError::Invalid`] on inconsistent array lengths or out-of-range node
/// indices, and with [`OutputError::Io`] if the file cannot be written. The file is written
/// atomically (temp file + rename). Floats use [`crate::format_f64`]; non-finite values are
/// written as `NaN` / `inf` / `-inf`.
pub fn write_vtu(path: &Path, frame: &SurfaceFrame) -> Result<(), OutputError> {
    let text = render_surface(frame)?;
    write_atomic(path, text.as_bytes())
}

/// Write a 10-node tetrahedron mesh as an ASCII `.vtu` (cell type 24). See [`write_vtu`].
pub fn write_vtu_solid(path: &Path, frame: &SolidFrame) -> Result<(), OutputError> {
    let text = render_solid(frame)?;
    write_atomic(path, text.as_bytes())
}

pub(crate) fn render_surface(frame: &SurfaceFrame) -> Result<String, OutputError> {
    render(&Grid {
        nodes: frame.nodes,
        cells: frame.triangles,
        cell_type: VTK_TRIANGLE,
        point_vectors: &frame.point_vectors,
        point_scalars: &frame.point_scalars,
        cell_scalars: &frame.cell_scalars,
    })
}

pub(crate) fn render_solid(frame: &SolidFrame) -> Result<String, OutputError> {
    render(&Grid {
        nodes: frame.nodes,
        cells: frame.tets,
        cell_type: VTK_QUADRATIC_TETRA,
        point_vectors: &frame.point_vectors,
        point_scalars: &frame.point_scalars,
        cell_scalars: &frame.cell_scalars,
    })
}

fn check_len(kind: &str, name: &str, got: usize, expected: usize) -> Result<(), OutputError> {
    if got != expected {
        return Err(OutputError::Invalid(format!(
            "{kind} '{name}' has {got} entries, expected {expected}"
        )));
    }
    Ok(())
}

fn render<C: AsRef<[usize]>>(g: &Grid<C>) -> Result<String, OutputError> {
    let np = g.nodes.len();
    let nc = g.cells.len();
    for (name, v) in g.point_vectors {
        check_len("point vector", name, v.len(), np)?;
    }
    for (name, v) in g.point_scalars {
        check_len("point scalar", name, v.len(), np)?;
    }
    for (name, v) in g.cell_scalars {
        check_len("cell scalar", name, v.len(), nc)?;
    }
    for (i, c) in g.cells.iter().enumerate() {
        if let Some(&bad) = c.as_ref().iter().find(|&&n| n >= np) {
            return Err(OutputError::Invalid(format!(
                "cell {i} references node {bad}, but there are only {np} nodes"
            )));
        }
    }

    let mut s = String::with_capacity(64 * (np + nc) + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">"
    );

    // Point data.
    s.push_str("      <PointData");
    if let Some((name, _)) = g.point_scalars.first() {
        let _ = write!(s, " Scalars=\"{}\"", xml_escape(name));
    }
    if let Some((name, _)) = g.point_vectors.first() {
        let _ = write!(s, " Vectors=\"{}\"", xml_escape(name));
    }
    s.push_str(">\n");
    for (name, v) in g.point_vectors {
        push_vec3_array(&mut s, Some(name), v);
    }
    for (name, v) in g.point_scalars {
        push_scalar_array(&mut s, name, v);
    }
    s.push_str("      </PointData>\n");

    // Cell data.
    s.push_str("      <CellData");
    if let Some((name, _)) = g.cell_scalars.first() {
        let _ = write!(s, " Scalars=\"{}\"", xml_escape(name));
    }
    s.push_str(">\n");
    for (name, v) in g.cell_scalars {
        push_scalar_array(&mut s, name, v);
    }
    s.push_str("      </CellData>\n");

    // Geometry.
    s.push_str("      <Points>\n");
    push_vec3_array(&mut s, None, g.nodes);
    s.push_str("      </Points>\n");

    // Topology.
    s.push_str("      <Cells>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for c in g.cells {
        s.push_str("         ");
        for n in c.as_ref() {
            let _ = write!(s, " {n}");
        }
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    let mut off = 0usize;
    for chunk in g.cells.chunks(10) {
        s.push_str("         ");
        for c in chunk {
            off += c.as_ref().len();
            let _ = write!(s, " {off}");
        }
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for chunk in g.cells.chunks(20) {
        s.push_str("         ");
        for _ in chunk {
            let _ = write!(s, " {}", g.cell_type);
        }
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
    s.push_str("      </Cells>\n");
    s.push_str("    </Piece>\n");
    s.push_str("  </UnstructuredGrid>\n");
    s.push_str("</VTKFile>\n");
    Ok(s)
}

fn push_vec3_array(s: &mut String, name: Option<&str>, v: &[[f64; 3]]) {
    s.push_str("        <DataArray type=\"Float64\"");
    if let Some(name) = name {
        let _ = write!(s, " Name=\"{}\"", xml_escape(name));
    }
    s.push_str(" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in v {
        s.push_str("         ");
        for x in p {
            s.push(' ');
            push_f64(s, *x);
        }
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
}

fn push_scalar_array(s: &mut String, name: &str, v: &[f64]) {
    let _ = writeln!(
        s,
        "        <DataArray type=\"Float64\" Name=\"{}\" format=\"ascii\">",
        xml_escape(name)
    );
    for chunk in v.chunks(6) {
        s.push_str("         ");
        for x in chunk {
            s.push(' ');
            push_f64(s, *x);
        }
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
}

/// A time / load series for ParaView: `DIR/NAME_0000.vtu`, `DIR/NAME_0001.vtu`, ... plus
/// `DIR/NAME.pvd` listing them with their `timestep` values.
///
/// The `.pvd` is (atomically) rewritten by [`PvdSeries::new`] (empty collection) and by every
/// [`PvdSeries::add`], so a killed run leaves a valid `.pvd` of the frames written so far.
/// Timesteps should be strictly increasing for ParaView's time slider; this is not enforced
/// (they are written in the order added).
#[derive(Debug)]
pub struct PvdSeries {
    dir: PathBuf,
    name: String,
    entries: Vec<(f64, String)>,
}

impl PvdSeries {
    /// Create `dir` (if needed) and an empty `dir/name.pvd`. `name` must be a plain file stem
    /// (non-empty, no path separators).
    pub fn new(dir: &Path, name: &str) -> Result<Self, OutputError> {
        if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
            return Err(OutputError::Invalid(format!(
                "PVD series name must be a plain file stem, got '{name}'"
            )));
        }
        std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
        let series = PvdSeries {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            entries: Vec::new(),
        };
        series.write_pvd()?;
        Ok(series)
    }

    /// Path of the `.pvd` file.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.name))
    }

    /// Number of frames written so far.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if no frame has been written yet.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Write the next surface frame (`NAME_NNNN.vtu`) and rewrite the `.pvd`.
    pub fn add(&mut self, time: f64, frame: &SurfaceFrame) -> Result<(), OutputError> {
        let text = render_surface(frame)?;
        self.add_text(time, &text)
    }

    /// Write the next solid (10-node tet) frame and rewrite the `.pvd`.
    pub fn add_solid(&mut self, time: f64, frame: &SolidFrame) -> Result<(), OutputError> {
        let text = render_solid(frame)?;
        self.add_text(time, &text)
    }

    fn add_text(&mut self, time: f64, text: &str) -> Result<(), OutputError> {
        if !time.is_finite() {
            return Err(OutputError::Invalid(format!(
                "PVD timestep must be finite, got {time}"
            )));
        }
        let file = format!("{}_{:04}.vtu", self.name, self.entries.len());
        write_atomic(&self.dir.join(&file), text.as_bytes())?;
        self.entries.push((time, file));
        self.write_pvd()
    }

    /// Rewrite the `.pvd` one last time and return its path.
    pub fn finish(self) -> Result<PathBuf, OutputError> {
        self.write_pvd()?;
        Ok(self.pvd_path())
    }

    fn write_pvd(&self) -> Result<(), OutputError> {
        let mut s = String::new();
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
        s.push_str("  <Collection>\n");
        for (t, file) in &self.entries {
            s.push_str("    <DataSet timestep=\"");
            push_f64(&mut s, *t);
            let _ = writeln!(
                s,
                "\" group=\"\" part=\"0\" file=\"{}\"/>",
                xml_escape(file)
            );
        }
        s.push_str("  </Collection>\n");
        s.push_str("</VTKFile>\n");
        write_atomic(&self.pvd_path(), s.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::temp_dir;

    const NODES: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.25],
    ];
    const TRIS: [[usize; 3]; 2] = [[0, 1, 2], [0, 2, 3]];
    const DISP: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 1e-7],
        [0.1, 0.2, 0.0],
        [0.0, 0.2, -0.5],
    ];
    const THICK: [f64; 4] = [1.0, 1.0, 1.5, 2.0];
    const STRESS: [f64; 2] = [0.125, 3.5];

    fn frame() -> SurfaceFrame<'static> {
        SurfaceFrame {
            nodes: &NODES,
            triangles: &TRIS,
            point_vectors: vec![("displacement_mm", &DISP)],
            point_scalars: vec![("thickness_mm", &THICK)],
            cell_scalars: vec![("von_mises_mpa", &STRESS)],
        }
    }

    /// Whitespace-separated contents of the `<DataArray ... Name="name" ...>` element.
    fn array_tokens(xml: &str, name: &str) -> Vec<String> {
        let key = format!("Name=\"{name}\"");
        let start = xml.find(&key).unwrap_or_else(|| panic!("no array {name}"));
        let open_end = start + xml[start..].find('>').unwrap() + 1;
        let close = open_end + xml[open_end..].find("</DataArray>").unwrap();
        xml[open_end..close]
            .split_whitespace()
            .map(str::to_string)
            .collect()
    }

    #[test]
    fn vtu_round_trip_sanity() {
        let dir = temp_dir("vtu");
        let p1 = dir.join("a.vtu");
        let p2 = dir.join("b.vtu");
        write_vtu(&p1, &frame()).unwrap();
        write_vtu(&p2, &frame()).unwrap();
        let b1 = std::fs::read(&p1).unwrap();
        let b2 = std::fs::read(&p2).unwrap();
        assert_eq!(b1, b2, "output must be deterministic");
        let xml = String::from_utf8(b1).unwrap();

        assert_eq!(
            xml.matches("<Piece NumberOfPoints=\"4\" NumberOfCells=\"2\">")
                .count(),
            1
        );
        assert!(xml.starts_with("<?xml"));
        assert!(xml.contains("type=\"UnstructuredGrid\""));
        assert_eq!(
            array_tokens(&xml, "connectivity"),
            ["0", "1", "2", "0", "2", "3"]
        );
        assert_eq!(array_tokens(&xml, "offsets"), ["3", "6"]);
        assert_eq!(array_tokens(&xml, "types"), ["5", "5"]);
        let disp: Vec<f64> = array_tokens(&xml, "displacement_mm")
            .iter()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(disp, DISP.iter().flatten().copied().collect::<Vec<_>>());
        assert_eq!(array_tokens(&xml, "thickness_mm"), ["1", "1", "1.5", "2"]);
        assert_eq!(array_tokens(&xml, "von_mises_mpa"), ["0.125", "3.5"]);
        assert!(xml.contains("Vectors=\"displacement_mm\""));
        assert!(xml.contains("NumberOfComponents=\"3\""));
        // Balanced elements.
        for tag in [
            "VTKFile",
            "UnstructuredGrid",
            "Piece",
            "PointData",
            "CellData",
            "Points",
        ] {
            assert_eq!(
                xml.matches(&format!("<{tag}")).count(),
                xml.matches(&format!("</{tag}>")).count(),
                "{tag}"
            );
        }
        assert_eq!(
            xml.matches("<DataArray").count(),
            xml.matches("</DataArray>").count()
        );
        // No temp file left behind.
        assert!(!dir.join("a.vtu.tmp").exists());
    }

    #[test]
    fn vtu_rejects_bad_input() {
        let dir = temp_dir("vtu-bad");
        let short = [1.0, 2.0];
        let mut f = frame();
        f.point_scalars = vec![("thickness_mm", &short)];
        let e = write_vtu(&dir.join("x.vtu"), &f).unwrap_err();
        assert!(matches!(e, OutputError::Invalid(_)), "{e}");
        let bad_tris = [[0, 1, 4]];
        let f = SurfaceFrame {
            nodes: &NODES,
            triangles: &bad_tris,
            ..Default::default()
        };
        assert!(matches!(
            write_vtu(&dir.join("y.vtu"), &f),
            Err(OutputError::Invalid(_))
        ));
        // I/O error carries the path, no panic.
        let missing = dir.join("no/such/dir/z.vtu");
        let e = write_vtu(&missing, &frame()).unwrap_err();
        assert!(matches!(e, OutputError::Io { .. }));
        assert!(e.to_string().contains("no/such/dir"), "{e}");
    }

    #[test]
    fn vtu_solid_quadratic_tetra() {
        let nodes: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 0.0, 0.0]).collect();
        let tets = [[0, 1, 2, 3, 4, 5, 6, 7, 8, 9]];
        let temp: Vec<f64> = (0..10).map(|i| i as f64 * 0.5).collect();
        let f = SolidFrame {
            nodes: &nodes,
            tets: &tets,
            point_scalars: vec![("temperature_c", &temp)],
            ..Default::default()
        };
        let xml = render_solid(&f).unwrap();
        assert!(xml.contains("<Piece NumberOfPoints=\"10\" NumberOfCells=\"1\">"));
        assert_eq!(array_tokens(&xml, "types"), ["24"]);
        assert_eq!(array_tokens(&xml, "offsets"), ["10"]);
        assert_eq!(array_tokens(&xml, "connectivity").len(), 10);
    }

    fn pvd_datasets(pvd: &str) -> Vec<(String, String)> {
        pvd.lines()
            .filter(|l| l.trim_start().starts_with("<DataSet"))
            .map(|l| {
                let attr = |k: &str| {
                    let key = format!("{k}=\"");
                    let i = l.find(&key).unwrap() + key.len();
                    l[i..i + l[i..].find('"').unwrap()].to_string()
                };
                (attr("timestep"), attr("file"))
            })
            .collect()
    }

    #[test]
    fn pvd_series_valid_after_each_add() {
        let base = temp_dir("pvd");
        let dir = base.join("nested");
        let mut s = PvdSeries::new(&dir, "inflate").unwrap();
        let pvd_path = dir.join("inflate.pvd");
        let empty = std::fs::read_to_string(&pvd_path).unwrap();
        assert!(empty.contains("<Collection>") && empty.contains("</VTKFile>"));
        assert!(pvd_datasets(&empty).is_empty());

        s.add(0.0, &frame()).unwrap();
        s.add(0.5, &frame()).unwrap();
        // Without finish: valid collection of 2 frames.
        let pvd = std::fs::read_to_string(&pvd_path).unwrap();
        assert!(pvd.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""));
        assert!(pvd.trim_end().ends_with("</VTKFile>"));
        assert_eq!(
            pvd_datasets(&pvd),
            [
                ("0".to_string(), "inflate_0000.vtu".to_string()),
                ("0.5".to_string(), "inflate_0001.vtu".to_string())
            ]
        );
        assert_eq!(pvd.matches("<Collection>").count(), 1);
        assert_eq!(pvd.matches("</Collection>").count(), 1);

        s.add(1.25e-6, &frame()).unwrap();
        assert_eq!(s.len(), 3);
        let path = s.finish().unwrap();
        assert_eq!(path, pvd_path);
        let pvd = std::fs::read_to_string(&path).unwrap();
        let ds = pvd_datasets(&pvd);
        assert_eq!(ds.len(), 3);
        assert_eq!(
            ds[2],
            ("1.25e-6".to_string(), "inflate_0002.vtu".to_string())
        );
        for (_, f) in &ds {
            let v = std::fs::read_to_string(dir.join(f)).unwrap();
            assert!(v.contains("NumberOfCells=\"2\""));
        }
        assert!(PvdSeries::new(&dir, "a/b").is_err());
    }

    #[test]
    fn pvd_rejects_nan_time() {
        let dir = temp_dir("pvd-nan");
        let mut s = PvdSeries::new(&dir, "x").unwrap();
        assert!(s.add(f64::NAN, &frame()).is_err());
        assert!(s.is_empty());
    }
}
