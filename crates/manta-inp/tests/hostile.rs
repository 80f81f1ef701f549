//! Hostile decks: each test is a defect of the deck reader found by a hostile-input run (a
//! silently wrong answer, an unbounded allocation, a panic, a missing warning). User input must
//! give an error naming the file, the line, the keyword or id and the value, never a panic or
//! a wrong answer.

use manta_inp::{parse_file, parse_str, run::run_deck};
use manta_testkit::ScratchDir;

/// 3 x 3 nodes on [0, 2]^2, 8 S3 triangles in ELSET PLATE, clamped at x = 0, a tip load.
/// Lines: 1 *HEADING, 2 title, 3 *NODE, 4-12 nodes 1-9, 13 *ELEMENT, 14-21 elements 1-8,
/// 22 *NSET ROOT, 23 ids, 24 *NSET TIP, 25 ids, 26 *MATERIAL, 27 *ELASTIC, 28 E nu,
/// 29 *DENSITY, 30 rho, 31 *SHELL SECTION, 32 t, 33 *BOUNDARY, 34 ROOT, ENCASTRE, 35 *STEP ...
fn plate() -> String {
    let mut s = String::from("*HEADING\nhostile plate\n*NODE, NSET=ALL\n");
    for j in 0..3 {
        for i in 0..3 {
            s.push_str(&format!("{}, {}., {}., 0.\n", 1 + i + 3 * j, i, j));
        }
    }
    s.push_str("*ELEMENT, TYPE=S3, ELSET=PLATE\n");
    let mut e = 0;
    for j in 0..2 {
        for i in 0..2 {
            let a = 1 + i + 3 * j;
            e += 1;
            s.push_str(&format!("{e}, {}, {}, {}\n", a, a + 1, a + 4));
            e += 1;
            s.push_str(&format!("{e}, {}, {}, {}\n", a, a + 4, a + 3));
        }
    }
    s.push_str("*NSET, NSET=ROOT\n1, 4, 7\n*NSET, NSET=TIP\n3, 6, 9\n");
    s.push_str("*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*DENSITY\n1e-9\n");
    s.push_str("*SHELL SECTION, ELSET=PLATE, MATERIAL=M\n0.1\n*BOUNDARY\nROOT, ENCASTRE\n");
    s.push_str(
        "*STEP\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, -1e-4\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n",
    );
    s
}

fn err_of(text: &str, name: &str) -> String {
    let e = match parse_str(text, name) {
        Err(e) => e.to_string(),
        Ok(deck) => match run_deck(&deck) {
            Err(e) => e.to_string(),
            Ok(r) => panic!("{name}: accepted, steps {:?}", r.steps),
        },
    };
    println!("{e}");
    e
}

#[test]
fn the_plate_runs() {
    let res = run_deck(&parse_str(&plate(), "plate.inp").unwrap()).unwrap();
    assert!(res.completed(), "{:?}", res.steps);
}

// ---- 1. silent wrong answers ------------------------------------------------------------

#[test]
fn second_material_with_the_same_name_is_an_error() {
    let text = plate().replace(
        "*SHELL SECTION",
        "*MATERIAL, NAME=m\n*ELASTIC\n10000., 0.3\n*SHELL SECTION",
    );
    let e = err_of(&text, "mat.inp");
    assert!(
        e.contains("mat.inp:31: *MATERIAL") && e.contains("NAME=M") && e.contains("mat.inp:26"),
        "{e}"
    );
}

#[test]
fn second_shell_section_on_the_same_elements_is_an_error() {
    // the same ELSET, and an overlapping one
    let text = plate().replace(
        "*BOUNDARY\nROOT",
        "*SHELL SECTION, ELSET=PLATE, MATERIAL=M\n0.2\n*BOUNDARY\nROOT",
    );
    let e = err_of(&text, "sec.inp");
    assert!(
        e.contains("sec.inp:33: *SHELL SECTION")
            && e.contains("ELSET=PLATE")
            && e.contains("sec.inp:31"),
        "{e}"
    );
    let text = plate().replace(
        "*BOUNDARY\nROOT",
        "*ELSET, ELSET=ONE\n5\n*SHELL SECTION, ELSET=ONE, MATERIAL=M\n0.2\n*BOUNDARY\nROOT",
    );
    let e = err_of(&text, "sec.inp");
    assert!(
        e.contains("sec.inp:35: *SHELL SECTION")
            && e.contains("element 5")
            && e.contains("sec.inp:31"),
        "{e}"
    );
}

