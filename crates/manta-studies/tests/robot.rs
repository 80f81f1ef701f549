//! The robot of a one-dome fin (span and root chord 40 mm, one bistable row, mesh 2.4): two
//! states per fin (flat, and the dome inverted with the tip up), so four pairs, of which only
//! the pair of two raised fins has a ratio, and it is 1.

mod common;

use manta_studies::fin::{run, FinOptions};
use manta_studies::robot::{robot_pairs, write_robot, RobotOptions};
use manta_testkit::ScratchDir;

#[test]
fn a_one_dome_robot_has_four_pairs_and_one_ratio() {
    let design = common::one_dome_fin();
    let fin = run(&design, &FinOptions::default(), &[], &mut |_, _, _| Ok(())).unwrap();
    let robot = robot_pairs(fin, &RobotOptions::default()).unwrap();
    assert!(robot.left_out.is_empty(), "{:?}", robot.left_out);
    assert_eq!(robot.pairs.len(), 4);
    let raised = robot
        .fin
        .states
        .iter()
        .find(|s| s.active_rows == [1])
        .unwrap();
    // measured: the inverted dome lifts the tip by 9.88 mm
    assert!(
        raised.tip_mm > 5.0 && raised.stable,
        "tip {} mm",
        raised.tip_mm
    );
    let with_ratio: Vec<_> = robot.pairs.iter().filter(|p| p.ratio.is_some()).collect();
    assert_eq!(with_ratio.len(), 1);
    assert_eq!(with_ratio[0].left_active_rows, vec![1]);
    assert_eq!(with_ratio[0].ratio, Some(1.0));
    assert!(!with_ratio[0].manta_like);
    assert_eq!(
        robot.max_pair.map(|k| robot.pairs[k].ratio),
        Some(Some(1.0))
    );

    let dir = ScratchDir::new("robot-test");
    write_robot(&robot, &dir).unwrap();
    let csv = std::fs::read_to_string(dir.join("robot.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(csv.starts_with("left_active_rows,right_active_rows,a_left_mm,a_right_mm,ratio,"));
    // both fins in one surface: twice the fin's nodes
    let vtu = std::fs::read_to_string(dir.join("robot.vtu")).unwrap();
    let nodes = robot.fin.sheet.mesh.mesh.nodes.len();
    assert!(
        vtu.contains(&format!("NumberOfPoints=\"{}\"", 2 * nodes)),
        "no {} points",
        2 * nodes
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("robot_summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["max_ratio"], 1.0);
    assert_eq!(summary["pairs"].as_array().map(Vec::len), Some(4));
    let _ = std::fs::remove_dir_all(&dir);
}
