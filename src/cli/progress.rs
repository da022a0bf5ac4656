//! Progress on standard error while a long command works: drawn only where standard error is a
//! terminal (indicatif hides it otherwise), so a pipe or a log file gets the result lines alone.

use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle};

/// A bar over `len` steps of `what` (files, frames).
pub fn bar(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(&format!("{{bar:30}} {{pos}}/{{len}} {what}  {{elapsed}}  {{wide_msg}}"))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    // However the command ends, the bar leaves the terminal as it found it.
    let bar = bar.with_style(style).with_finish(ProgressFinish::AndClear);
    // A step that takes a while (one big file) still shows time passing.
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// A line said while a bar is drawn: above the bar, which is drawn again under it.
pub fn say_above(bar: &ProgressBar, line: &str) {
    if bar.is_hidden() {
        super::out::tell!("{line}");
    } else {
        bar.suspend(|| super::out::tell!("{line}"));
    }
}

/// A count of `what` done, where how many there will be is not known before the end.
pub fn counter(what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    let style =
        ProgressStyle::with_template(&format!("{{spinner}} {{prefix}} {{pos}} {what}  {{elapsed}}  {{wide_msg}}"))
            .unwrap_or_else(|_| ProgressStyle::default_spinner());
    let bar = bar.with_style(style).with_finish(ProgressFinish::AndClear);
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}