/// One C3D10 (unit corner tetrahedron, node `k + 1` = local node k) on three pinned corners
/// with a load on the fourth; `mid(k)` may move mid-edge node `k` (4..=9).
fn tet(mid: impl Fn(usize, [f64; 3]) -> [f64; 3]) -> String {
    let corners = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let edges = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)];
    let mut s = String::from("*NODE, NSET=ALL\n");
    for (k, c) in corners.iter().enumerate() {
        s.push_str(&format!("{}, {:?}, {:?}, {:?}\n", k + 1, c[0], c[1], c[2]));
    }
    for (m, &(a, b)) in edges.iter().enumerate() {
        let x: [f64; 3] = std::array::from_fn(|i| 0.5 * (corners[a][i] + corners[b][i]));
        let x = mid(4 + m, x);
        s.push_str(&format!("{}, {:?}, {:?}, {:?}\n", m + 5, x[0], x[1], x[2]));
    }
    s.push_str("*ELEMENT, TYPE=C3D10, ELSET=E\n7, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10\n");
    s.push_str("*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*SOLID SECTION, ELSET=E, MATERIAL=M\n");
    s.push_str("*BOUNDARY\n1, 1, 3\n2, 1, 3\n3, 1, 3\n5, 1, 3\n6, 1, 3\n7, 1, 3\n");
    s.push_str("*STEP\n*STATIC\n1., 1.\n*CLOAD\n4, 3, -0.01\n*NODE PRINT\nU\n*END STEP\n");
    s
}

#[test]
fn distorted_c3d10_is_rejected() {
    assert!(run_deck(&parse_str(&tet(|_, x| x), "tet.inp").unwrap())
        .unwrap()
        .completed());
    // a curved but valid element: mid-edge node 8 (edge 1-4) off its edge by 0.1
    assert!(run_deck(
        &parse_str(
            &tet(|k, x| if k == 7 { [0.1, 0.1, x[2]] } else { x }),
            "tet.inp"
        )
        .unwrap()
    )
    .unwrap()
    .completed());
    // mid-edge node 8 onto corner 4, far outside its edge, past corner 4 along it
    for (what, moved) in [
        ("onto a corner", [0.0, 0.0, 1.0]),
        ("far outside", [3.0, 3.0, 0.5]),
        ("past the corner", [0.0, 0.0, 1.6]),
    ] {
        let e = err_of(&tet(|k, x| if k == 7 { moved } else { x }), "tet.inp");
        // element line: *NODE + 10 nodes, *ELEMENT -> line 13
        assert!(
            e.contains("tet.inp:13: *ELEMENT") && e.contains("element 7") && e.contains("Jacobian"),
            "{what}: {e}"
        );
    }
}

#[test]
fn duplicate_and_non_positive_ids_are_errors() {
    let text = plate().replace("8, 5, 9, 8\n", "8, 5, 9, 8\n3, 5, 9, 8\n");
    let e = err_of(&text, "ids.inp");
    assert!(
        e.contains("ids.inp:22: *ELEMENT") && e.contains("element 3") && e.contains("ids.inp:16"),
        "{e}"
    );
    let text = plate().replace("9, 2., 2., 0.\n", "9, 2., 2., 0.\n2, 5., 5., 0.\n");
    let e = err_of(&text, "ids.inp");
    assert!(
        e.contains("ids.inp:13: *NODE") && e.contains("node 2") && e.contains("ids.inp:5"),
        "{e}"
    );
    for (from, to, what) in [
        ("1, 0., 0., 0.\n", "0, 0., 0., 0.\n", "node id 0"),
        ("1, 0., 0., 0.\n", "-1, 0., 0., 0.\n", "node id -1"),
        ("1, 1, 2, 5\n", "0, 1, 2, 5\n", "element id 0"),
    ] {
        let e = err_of(&plate().replacen(from, to, 1), "ids.inp");
        assert!(e.contains(what) && e.contains(">= 1"), "{e}");
    }
}

// ---- 2. size bounds --------------------------------------------------------------------

#[test]
fn huge_generate_is_refused_without_allocating() {
    for kw in ["NSET, NSET", "ELSET, ELSET"] {
        let text = plate().replace(
            "*MATERIAL",
            &format!("*{kw}=BIG, GENERATE\n1, 4000000000, 1\n*MATERIAL"),
        );
        let t = std::time::Instant::now();
        let e = err_of(&text, "gen.inp");
        assert!(
            e.contains("gen.inp:27: *") && e.contains("4000000000") && e.contains("10000000"),
            "{e}"
        );
        assert!(t.elapsed().as_secs_f64() < 1.0);
    }
    // set of sets: 20 x a 1e6-id set
    let mut text = plate().replace(
        "*MATERIAL",
        "*NSET, NSET=A, GENERATE\n1, 1000000, 1\n*NSET, NSET=B\nA, A, A, A, A, A, A, A, A, A, A, A, A, A, A, A, A, A, A, A\n*MATERIAL",
    );
    let e = err_of(&text, "sets.inp");
    assert!(
        e.contains("sets.inp:29: *NSET") && e.contains("10000000"),
        "{e}"
    );
    text.clear();
}

