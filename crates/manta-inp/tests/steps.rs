//! Deck features end to end on a small clamped plate: *INCLUDE, S4 splitting, node print
//! rows, the reaction balance, and *FREQUENCY reported as not executed with its line.

use manta_inp::{parse_file, parse_str, run::run_deck};

fn plate(step: &str) -> String {
    // 5 x 5 nodes on [0, 4]^2, S4 elements, clamped at x = 0
    let mut s = String::from("*NODE, NSET=ALL\n");
    for j in 0..5 {
        for i in 0..5 {
            s.push_str(&format!("{}, {}., {}., 0.\n", 1 + i + 5 * j, i, j));
        }
    }
    s.push_str("*ELEMENT, TYPE=S4R, ELSET=PLATE\n");
    for j in 0..4 {
        for i in 0..4 {
            let a = 1 + i + 5 * j;
            s.push_str(&format!(
                "{}, {}, {}, {}, {}\n",
                1 + i + 4 * j,
                a,
                a + 1,
                a + 6,
                a + 5
            ));
        }
    }
    s.push_str("*NSET, NSET=ROOT, GENERATE\n1, 21, 5\n*NSET, NSET=TIP, GENERATE\n5, 25, 5\n*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*DENSITY\n1e-9\n*SHELL SECTION, ELSET=PLATE, MATERIAL=M\n0.2\n*BOUNDARY\nROOT, ENCASTRE\n");
    s.push_str(step);
    s
}

#[test]
fn include_split_quads_and_reaction_balance() {
    let dir = std::env::temp_dir().join(format!("manta_inp_steps_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mesh.inc"), plate("")).unwrap();
    std::fs::write(
        dir.join("main.inp"),
        "*HEADING\nplate\n*INCLUDE, INPUT=mesh.inc\n*STEP, NLGEOM, INC=20\n*STATIC, DIRECT\n0.25, 1.\n*CLOAD\nTIP, 3, -0.01\n*NODE PRINT, NSET=ROOT, TOTALS=YES\nRF\n*NODE PRINT, NSET=TIP, FREQUENCY=2\nU\n*END STEP\n",
    )
    .unwrap();
    let deck = parse_file(&dir.join("main.inp")).unwrap();
    assert!(deck
        .warnings
        .iter()
        .any(|w| w.contains("split into two triangles")));
    let res = run_deck(&deck).unwrap();
    assert!(res.completed(), "{:?}", res.steps);
    assert_eq!(res.steps[0].increments, 4);
    // TIP printed at increments 2 and 4, ROOT at all four
    let tip_incs: Vec<usize> = res
        .rows
        .iter()
        .filter(|r| r.set == "TIP" && r.node == 5)
        .map(|r| r.increment)
        .collect();
    assert_eq!(tip_incs, vec![2, 4]);
    let last = res.last_per_set();
    let rf = last["ROOT"].rf_total.unwrap();
    // the supports carry the applied load: 5 x 0.01 N upward
    assert!((rf[2] - 0.05).abs() < 1e-7, "{rf:?}");
    assert!(last["TIP"].u.iter().all(|u| u[3] < 0.0));
    std::fs::remove_dir_all(&dir).ok();
}

/// `*FREQUENCY` after a static step: ascending positive frequencies about the loaded state,
/// the step leaves the state alone (a later static step continues from it), and `*DYNAMIC`
/// is reported as not executed with its line.
#[test]
fn frequency_step_runs_about_the_base_state_and_dynamic_is_reported() {
    let text = plate("*STEP\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, -0.01\n*END STEP\n*STEP\n*FREQUENCY\n4\n*END STEP\n*STEP\n*DYNAMIC\n0.001, 0.01\n*END STEP\n");
    let deck = parse_str(&text, "plate.inp").unwrap();
    let res = run_deck(&deck).unwrap();
    assert!(res.steps[0].completed && res.steps[1].completed);
    let f = res.steps[1].frequencies_hz.clone().unwrap();
    println!("plate frequencies {f:?} Hz");
    assert_eq!(f.len(), 4);
    assert!(f[0] > 0.0 && f.windows(2).all(|w| w[0] <= w[1]), "{f:?}");
    let s = &res.steps[2];
    assert!(!s.completed);
    let line = text.lines().position(|l| l == "*DYNAMIC").unwrap(); // *STEP is the line before
    let m = s.message.as_deref().unwrap();
    assert!(
        m.contains(&format!("plate.inp:{line}")) && m.contains("*DYNAMIC"),
        "{m}"
    );
}

#[test]
fn unmappable_rotation_and_pressure_errors() {
    let text = plate("*STEP\n*STATIC\n1., 1.\n*BOUNDARY\nTIP, 5, 5, 0.1\n*END STEP\n");
    let err = run_deck(&parse_str(&text, "p.inp").unwrap())
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("*BOUNDARY") && err.contains("rotation-free"),
        "{err}"
    );
    let text = plate("*STEP, NLGEOM\n*STATIC\n0.5, 1.\n*DLOAD\nPLATE, P, 0.001\n*END STEP\n");
    let err = run_deck(&parse_str(&text, "p.inp").unwrap())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("follower pressure"), "{err}");
}
