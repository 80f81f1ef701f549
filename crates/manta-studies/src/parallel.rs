//! Independent jobs of a study (the activation subsets of a fin, the designs of a sweep) on
//! several threads. The solvers are sequential (a factorisation of these sheets is faster on
//! one core than on two), so independent jobs are what fills a second core; each job's
//! assemblies get the job's share of the cores (one each when there are as many jobs as
//! cores).
//!
//! Each thread builds its own workspace (a sheet with its model and factorisations) once and
//! takes jobs from a shared counter; results come back to the calling thread as they finish.
//! A job's result depends only on the job, not on the thread or the order, so the output is
//! the same for any number of threads.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Threads for `jobs` independent jobs when `requested` are asked for (0: one per core),
/// at least one and at most one per job.
pub fn thread_count(requested: usize, jobs: usize) -> usize {
    let want = if requested == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        requested
    };
    want.clamp(1, jobs.max(1))
}

/// Runs `work(workspace, k)` for every job `k < jobs` on `threads` threads (one: on the calling
/// thread), each thread making its workspace once with `workspace()`. `finished(k, &result)`
/// runs on the calling thread as each job finishes; an error from it, or from a workspace,
/// stops handing out jobs (running ones finish) and is returned. The results are in job order.
pub fn run_jobs<W, R, E>(
    jobs: usize,
    threads: usize,
    workspace: impl Fn() -> Result<W, E> + Sync,
    work: impl Fn(&mut W, usize) -> R + Sync,
    finished: &mut dyn FnMut(usize, &R) -> Result<(), E>,
) -> Result<Vec<R>, E>
where
    R: Send,
    E: Send,
{
    let mut results: Vec<Option<R>> = (0..jobs).map(|_| None).collect();
    if jobs == 0 {
        return Ok(Vec::new());
    }
    if threads <= 1 {
        let mut w = workspace()?;
        for (k, slot) in results.iter_mut().enumerate() {
            let r = work(&mut w, k);
            finished(k, &r)?;
            *slot = Some(r);
        }
        return Ok(results.into_iter().flatten().collect());
    }
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let outcome = std::thread::scope(|scope| -> Result<(), E> {
        let (send, receive) = mpsc::channel::<Result<(usize, R), E>>();
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let share = (cores / threads).max(1);
        for _ in 0..threads.min(jobs) {
            let send = send.clone();
            let (next, stop, workspace, work) = (&next, &stop, &workspace, &work);
            scope.spawn(move || {
                manta_linalg::with_assembly_threads(share, || {
                    let mut w = match workspace() {
                        Ok(w) => w,
                        Err(e) => {
                            let _ = send.send(Err(e));
                            return;
                        }
                    };
                    while !stop.load(Ordering::Relaxed) {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= jobs {
                            break;
                        }
                        if send.send(Ok((k, work(&mut w, k)))).is_err() {
                            break;
                        }
                    }
                })
            });
        }
        drop(send);
        let mut first_error = None;
        for message in receive {
            if first_error.is_some() {
                continue;
            }
            let handled = message.and_then(|(k, r)| {
                finished(k, &r)?;
                results[k] = Some(r);
                Ok(())
            });
            if let Err(e) = handled {
                stop.store(true, Ordering::Relaxed);
                first_error.get_or_insert(e);
            }
        }
        first_error.map_or(Ok(()), Err)
    });
    outcome?;
    Ok(results.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_are_in_job_order_for_any_number_of_threads() {
        for threads in [1, 2, 3, 8] {
            let mut seen = Vec::new();
            let r = run_jobs(
                7,
                threads,
                || Ok::<_, String>(10),
                |w, k| *w * k,
                &mut |k, r| {
                    seen.push((k, *r));
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!(r, vec![0, 10, 20, 30, 40, 50, 60], "{threads} threads");
            seen.sort_unstable();
            assert_eq!(seen.len(), 7);
            assert!(seen.iter().all(|&(k, r)| r == 10 * k));
        }
    }

    #[test]
    fn each_thread_builds_one_workspace_and_jobs_run_once() {
        let built = AtomicUsize::new(0);
        let ran = AtomicUsize::new(0);
        run_jobs(
            20,
            3,
            || {
                built.fetch_add(1, Ordering::Relaxed);
                Ok::<_, String>(())
            },
            |_, _| {
                ran.fetch_add(1, Ordering::Relaxed);
            },
            &mut |_, _| Ok(()),
        )
        .unwrap();
        assert_eq!(built.load(Ordering::Relaxed), 3);
        assert_eq!(ran.load(Ordering::Relaxed), 20);
    }

    #[test]
    fn an_error_of_the_caller_or_a_workspace_stops_the_run_and_is_returned() {
        for threads in [1, 2] {
            let ran = AtomicUsize::new(0);
            let e = run_jobs(
                50,
                threads,
                || Ok::<_, String>(()),
                |_, k| {
                    ran.fetch_add(1, Ordering::Relaxed);
                    k
                },
                &mut |k, _| {
                    if k == 3 {
                        Err(format!("kept {k}"))
                    } else {
                        Ok(())
                    }
                },
            )
            .unwrap_err();
            assert_eq!(e, "kept 3");
            if threads == 1 {
                assert_eq!(ran.load(Ordering::Relaxed), 4);
            }
            let e = run_jobs(
                5,
                threads,
                || Err::<(), _>("no sheet".to_string()),
                |_, k| k,
                &mut |_, _| Ok(()),
            )
            .unwrap_err();
            assert_eq!(e, "no sheet");
        }
    }

    #[test]
    fn thread_count_is_between_one_and_the_number_of_jobs() {
        assert_eq!(thread_count(4, 2), 2);
        assert_eq!(thread_count(1, 8), 1);
        assert_eq!(thread_count(3, 0), 1);
        assert!(thread_count(0, 64) >= 1);
    }
}
