//! Binary STL: an 80-byte header, the triangle count, then per triangle its unit normal and
//! three corners (little-endian `f32`) and a zero attribute word. Units: mm.

use std::path::Path;

use crate::atomic::write_file_atomic;
use crate::OutputError;

/// Writes the triangles (corners counter-clockwise seen from outside) as a binary STL,
/// atomically.
pub fn write_stl(path: &Path, triangles: &[[[f64; 3]; 3]], name: &str) -> Result<(), OutputError> {
    let mut bytes = Vec::with_capacity(84 + 50 * triangles.len());
    let mut header = [b' '; 80];
    for (h, c) in header.iter_mut().zip(name.bytes()) {
        *h = c;
    }
    bytes.extend_from_slice(&header);
    let count = u32::try_from(triangles.len()).map_err(|_| {
        OutputError::Invalid(format!(
            "{} triangles: more than an STL holds",
            triangles.len()
        ))
    })?;
    bytes.extend_from_slice(&count.to_le_bytes());
    for [a, b, c] in triangles {
        let (u, v) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let n = if len > 0.0 {
            n.map(|x| x / len)
        } else {
            [0.0; 3]
        };
        for x in n.iter().chain(a).chain(b).chain(c) {
            bytes.extend_from_slice(&(*x as f32).to_le_bytes());
        }
        bytes.extend_from_slice(&0u16.to_le_bytes());
    }
    write_file_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_triangle_is_134_bytes_with_its_normal() {
        let dir = manta_testkit::ScratchDir::new("stl");
        let path = dir.join("t.stl");
        write_stl(
            &path,
            &[[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]],
            "t",
        )
        .unwrap();
        let b = std::fs::read(&path).unwrap();
        assert_eq!(b.len(), 84 + 50);
        assert_eq!(u32::from_le_bytes([b[80], b[81], b[82], b[83]]), 1);
        let nz = f32::from_le_bytes([b[92], b[93], b[94], b[95]]);
        assert_eq!(nz, 1.0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
