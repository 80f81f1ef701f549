//! Hostile numbers on the command line: negative and infinite values reach the range checks
//! (clap took `-inf` for a flag), long values are cut in messages instead of echoed whole.

mod common;

use std::time::Duration;

use common::*;

fn quick(args: &[&str]) -> std::process::Output {
    manta_within(args, Duration::from_secs(20))
        .unwrap_or_else(|| panic!("{args:?} computed instead of failing at once"))
}

#[test]
fn negative_and_infinite_numbers_get_the_range_error() {
    let dir = temp_dir("neg");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    for (args, needles) in [
        (
            vec!["dome", "--height", "-inf"],
            vec!["height", "-inf", "finite"],
        ),
        (vec!["dome", "--poisson", "-inf"], vec!["poisson", "-inf"]),
        (vec!["dome", "--youngs", "-inf"], vec!["youngs", "-inf"]),
        (
            vec!["dome", "--mesh-size", "-inf"],
            vec!["mesh-size", "-inf"],
        ),
        (
            vec!["dome", "map", "--radius", "-inf"],
            vec!["radius", "-inf"],
        ),
        (
            vec!["dome", "dynamic", "--rise", "-inf"],
            vec!["rise", "-inf"],
        ),
        (
            vec!["dome", "convergence", "--tolerance", "-inf"],
            vec!["tolerance", "-inf"],
        ),
        (vec!["modes", "--height", "-inf"], vec!["height", "-inf"]),
        (
            vec!["fin", "--snap", "overdamped", "--snap-tolerance", "-inf"],
            vec!["snap tolerance", "-inf", "> 0 mm"],
        ),
        (
            vec!["row", "--snap-tolerance", "0.01"],
            vec!["--snap-tolerance 0.01", "--snap overdamped"],
        ),
        (
            vec!["sweep", "--snap", "overdamped", "--snap-tolerance", "0"],
            vec!["snap tolerance", "0"],
        ),
    ] {
        let mut a = args.clone();
        a.extend(["--quiet", "--out", out]);
        if args[0] == "modes" {
            a.truncate(a.len() - 3);
        }
        assert_user_error(&quick(&a), &needles);
    }
}

#[test]
fn long_values_are_cut_in_messages() {
    let long = "9".repeat(100_000) + "x";
    let flag = format!("--{long}");
    for args in [
        vec!["dome", "--height", long.as_str()],
        vec!["dome", "map", "--heights", long.as_str()],
        vec!["dome", flag.as_str()],
    ] {
        let o = quick(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}", &err[..err.len().min(300)]);
        assert!(err.len() < 2_000, "{} bytes of message", err.len());
        assert!(err.contains("bytes)"), "no length note: {err}");
    }
    // a 10 MB value in a scenario file
    let dir = temp_dir("long-scenario");
    for text in [
        format!(
            "study = \"dome\"\n[dome]\nheight = \"{}\"\n",
            "x".repeat(10_000_000)
        ),
        format!("study = \"{}\"\n", "x".repeat(10_000_000)),
    ] {
        let f = dir.join("long.toml");
        std::fs::write(&f, text).unwrap();
        let o = quick(&["run", f.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}", &err[..err.len().min(300)]);
        assert!(err.len() < 2_000, "{} bytes of message", err.len());
    }
}
