//! Test support shared by the manta crates' tests.
//!
//! [`ScratchDir`]: a fresh directory under the system temp dir for one test, removed with
//! everything in it when the test is done with it — except when the test fails (the thread
//! is panicking), so that its files are there to look at.

use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty directory `manta-{tag}-{pid}-{n}` under the system temp dir (`n` counts the
/// directories of this process, so equal tags do not collide), removed when dropped unless
/// the thread is panicking. Derefs to its [`Path`].
#[derive(Debug)]
pub struct ScratchDir {
    path: PathBuf,
}

impl ScratchDir {
    /// Creates the directory (an old one of the same name is removed first).
    ///
    /// # Panics
    /// If the directory cannot be created (a test cannot go on without it).
    pub fn new(tag: &str) -> Self {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::SeqCst);
        let path = std::env::temp_dir().join(format!("manta-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("scratch directory {}: {e}", path.display()));
        ScratchDir { path }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Deref for ScratchDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for ScratchDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ScratchDir;

    #[test]
    fn a_scratch_dir_is_fresh_and_removed_when_dropped() {
        let (first, second) = (ScratchDir::new("testkit"), ScratchDir::new("testkit"));
        assert_ne!(first.path(), second.path());
        std::fs::write(first.join("a.txt"), "x").unwrap();
        std::fs::create_dir_all(first.join("nested/deeper")).unwrap();
        let kept = first.to_path_buf();
        assert!(kept.is_dir() && second.read_dir().unwrap().next().is_none());
        drop(first);
        assert!(!kept.exists(), "{} left behind", kept.display());
    }

    #[test]
    fn a_failing_test_keeps_its_scratch_dir() {
        let kept = std::thread::spawn(|| {
            let dir = ScratchDir::new("testkit-failing");
            let path = dir.to_path_buf();
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
                let _held = dir;
                panic!("the test fails");
            }));
            assert!(outcome.is_err());
            path
        })
        .join()
        .unwrap();
        assert!(kept.is_dir(), "{} was removed", kept.display());
        std::fs::remove_dir_all(&kept).unwrap();
    }
}
