//! manta-verify's shell problems (its `decks`) as decks through the deck runner: the same numbers as the
//! verification code on the same meshes, and within the published tolerances.

use manta_inp::{parse_str, run::run_deck};
use manta_verify::{decks, problems, Fidelity};

#[test]
fn scordelis_lo_deck_matches_verify() {
    let h = 0.9;
    let deck = parse_str(&decks::scordelis_lo(h).unwrap(), "scordelis.inp").unwrap();
    let res = run_deck(&deck).unwrap();
    assert!(res.completed(), "{:?}", res.steps);
    let tip = &res.last_per_set()["TIP"];
    let w = -tip.u[0][3];
    let (w_verify, _) = problems::scordelis_lo::deflection(h).unwrap();
    println!("Scordelis-Lo h={h}: deck {w:.6}, verify {w_verify:.6}, reference 0.3024");
    assert!(
        (w - w_verify).abs() <= 1e-9 * w_verify.abs(),
        "{w} vs {w_verify}"
    );
    assert!((w - 0.3024).abs() / 0.3024 < 0.03);
}

#[test]
fn cantilever_end_shear_deck_matches_verify() {
    let deck = parse_str(&decks::cantilever_end_shear(0.1).unwrap(), "shear.inp").unwrap();
    let res = run_deck(&deck).unwrap();
    assert!(res.completed(), "{:?}", res.steps);
    assert_eq!(res.steps[0].increments, 20);
    let verify = problems::cantilever::run_end_shear(Fidelity::Test).unwrap();
    for (level, (ru, rw)) in [
        (0.25, (0.563, 3.015)),
        (0.5, (1.604, 4.933)),
        (0.75, (2.541, 6.031)),
        (1.0, (3.286, 6.698)),
    ] {
        let rows: Vec<_> = res
            .rows
            .iter()
            .filter(|r| (r.time - level).abs() < 1e-9)
            .collect();
        let n = rows.len() as f64;
        let ux = rows.iter().map(|r| r.u.unwrap()[0]).sum::<f64>() / n;
        let uz = rows.iter().map(|r| r.u.unwrap()[2]).sum::<f64>() / n;
        let vu = verify
            .iter()
            .find(|r| r.quantity == format!("-u_tip at P/Pmax={level}"))
            .unwrap()
            .computed;
        let vw = verify
            .iter()
            .find(|r| r.quantity == format!("w_tip at P/Pmax={level}"))
            .unwrap()
            .computed;
        println!("P/Pmax={level}: deck -u {:.5} w {uz:.5}; verify -u {vu:.5} w {vw:.5}; reference {ru} {rw}", -ux);
        assert!(
            (-ux - vu).abs() < 1e-6 * vu.abs().max(1.0)
                && (uz - vw).abs() < 1e-6 * vw.abs().max(1.0)
        );
        assert!((-ux - ru).abs() / ru < 0.02 && (uz - rw).abs() / rw < 0.02);
    }
}
