//! What every command shares: the progress bar, parsers of option values, and how errors are
//! printed.

use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A command's result: its error is printed with its causes by `main`.
pub type CliResult = Result<(), Box<dyn std::error::Error>>;

/// A progress bar on stderr (hidden with `--quiet`).
pub fn progress_bar(quiet: bool) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(100), ProgressDrawTarget::stderr());
    if quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg:12} [{bar:30}] {percent:>3}%")
            .expect("template"),
    );
    bar.enable_steady_tick(Duration::from_millis(100));
    bar
}

/// `WIDTHxHEIGHT` in pixels, both positive.
pub fn parse_size(s: &str) -> Result<(usize, usize), String> {
    s.split_once('x')
        .and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)))
        .filter(|&(w, h): &(usize, usize)| w > 0 && h > 0)
        .ok_or_else(|| format!("`{s}`: expected WIDTHxHEIGHT in pixels, e.g. 640x480"))
}

/// `x,y` in mm.
pub fn parse_point_mm(s: &str) -> Result<[f64; 2], String> {
    let numbers: Option<Vec<f64>> = s.split(',').map(|v| v.trim().parse().ok()).collect();
    numbers
        .and_then(|v| <[f64; 2]>::try_from(v).ok())
        .ok_or_else(|| format!("`{s}`: expected two numbers x,y in mm"))
}

/// Prints `error` and its chain of causes on stderr.
pub fn print_error(error: &dyn std::error::Error) {
    eprintln!("error: {error}");
    let mut source = error.source();
    while let Some(cause) = source {
        eprintln!("  caused by: {cause}");
        source = cause.source();
    }
}
