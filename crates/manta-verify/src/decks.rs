//! Verification shell problems (see the crate doc) as ABAQUS/CalculiX input decks, on the
//! same meshes the verification runs build, so `manta solve` on the deck must reproduce `manta verify`.
//!
//! Problem 1 (Scordelis–Lo, linear, self-weight as `*DLOAD GRAV`) and problem 5 (cantilever end
//! shear, NLGEOM, tip forces as `*CLOAD`). Problem 4 (follower end moment) has no deck form: its
//! moment acts through rotational DOFs that the rotation-free element does not have.

use std::fmt::Write as _;

use manta_mesh::TriMesh;

use crate::{meshes, VerifyError};

/// Shortest round-trip form when it fits CalculiX's 20-character fields, else 13 digits.
fn field(v: f64) -> String {
    let s = format!("{v:?}");
    if s.len() <= 20 {
        s
    } else {
        format!("{v:.12e}")
    }
}

fn nodes_and_elements(out: &mut String, mesh: &TriMesh) {
    out.push_str("*NODE, NSET=NALL\n");
    for (k, p) in mesh.nodes.iter().enumerate() {
        let _ = writeln!(
            out,
            "{}, {}, {}, {}",
            k + 1,
            field(p[0]),
            field(p[1]),
            field(p[2])
        );
    }
    out.push_str("*ELEMENT, TYPE=S3, ELSET=EALL\n");
    for (k, t) in mesh.triangles.iter().enumerate() {
        let _ = writeln!(out, "{}, {}, {}, {}", k + 1, t[0] + 1, t[1] + 1, t[2] + 1);
    }
}

fn nset(out: &mut String, name: &str, nodes: &[usize]) {
    let _ = writeln!(out, "*NSET, NSET={name}");
    for chunk in nodes.chunks(16) {
        let ids: Vec<String> = chunk.iter().map(|n| (n + 1).to_string()).collect();
        let _ = writeln!(out, "{}", ids.join(", "));
    }
}

/// Problem 1 deck for element size `h`; prints U of node set `TIP` (the free-edge midside node).
pub fn scordelis_lo(h: f64) -> Result<String, VerifyError> {
    let (r, l, t) = (25.0, 50.0, 0.25);
    let phi_max = 40f64.to_radians();
    let flat = meshes::rectangle(r * phi_max, l / 2.0, |_| h).map_err(|e| VerifyError::Mesh {
        problem: "1".into(),
        source: e,
    })?;
    let mesh = meshes::roll_onto_cylinder(&flat, r);
    let tip = mesh.nearest_node([r * phi_max.sin(), l / 2.0, r * phi_max.cos()]);
    let tol = 1e-9;
    let mut out =
        String::from("*HEADING\nBENCHMARKS.md problem 1: Scordelis-Lo roof, quarter model\n");
    nodes_and_elements(&mut out, &mesh);
    nset(
        &mut out,
        "DIAPHRAGM",
        &mesh.nodes_where(|p| p[1].abs() < tol),
    );
    nset(
        &mut out,
        "SYM_Y",
        &mesh.nodes_where(|p| (p[1] - l / 2.0).abs() < tol),
    );
    nset(&mut out, "SYM_X", &mesh.nodes_where(|p| p[0].abs() < tol));
    nset(&mut out, "TIP", &[tip]);
    // self-weight 90 per unit area = density * t * g with g = 1
    let _ = write!(
        out,
        "*MATERIAL, NAME=ROOF\n*ELASTIC\n4.32e8, 0.0\n*DENSITY\n{:?}\n*SHELL SECTION, ELSET=EALL, MATERIAL=ROOF\n{t:?}\n\
*BOUNDARY\nDIAPHRAGM, 1, 1\nDIAPHRAGM, 3, 3\nSYM_Y, YSYMM\nSYM_X, XSYMM\n\
*STEP\n*STATIC\n1., 1.\n*DLOAD\nEALL, GRAV, 1., 0., 0., -1.\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n",
        90.0 / t
    );
    Ok(out)
}

/// Problem 5 deck for element size `h`: clamped strip, tip shear ramped to 4 in increments of
/// 0.05; prints U of node set `TIP` (the tip edge).
pub fn cantilever_end_shear(h: f64) -> Result<String, VerifyError> {
    let length = 10.0;
    let width = 1.0;
    let mesh = meshes::rectangle(length, width, |_| h).map_err(|e| VerifyError::Mesh {
        problem: "5".into(),
        source: e,
    })?;
    let mut out = String::from("*HEADING\nBENCHMARKS.md problem 5: cantilever end shear\n");
    nodes_and_elements(&mut out, &mesh);
    nset(&mut out, "ROOT", &mesh.nodes_where(|p| p[0].abs() < 1e-9));
    let mut tip = mesh.nodes_where(|p| (p[0] - length).abs() < 1e-9);
    tip.sort_by(|&a, &b| mesh.nodes[a][1].total_cmp(&mesh.nodes[b][1]));
    nset(&mut out, "TIP", &tip);
    out.push_str("*MATERIAL, NAME=STRIP\n*ELASTIC\n1.2e6, 0.0\n*SHELL SECTION, ELSET=EALL, MATERIAL=STRIP\n0.1\n*BOUNDARY\nROOT, ENCASTRE\n*STEP, NLGEOM, INC=100\n*STATIC, DIRECT\n0.05, 1.\n*CLOAD\n");
    let ys: Vec<f64> = tip.iter().map(|&n| mesh.nodes[n][1]).collect();
    for (k, &node) in tip.iter().enumerate() {
        let left = if k > 0 {
            0.5 * (ys[k] - ys[k - 1])
        } else {
            0.0
        };
        let right = if k + 1 < ys.len() {
            0.5 * (ys[k + 1] - ys[k])
        } else {
            0.0
        };
        let _ = writeln!(out, "{}, 3, {:?}", node + 1, 4.0 * (left + right) / width);
    }
    out.push_str("*NODE PRINT, NSET=TIP\nU\n*END STEP\n");
    Ok(out)
}
