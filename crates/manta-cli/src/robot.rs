//! `manta robot`: the two-fin robot (fin flags → the fin study's states, resumable in the
//! fin's `--out` → every pair of states and its stroke ratio → files, table or JSON).

use anyhow::{anyhow, Result};
use manta_studies::fin::write_fin;
use manta_studies::robot::{robot_pairs, write_robot, RobotOptions, RobotSummary, MANTA_RATIO};

use crate::dome::set;
use crate::fin::{self, FinArgs};

/// Flags of `manta robot`: those of `manta fin` (the fin of both sides; its states are kept in
/// `--out` and shared with `manta fin` runs of the same design there) and the pairing's.
#[derive(clap::Args, Clone, Debug)]
pub struct RobotArgs {
    #[command(flatten)]
    fin: FinArgs,
    /// Smallest tip displacement that counts as an amplitude (mm); a ratio needs two.
    #[arg(long, allow_hyphen_values = true)]
    min_amplitude: Option<f64>,
}

fn rows(r: &[usize]) -> String {
    if r.is_empty() {
        "none".into()
    } else {
        format!("{r:?}")
    }
}

fn print_table(s: &RobotSummary) {
    println!(
        "{:>12} {:>12} {:>10} {:>10} {:>8}  manta-like (1.7 ± 0.6)",
        "left rows", "right rows", "A_L(mm)", "A_R(mm)", "A_L/A_R"
    );
    for p in s.pairs {
        println!(
            "{:>12} {:>12} {:>10.2} {:>10.2} {:>8}  {}",
            rows(&p.left_active_rows),
            rows(&p.right_active_rows),
            p.a_left_mm,
            p.a_right_mm,
            p.ratio.map_or("-".into(), |q| format!("{q:.2}")),
            if p.manta_like { "yes" } else { "" }
        );
    }
    for l in s.left_out {
        println!("left out: {l}");
    }
    match (s.max_ratio, s.max_pair) {
        (Some(q), Some(p)) => println!(
            "largest A_L/A_R = {q:.2} (left rows {}, right rows {}); paper: {}; {} pairs within \
             {} ± {}",
            rows(&p.left_active_rows),
            rows(&p.right_active_rows),
            s.paper_max_ratio,
            s.manta_like_pairs,
            MANTA_RATIO.0,
            MANTA_RATIO.1
        ),
        _ => println!("no pair with both amplitudes (no fin state moves its tip)"),
    }
}

/// Runs `manta robot`.
pub fn run(args: &RobotArgs) -> Result<i32> {
    let (design, opts) = args.fin.apply()?;
    let mut pairing = RobotOptions::default();
    set(&mut pairing.min_amplitude_mm, args.min_amplitude);
    pairing.validate().map_err(|e| anyhow!("{e}"))?;
    if let Some(code) = fin::without_solving(&args.fin, &design)? {
        return Ok(code);
    }
    let (result, dir) = match fin::study(&args.fin, &design, &opts)? {
        Ok(done) => done,
        Err(code) => return Ok(code),
    };
    let failed = result.states.iter().any(|s| !s.failures.is_empty());
    let robot = robot_pairs(result, &pairing)?;
    let written = write_fin(&robot.fin, dir.path()).and_then(|_| write_robot(&robot, dir.path()));
    if let Err(e) = written {
        eprintln!("error: writing results: {e}");
        return Ok(1);
    }
    let summary = RobotSummary::of(&robot);
    if args.fin.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_table(&summary);
    }
    Ok(i32::from(failed))
}
