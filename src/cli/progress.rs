//! Progress bars on the terminal; nothing when standard error is not a terminal.

use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;

/// Draws the stages of long work as progress bars.
pub struct Bars {
    bar: Mutex<Option<ProgressBar>>,
}

impl Bars {
    /// No bar yet; one appears with the first stage.
    pub fn new() -> Self {
        Bars {
            bar: Mutex::new(None),
        }
    }

    /// Removes the current bar.
    pub fn finish(&self) {
        if let Ok(mut bar) = self.bar.lock() {
            if let Some(b) = bar.take() {
                b.finish_and_clear();
            }
        }
    }
}

impl hybridmap_sim::Progress for Bars {
    fn stage(&self, name: &str, total: u64) {
        let Ok(mut bar) = self.bar.lock() else { return };
        if let Some(b) = bar.take() {
            b.finish_and_clear();
        }
        let b = ProgressBar::new(total);
        if let Ok(style) =
            ProgressStyle::with_template("{msg:>14} [{bar:40}] {pos}/{len} {elapsed}")
        {
            b.set_style(style.progress_chars("=> "));
        }
        b.set_message(name.to_string());
        *bar = Some(b);
    }

    fn advance(&self, n: u64) {
        if let Ok(bar) = self.bar.lock() {
            if let Some(b) = bar.as_ref() {
                b.inc(n);
            }
        }
    }
}
