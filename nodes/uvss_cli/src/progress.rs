//! Progress of the long commands on a terminal. indicatif hides a bar whose stderr is not a
//! terminal, so logs, pipes and tests get only the results.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps, labelled `what`.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    // The template is a constant: it parses, and if a future indicatif refused it the default
    // style is as good.
    if let Ok(style) = ProgressStyle::with_template("{msg:>12} [{bar:32}] {pos}/{len} ({elapsed})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_string());
    bar
}
