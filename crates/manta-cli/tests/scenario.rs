//! Hostile scenario files for `manta run`: every bad key or value is an error naming the key.

mod common;

use std::time::Duration;

use common::*;

fn run_text(tag: &str, text: &[u8]) -> std::process::Output {
    let dir = temp_dir(tag);
    let f = dir.join("s.toml");
    std::fs::write(&f, text).unwrap();
    let out = dir.join("out");
    manta_within(
        &[
            "run",
            f.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(20),
    )
    .unwrap_or_else(|| panic!("{} computed", String::from_utf8_lossy(text)))
}

#[test]
fn bad_values_name_their_key() {
    for (tag, text, needles) in [
        (
            "type",
            "study = \"dome\"\n[dome]\nheight = \"abc\"\n",
            vec!["dome.height", ":3"],
        ),
        (
            "bool",
            "study = \"dome\"\npneumatic = \"yes\"\n",
            vec!["pneumatic"],
        ),
        (
            "enum",
            "study = \"dome\"\n[dome]\nmaterial = \"steel\"\n",
            vec!["dome.material", "steel"],
        ),
        (
            "edge",
            "study = \"dome\"\n[dome]\nedge = 3\n",
            vec!["dome.edge"],
        ),
        (
            "table",
            "study = \"dome\"\n[dome.extra]\na = 1\n",
            vec!["extra"],
        ),
        (
            "nan",
            "study = \"dome\"\n[dome]\nheight = nan\n",
            vec!["height", "NaN"],
        ),
        (
            "inf",
            "study = \"dome\"\n[dome]\nyoungs = inf\n",
            vec!["youngs", "inf"],
        ),
        (
            "neg",
            "study = \"dome\"\n[dome]\nthickness = -0.5\n",
            vec!["thickness", "-0.5"],
        ),
        (
            "dup",
            "study = \"dome\"\n[dome]\nheight = 1\nheight = 2\n",
            vec!["duplicate", ":4"],
        ),
        ("missing", "[dome]\nheight = 3\n", vec!["study"]),
        ("study", "study = 5\n", vec!["study"]),
        ("dome-type", "study = \"dome\"\ndome = 3\n", vec!["dome"]),
        ("syntax", "study = \"dome\n", vec![":1"]),
    ] {
        let o = run_text(tag, text.as_bytes());
        assert_user_error(&o, &needles);
    }
}

#[test]
fn unreadable_files_are_errors() {
    let o = run_text("binary", b"\xff\xfe\x00study");
    assert_user_error(&o, &["s.toml", "UTF-8"]);
    let dir = temp_dir("dir-as-file");
    let o = manta(&["run", dir.to_str().unwrap()]);
    assert_user_error(&o, &[dir.file_name().unwrap().to_str().unwrap()]);
}

/// Runs `manta STUDY --scenario FILE` (the file holding `text`) with `flags`.
fn study_text(study: &str, tag: &str, text: &str, flags: &[&str]) -> std::process::Output {
    let dir = temp_dir(tag);
    let f = dir.join(format!("{study}.toml"));
    std::fs::write(&f, text).unwrap();
    let out = dir.join("out");
    let mut args = vec![
        study,
        "--scenario",
        f.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(flags);
    manta_within(&args, Duration::from_secs(20))
        .unwrap_or_else(|| panic!("{text} {flags:?} computed"))
}

#[test]
fn row_scenarios_name_their_key_and_flags_override_them() {
    for (tag, text, flags, needles) in [
        (
            "row-key",
            "[row]\nheight = [6.5]\n",
            vec![],
            vec!["key `row`", "unknown field `height`", ":2"],
        ),
        (
            "row-type",
            "[row]\nheights = \"6.5\"\n",
            vec![],
            vec!["row.heights"],
        ),
        (
            "row-value",
            "[row]\nheights = [6.5]\nmesh_size = -1.0\n",
            vec![],
            vec!["mesh-size", "-1"],
        ),
        (
            "row-study",
            "study = \"dome\"\n[row]\nheights = [6.5]\n",
            vec![],
            vec!["study", "row"],
        ),
        // the table's two cells are read, the flag's single inlet does not match them
        (
            "row-override",
            "[row]\nheights = [6.5, 3.2]\n",
            vec!["--inlets", "0"],
            vec!["inlets", "2 cells"],
        ),
    ] {
        let o = study_text("row", tag, text, &flags);
        assert_user_error(&o, &needles);
    }
    let o = run_text("run-row", b"study = \"row\"\n[row]\nheights = [6.5]\n");
    assert_user_error(&o, &["manta row --scenario"]);
}

#[test]
fn actuator_scenarios_and_flags_name_their_field() {
    for (tag, text, flags, needles) in [
        (
            "actuator-key",
            "[actuator]\nheights = [6.5]\n",
            vec![],
            vec!["key `actuator`", "unknown field `heights`", ":2"],
        ),
        (
            "actuator-count",
            "[actuator]\nbistable_heights = [6.5, 6.5]\nmetastable_heights = [3.15]\n",
            vec![],
            vec!["metastable heights", "1 cells", "(2)"],
        ),
        // the flag's heights replace the table's; the metastable row then has one cell too few
        (
            "actuator-override",
            "[actuator]\nbistable_heights = [6.5]\nmetastable_heights = [3.15]\n",
            vec!["--bistable-heights", "6.5x2"],
            vec!["metastable heights", "1 cells"],
        ),
        (
            "actuator-pulse",
            "",
            vec!["--pulse-factor", "-1"],
            vec!["pulse factor", "-1"],
        ),
        (
            "actuator-damping",
            "",
            vec!["--damping-ratio", "2"],
            vec!["damping ratio", "2"],
        ),
    ] {
        let o = study_text("actuator", tag, text, &flags);
        assert_user_error(&o, &needles);
    }
    let o = run_text(
        "run-actuator",
        b"study = \"actuator\"\n[actuator]\nmesh_size = 2.4\n",
    );
    assert_user_error(&o, &["manta actuator --scenario"]);
}
