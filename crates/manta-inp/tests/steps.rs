//! Deck features end to end on a small clamped plate: *INCLUDE, S4 splitting, node print
//! rows, the reaction balance, *FREQUENCY about a loaded state and *DYNAMIC free vibration.

use manta_inp::{parse_file, parse_str, run::run_deck};
use manta_testkit::ScratchDir;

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
    let dir = ScratchDir::new("inp-steps");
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
/// the step leaves the state alone: a later `*DYNAMIC` step under the same load starts in
/// equilibrium at rest and stays there.
#[test]
fn frequency_step_runs_about_the_base_state_and_dynamics_continue_from_it() {
    let text = plate("*STEP, NLGEOM\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, -0.01\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n*STEP\n*FREQUENCY\n4\n*END STEP\n*STEP, INC=100\n*DYNAMIC, DIRECT\n1e-5, 1e-4\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n");
    let deck = parse_str(&text, "plate.inp").unwrap();
    let res = run_deck(&deck).unwrap();
    assert!(res.completed(), "{:?}", res.steps);
    let f = res.steps[1].frequencies_hz.clone().unwrap();
    println!("plate frequencies {f:?} Hz");
    assert_eq!(f.len(), 4);
    assert!(f[0] > 0.0 && f.windows(2).all(|w| w[0] <= w[1]), "{f:?}");
    assert_eq!(res.steps[2].increments, 10);
    assert!(res.warnings.iter().any(|w| w.contains("without NLGEOM")));
    let w_static = tip_history(&res, 1).last().unwrap().1;
    let drift = tip_history(&res, 3)
        .iter()
        .map(|p| (p.1 - w_static).abs())
        .fold(0.0f64, f64::max);
    println!("dynamic step in equilibrium: largest drift {drift:.3e} mm of {w_static:.4e} mm");
    assert!(drift < 1e-6 * w_static.abs(), "{drift}");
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
    let deck = parse_str(&text, "p.inp").unwrap();
    let err = run_deck(&deck).err().unwrap().to_string();
    assert!(err.contains("follower pressure"), "{err}");
    // the same deck names the same edge every time: the first free boundary edge in node order
    // (node 1 is clamped, node 2 is free)
    assert!(err.contains("(node 1 or 2)"), "{err}");
    for _ in 0..8 {
        assert_eq!(run_deck(&deck).err().unwrap().to_string(), err);
    }
}

/// Mean `u3` of TIP per printed increment of `step`: `(t, w)`.
fn tip_history(res: &manta_inp::run::RunResult, step: usize) -> Vec<(f64, f64)> {
    let mut by_inc: std::collections::BTreeMap<usize, (f64, f64, usize)> = Default::default();
    for r in res.rows.iter().filter(|r| r.step == step && r.set == "TIP") {
        let e = by_inc.entry(r.increment).or_insert((r.time, 0.0, 0));
        e.1 += r.u.unwrap()[2];
        e.2 += 1;
    }
    by_inc
        .values()
        .map(|&(t, s, n)| (t, s / n as f64))
        .collect()
}

/// Upward zero crossings of `w` (linear interpolation).
fn upward_zeros(h: &[(f64, f64)]) -> Vec<f64> {
    h.windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[0].0 - w[0].1 / (w[1].1 - w[0].1) * (w[1].0 - w[0].0))
        .collect()
}