#[test]
fn oversized_include_is_refused() {
    let dir = ScratchDir::new("inp-hostile");
    // a sparse file: no disk space, a size beyond the bound
    let big = std::fs::File::create(dir.join("big.inc")).unwrap();
    big.set_len(600 << 20).unwrap();
    drop(big);
    std::fs::write(
        dir.join("main.inp"),
        "*HEADING\nbig include\n*INCLUDE, INPUT=big.inc\n",
    )
    .unwrap();
    let e = parse_file(&dir.join("main.inp")).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        e.contains("main.inp:3: *INCLUDE") && e.contains("MiB"),
        "{e}"
    );
}

// ---- 3. panics and internal indices -----------------------------------------------------

#[test]
fn element_repeating_a_node_is_an_error_with_the_deck_id() {
    let e = err_of(
        &tet(|_, x| x).replace(
            "7, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10",
            "7, 1, 2, 3, 4, 5, 6, 7, 4, 9, 10",
        ),
        "rep.inp",
    );
    assert!(
        e.contains("rep.inp:13: *ELEMENT") && e.contains("element 7") && e.contains("node 4"),
        "{e}"
    );
    let e = err_of(&plate().replace("5, 4, 5, 8\n", "5, 4, 5, 4\n"), "rep.inp");
    assert!(
        e.contains("rep.inp:18: *ELEMENT") && e.contains("element 5") && e.contains("node 4"),
        "{e}"
    );
}

#[test]
fn mesh_errors_name_deck_ids() {
    // element 5 collinear (nodes 4, 5, 6 on y = 1): zero area
    let e = err_of(&plate().replace("5, 4, 5, 8\n", "5, 4, 5, 6\n"), "mesh.inp");
    assert!(e.contains("element 5") && e.contains("mesh.inp:18"), "{e}");
    assert!(!e.contains("triangle 4"), "internal index: {e}");
}

/// Solver messages (singular tangent of an unsupported plate) name deck nodes, not only the
/// 0-based model DOF.
#[test]
fn solver_messages_name_deck_nodes() {
    let free = plate().replace("*BOUNDARY\nROOT, ENCASTRE\n", "");
    let e = err_of(&free, "free.inp");
    assert!(e.contains("singular") && e.contains("of node "), "{e}");
    let res =
        run_deck(&parse_str(&free.replace("*STEP\n", "*STEP, NLGEOM\n"), "free.inp").unwrap())
            .unwrap();
    let m = res.steps[0].message.clone().unwrap_or_default();
    assert!(m.contains("singular") && m.contains("of node "), "{m}");
    let e = err_of(
        &free.replace("*STATIC\n1., 1.", "*DYNAMIC\n1e-4, 1e-3"),
        "free.inp",
    );
    assert!(e.contains("singular") && e.contains("of node "), "{e}");
}

// ---- 4. *FREQUENCY asking for more modes than the model has ----------------------------

#[test]
fn frequency_with_fewer_modes_than_asked_warns() {
    let text = plate().replace(
        "*STEP\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, -1e-4\n",
        "*STEP\n*FREQUENCY\n100\n",
    );
    let res = run_deck(&parse_str(&text, "f.inp").unwrap()).unwrap();
    let got = res.steps[0].frequencies_hz.as_ref().unwrap().len();
    assert!(got < 100);
    assert!(
        res.warnings
            .iter()
            .any(|w| w.contains("100") && w.contains(&got.to_string()) && w.contains("FREQUENCY")),
        "{:?}",
        res.warnings
    );
    assert!(
        res.steps[0]
            .message
            .as_deref()
            .unwrap_or("")
            .contains("100"),
        "{:?}",
        res.steps[0]
    );
}

/// A linear static step with a tiny increment: INC bounds the increments (before: 1e9
/// increments of stored displacements, an endless loop and an exhausted memory).
#[test]
fn linear_step_increments_are_bounded_by_inc() {
    let text = plate().replace("*STATIC\n1., 1.", "*STATIC\n1e-9, 1.");
    let t = std::time::Instant::now();
    let res = run_deck(&parse_str(&text, "inc.inp").unwrap()).unwrap();
    assert!(t.elapsed().as_secs_f64() < 2.0);
    let s = &res.steps[0];
    assert!(!s.completed && s.increments == 100, "{s:?}");
    assert!(
        s.message.as_deref().unwrap_or("").contains("INC=100"),
        "{s:?}"
    );
}
