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

/// `N` numbers in mm separated by commas: a point `x,y` or `x,y,z`.
pub fn parse_point_mm<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let numbers: Option<Vec<f64>> = s.split(',').map(|v| v.trim().parse().ok()).collect();
    numbers
        .and_then(|v| <[f64; N]>::try_from(v).ok())
        .ok_or_else(|| {
            let names = ["x", "y", "z"][..N.min(3)].join(",");
            format!("`{s}`: expected {N} numbers {names} in mm")
        })
}

/// A linear RGB triple `r,g,b`, each in 0..=1.
pub fn parse_rgb(s: &str) -> Result<[f64; 3], String> {
    let numbers: Option<Vec<f64>> = s.split(',').map(|v| v.trim().parse().ok()).collect();
    numbers
        .and_then(|v| <[f64; 3]>::try_from(v).ok())
        .filter(|rgb| rgb.iter().all(|c| (0.0..=1.0).contains(c)))
        .ok_or_else(|| format!("`{s}`: expected 3 numbers r,g,b in 0..1 (linear RGB)"))
}

/// Prints `error` and its chain of causes on stderr, with what the user can do on the command
/// line (the library's messages carry no command-line wording).
pub fn print_error(error: &(dyn std::error::Error + 'static)) {
    let mut shown = error.to_string();
    eprintln!("error: {}", printable(&shown));
    let mut source = error.source();
    while let Some(cause) = source {
        // The library's messages already include their cause (e.g. the OS error of an I/O one).
        let text = cause.to_string();
        if !shown.contains(&text) {
            eprintln!("  caused by: {}", printable(&text));
            shown = text;
        }
        source = cause.source();
    }
    match error.downcast_ref() {
        Some(microtexture::Error::OutputExists { .. }) => {
            eprintln!("  (pass --force to replace it)")
        }
        Some(microtexture::Error::Budget { .. }) => {
            eprintln!("  (raise the budget with --max-decode-mib if the input is what you meant)")
        }
        _ => {}
    }
}

/// `text` with control characters escaped (`\u{1b}`), so file names from a manifest cannot
/// drive the terminal.
pub fn printable(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// On SIGINT or SIGTERM: removes the staging folders of the run, then exits with 130, so an
/// interrupted command leaves no partial output.
pub fn remove_staging_on_interrupt() -> CliResult {
    ctrlc::set_handler(|| {
        microtexture::staging::abandon_active();
        std::process::exit(130);
    })
    .map_err(|e| format!("cannot install the Ctrl-C handler: {e}"))?;
    Ok(())
}

/// A library parameter error in the command line's terms: a parameter of `options` (named as
/// its option with `_` as `-`, e.g. `tile_mm` → `--tile-mm`) or of `renamed` (library name,
/// option) is reported as that option; any other error is unchanged.
pub fn option_error(
    error: microtexture::Error,
    options: &[&str],
    renamed: &[(&str, &str)],
) -> Box<dyn std::error::Error> {
    if let microtexture::Error::Parameter { name, message } = &error {
        if options.contains(name) {
            return format!("--{}: {message}", name.replace('_', "-")).into();
        }
        if let Some((_, option)) = renamed.iter().find(|(from, _)| from == name) {
            return format!("{option}: {message}").into();
        }
    }
    error.into()
}

/// Any texture source (a texture or capture folder, an instrument file) for a command that needs
/// every height: its non-measured points filled by Laplace interpolation, said on stderr.
pub fn open_complete_texture(
    path: &std::path::Path,
) -> microtexture::Result<microtexture::Texture> {
    use microtexture::formats::source::{open_complete_texture, OpenOptions};
    let (texture, fill) = open_complete_texture(path, &OpenOptions::default())?;
    if let Some(fill) = fill {
        eprintln!(
            "{}: {} non-measured points filled by Laplace interpolation",
            path.display(),
            fill.points
        );
    }
    Ok(texture)
}