/// Free vibration of the clamped shell plate: a static step deflects the tip, `*FREQUENCY`
/// gives the first frequency about that state, and a `*DYNAMIC` step with the load removed
/// (`OP=NEW`, at once) lets it ring. Undamped (ALPHA = 0): period of the zero crossings equal to
/// `1 / f1`, the tip swings to the opposite deflection, energy balance closed. With
/// `*DAMPING, ALPHA=a` the amplitude decays by `exp(-a T / 2)` per period (mass-proportional
/// Rayleigh damping, `zeta = a / (2 omega)`).
#[test]
fn plate_rings_with_the_frequency_of_its_frequency_step() {
    let run = |damping: f64| {
        let mut text = plate("*STEP, NLGEOM\n*STATIC\n1., 1.\n*CLOAD\nTIP, 3, -0.001\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n*STEP\n*FREQUENCY\n1\n*END STEP\n");
        if damping > 0.0 {
            text = text.replace(
                "*DENSITY\n1e-9\n",
                &format!("*DENSITY\n1e-9\n*DAMPING, ALPHA={damping:?}\n"),
            );
        }
        let res = run_deck(&parse_str(&text, "plate.inp").unwrap()).unwrap();
        let f1 = res.steps[1].frequencies_hz.as_ref().unwrap()[0];
        let period = 1.0 / f1;
        text.push_str(&format!(
            "*STEP, NLGEOM, INC=5000\n*DYNAMIC, ALPHA=0\n{:?}, {:?}\n*CLOAD, OP=NEW\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n",
            period / 50.0,
            5.0 * period
        ));
        let res = run_deck(&parse_str(&text, "plate.inp").unwrap()).unwrap();
        assert!(res.completed(), "{:?}", res.steps);
        let w0 = tip_history(&res, 1).last().unwrap().1;
        (res, period, w0)
    };
    let (res, period, w0) = run(0.0);
    let hist = tip_history(&res, 3);
    let zeros = upward_zeros(&hist);
    let measured = (zeros[zeros.len() - 1] - zeros[0]) / (zeros.len() - 1) as f64;
    let top = hist.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    let s = &res.steps[2];
    let energy = s.energy_balance_error.unwrap();
    println!(
        "shell plate free vibration: period {period:.5e} s (1/f1), measured {measured:.5e} s ({:+.3} %), swing {:.4} of the start deflection, energy balance {energy:.2e}, {}",
        100.0 * (measured - period) / period,
        top / -w0,
        s.integration.as_deref().unwrap()
    );
    assert!(zeros.len() >= 4, "{zeros:?}");
    assert!((measured - period).abs() < 0.01 * period);
    assert!((top / -w0 - 1.0).abs() < 0.05, "{top} vs {w0}");
    assert!(energy < 1e-3, "{energy}");
    // mass-proportional damping: zeta = a / (2 omega) = 2 %
    let omega = 2.0 * std::f64::consts::PI / period;
    let a = 0.04 * omega;
    let (res, period, _) = run(a);
    let hist = tip_history(&res, 3);
    // largest upward swing in each period
    let peaks: Vec<f64> = (0..5)
        .map(|i| {
            hist.iter()
                .filter(|p| p.0 >= i as f64 * period && p.0 < (i + 1) as f64 * period)
                .map(|p| p.1)
                .fold(f64::MIN, f64::max)
        })
        .collect();
    let ratio = peaks[3] / peaks[0];
    let expected = (-a * 3.0 * period / 2.0).exp();
    println!("damped: peaks {peaks:?}, ratio over 3 periods {ratio:.4}, expected {expected:.4}");
    assert!(
        (ratio - expected).abs() < 0.03 * expected,
        "{ratio} vs {expected}"
    );
}

/// `*DSLOAD` on a shell `*SURFACE`: SPOS equals `*DLOAD P` on the same elements, SNEG pushes the
/// other way (linear step: exactly the negative).
#[test]
fn dsload_on_shell_faces_equals_dload() {
    let tip = |step: &str| {
        let res = run_deck(&parse_str(&plate(step), "p.inp").unwrap()).unwrap();
        assert!(res.completed(), "{:?}", res.steps);
        res.last_per_set()["TIP"].u.clone()
    };
    let print = "*NODE PRINT, NSET=TIP\nU\n*END STEP\n";
    let a = tip(&format!(
        "*STEP\n*STATIC\n1., 1.\n*DLOAD\nPLATE, P, 1e-4\n{print}"
    ));
    let surface = |side: &str| {
        format!("*SURFACE, NAME=TOP\nPLATE, {side}\n*STEP\n*STATIC\n1., 1.\n*DSLOAD\nTOP, P, 1e-4\n{print}")
    };
    let b = tip(&surface("SPOS"));
    let c = tip(&surface("SNEG"));
    let (mut same, mut opposite, mut size) = (0.0f64, 0.0f64, 0.0f64);
    for ((x, y), z) in a.iter().zip(&b).zip(&c) {
        for k in 1..4 {
            same = same.max((x[k] - y[k]).abs());
            opposite = opposite.max((x[k] + z[k]).abs());
            size = size.max(x[k].abs());
        }
    }
    println!("shell *DSLOAD: SPOS vs *DLOAD {same:.3e}, SNEG vs -*DLOAD {opposite:.3e} (tip {size:.3e} mm)");
    assert!(size > 0.0 && same <= 1e-12 * size && opposite <= 1e-9 * size);
}
