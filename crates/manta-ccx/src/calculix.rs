//! Running CalculiX (`ccx`) on a deck and reading its results: the total force of a node set
//! per increment from the `.dat` file (`*NODE PRINT, TOTALS=ONLY`).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use crate::CcxError;

/// `(time, total force)` of every `total force ... for set NAME and time t` block of a
/// CalculiX `.dat` file.
pub fn parse_dat_totals(text: &str, set: &str) -> Vec<(f64, [f64; 3])> {
    let mut out = Vec::new();
    let mut lines = text.lines();
    let head = format!("FOR SET {}", set.to_ascii_uppercase());
    while let Some(l) = lines.next() {
        let t = l.trim();
        if !(t.starts_with("total force") && t.to_ascii_uppercase().contains(&head)) {
            continue;
        }
        let Some(time) = t.rsplit(' ').next().and_then(|s| s.parse::<f64>().ok()) else {
            continue;
        };
        for v in lines.by_ref() {
            let v = v.trim();
            if v.is_empty() {
                continue;
            }
            let nums: Vec<f64> = v
                .split_whitespace()
                .filter_map(|s| s.parse().ok())
                .collect();
            if nums.len() == 3 {
                out.push((time, [nums[0], nums[1], nums[2]]));
            }
            break;
        }
    }
    out
}

/// Whether `ccx` can be started.
pub fn ccx_available() -> bool {
    Command::new("ccx").arg("-v").output().is_ok()
}

/// One CalculiX run of an indentation deck.
#[derive(Clone, Debug)]
pub struct CcxRun {
    /// `(d, F)`: patch displacement (mm) and indenter force (N), from `(0, 0)`.
    pub curve: Vec<(f64, f64)>,
    /// Wall time of `ccx` (s).
    pub wall_s: f64,
    /// The full depth was reached (step time 1).
    pub completed: bool,
    /// How it ended, with the tail of its output when it stopped early and the log path.
    pub note: String,
}

/// Runs `ccx` on `DIR/name.inp` with `threads` threads; its output goes to `DIR/name.log`.
/// The curve is the total reaction of the node set `PATCH` per increment, the step time
/// scaled by `depth` (mm). Paths in the note name `shown_dir` in place of `dir` (where the
/// files end up).
pub fn run_ccx(
    dir: &Path,
    name: &str,
    depth: f64,
    threads: usize,
    shown_dir: &Path,
) -> Result<CcxRun, CcxError> {
    let start = Instant::now();
    let output = Command::new("ccx")
        .arg("-i")
        .arg(name)
        .current_dir(dir)
        .env("OMP_NUM_THREADS", threads.to_string())
        .env("CCX_NPROC_EQUATION_SOLVER", threads.to_string())
        .output()
        .map_err(|source| CcxError::Run {
            what: "running ccx".into(),
            source,
        })?;
    let wall_s = start.elapsed().as_secs_f64();
    let log_name = format!("{name}.log");
    std::fs::write(
        dir.join(&log_name),
        [&output.stdout[..], &output.stderr[..]].concat(),
    )?;
    let log = shown_dir.join(&log_name);
    let dat = std::fs::read_to_string(dir.join(format!("{name}.dat"))).unwrap_or_default();
    let totals = parse_dat_totals(&dat, "PATCH");
    let mut curve = vec![(0.0, 0.0)];
    // RF is the force the support applies to the dome: pushing down it is negative
    curve.extend(totals.iter().map(|(t, f)| (t * depth, -f[2])));
    let reached = totals.last().map_or(0.0, |p| p.0);
    let completed = reached >= 1.0 - 1e-9;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let note = if completed {
        format!(
            "ccx completed ({} increments); log {}",
            totals.len(),
            log.display()
        )
    } else {
        let tail: Vec<&str> = stdout
            .lines()
            .rev()
            .filter(|l| !l.trim().is_empty())
            .take(3)
            .collect();
        format!(
            "ccx stopped at step time {reached:.4} (displacement {:.3} mm of {depth:.3}); last output: {}; log {}",
            reached * depth,
            tail.into_iter().rev().collect::<Vec<_>>().join(" | "),
            log.display()
        )
    };
    Ok(CcxRun {
        curve,
        wall_s,
        completed,
        note,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dat_totals_are_parsed() {
        let dat = "\n displacements (vx,vy,vz) for set PATCH and time  0.5000000E+00\n\n         5  1.0E+00 0.0E+00 -1.0E+00\n\n total force (fx,fy,fz) for set PATCH and time  0.5000000E+00\n\n        1.000000E-03 -2.000000E-03 -3.500000E-01\n\n total force (fx,fy,fz) for set PATCH and time  0.1000000E+01\n\n        0.0E+00 0.0E+00 -4.0E-01\n";
        let t = parse_dat_totals(dat, "patch");
        assert_eq!(t.len(), 2);
        assert_eq!(t[0].0, 0.5);
        assert_eq!(t[0].1[2], -0.35);
        assert_eq!(t[1].1[2], -0.4);
    }
}
