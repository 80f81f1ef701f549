//! Progress indicators on stderr, hidden when asked (`--quiet`, `--json`) or when stderr is not
//! a terminal, so scripted runs and pipes see no control characters.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

fn visible(hidden: bool) -> bool {
    !hidden && std::io::stderr().is_terminal()
}

/// A spinner with a message and the elapsed time.
pub(crate) fn spinner(hidden: bool) -> ProgressBar {
    if !visible(hidden) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(Duration::from_millis(120));
    bar
}

/// A bar over `len` items drawn with the indicatif `template`.
pub(crate) fn counter(hidden: bool, len: u64, template: &str) -> ProgressBar {
    if !visible(hidden) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
