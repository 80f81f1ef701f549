//! A Slurm job array that runs a sweep across nodes: one task per shard, each into its own
//! directory, and the merge that joins them.

/// The `sbatch` script for `tasks` shards of the sweep that `sweep_args` describe (the flags
/// of `manta sweep` without `--shard`, `--out` and `--emit-slurm`), run from `workdir` (where
/// relative paths of the flags resolve and the logs go), writing into `out/shard_<i>` and
/// merged into `out/merged` by `manta sweep merge`.
pub fn slurm_script(
    manta: &str,
    sweep_args: &[String],
    tasks: usize,
    out: &str,
    workdir: &str,
) -> String {
    let quote = |a: &str| {
        if a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_=.,:/+".contains(c))
        {
            a.to_string()
        } else {
            format!("'{}'", a.replace('\'', "'\\''"))
        }
    };
    let args: Vec<String> = sweep_args.iter().map(|a| quote(a)).collect();
    let (manta, out, workdir) = (quote(manta), quote(out), quote(workdir));
    let last = tasks.saturating_sub(1);
    format!(
        "#!/bin/bash\n\
         # A manta sweep as a Slurm job array: {tasks} shards, one per task, each resumable\n\
         # (resubmit the array after a kill: finished designs are kept). When every task has\n\
         # finished, join the shards and draw the map:\n\
         #   {manta} sweep merge {out}/shard_* --out {out}/merged\n\
         #SBATCH --job-name=manta-sweep\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task=2\n\
         #SBATCH --time=24:00:00\n\
         #SBATCH --chdir={workdir}\n\
         #SBATCH --output=manta-sweep-%A_%a.log\n\
         set -euo pipefail\n\
         mkdir -p {out}\n\
         exec {manta} sweep {} --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --quiet \\\n    \
         --shard \"${{SLURM_ARRAY_TASK_ID}}/{tasks}\" --out {out}/shard_\"${{SLURM_ARRAY_TASK_ID}}\"\n",
        args.join(" ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_script_runs_one_shard_per_task_and_says_how_to_merge() {
        let args = vec![
            "--param".to_string(),
            "h1=5:7:0.5".to_string(),
            "--mesh-size".into(),
            "2.4".into(),
        ];
        let s = slurm_script("manta", &args, 5, "runs/sweep", "/home/me");
        assert!(s.starts_with("#!/bin/bash\n"), "{s}");
        assert!(s.contains("#SBATCH --array=0-4\n"), "{s}");
        assert!(s.contains("--param h1=5:7:0.5 --mesh-size 2.4"), "{s}");
        assert!(s.contains("--shard \"${SLURM_ARRAY_TASK_ID}/5\""), "{s}");
        assert!(
            s.contains("manta sweep merge runs/sweep/shard_* --out runs/sweep/merged"),
            "{s}"
        );
        let s = slurm_script("manta", &["--h1".into(), "5 6".into()], 1, "my out", "/w");
        assert!(s.contains("'5 6'"), "{s}");
        assert!(
            s.contains("--out 'my out'/shard_\"${SLURM_ARRAY_TASK_ID}\""),
            "{s}"
        );
    }
}
