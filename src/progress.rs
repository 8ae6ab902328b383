//! The progress bar that every long stage shows (hidden when the run is quiet).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps labelled `message`; hidden when `quiet`.
pub fn progress_bar(len: u64, message: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len).with_message(message.to_string());
    bar.set_style(
        ProgressStyle::with_template("{msg:>20} [{bar:30}] {pos}/{len} {per_sec} ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}
