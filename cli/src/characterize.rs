//! `microtexture characterize`: the instrument's metrological characteristics (ISO 25178-600)
//! for a device profile, on artefacts rendered with its lights and noise and reconstructed by
//! the default pipeline (`microtexture::sim::artefacts`, `microtexture::characteristics`), into
//! `characterization.json`; a summary on stdout.

use std::path::PathBuf;

use clap::Args;
use microtexture::characteristics::{Characterization, CHARACTERIZATION_FILE};
use microtexture::sim::artefacts::{characterize, CharacterizeOptions};
use microtexture::staging::{self, Staging};
use microtexture::Manifest;

use crate::ui::{parse_size, printable, progress_bar, CliResult};

#[derive(Args)]
pub struct CharacterizeArgs {
    /// The device profile (profile.json from `microtexture calibrate`): its lights, LED
    /// positions, pixel size and encoding.
    #[arg(long)]
    profile: PathBuf,
    /// Folder for characterization.json (default: the profile's folder, where `scan` and
    /// `reconstruct` look for it).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The camera's resolution, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    size: (usize, usize),
    /// The camera's image noise: standard deviation per channel and pixel, linear units (0 … 0.2;
    /// measure it as the RMS difference of two frames of one LED over √2).
    #[arg(long, default_value_t = 0.003)]
    noise_sigma: f32,
    /// The artefacts' grey albedo, linear (0.02 … 1).
    #[arg(long, default_value_t = 0.5)]
    albedo: f32,
    /// Seed of the rendered noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Replace an existing characterization.json.
    #[arg(long)]
    force: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: CharacterizeArgs) -> CliResult {
    let (profile, warnings) = Manifest::read_profile(&args.profile)?;
    for warning in warnings {
        eprintln!("warning: {}", printable(&warning));
    }
    let out = match args.out {
        Some(out) => out,
        None => match args.profile.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => parent.to_owned(),
            _ => PathBuf::from("."),
        },
    };
    let staging = Staging::new(&out, &[CHARACTERIZATION_FILE], args.force)?;
    let options = CharacterizeOptions {
        size: args.size,
        noise_sigma: args.noise_sigma,
        albedo: args.albedo,
        seed: args.seed,
    };
    let bar = progress_bar(args.quiet);
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((fraction * 100.0) as u64);
        bar.set_message(stage.to_string());
        true
    };
    let name = args.profile.display().to_string();
    let characterization = characterize(&profile, &name, &options, &mut progress)?;
    bar.finish_and_clear();
    staging::write_json(
        &staging.path(CHARACTERIZATION_FILE),
        &characterization.to_json(),
    )?;
    staging.commit()?;
    print!("{}", summary(&characterization));
    println!("written: {}", out.join(CHARACTERIZATION_FILE).display());
    Ok(())
}

/// The human summary: each characteristic with its unit.
fn summary(c: &Characterization) -> String {
    let um = |mm: f64| mm * 1e3;
    let mut s = format!(
        "{} at {} mm/pixel, {}×{} px, image noise σ {} (linear), solver {}, integration {}\n",
        c.profile, c.pixel_size_mm, c.size.0, c.size.1, c.noise_sigma, c.pipeline.0, c.pipeline.1
    );
    s += &format!(
        "measurement noise      {:.4} µm  (two flats, plane removed, difference / √2; one flat's Sq {:.4} µm; within the waveband {:.4} µm)\n",
        um(c.noise_mm),
        um(c.flat_residual_mm),
        um(c.noise_in_band_mm)
    );
    s += &format!(
        "flatness deviation     FLTt {:.4} µm, FLTq {:.4} µm  (mean of the two flats, plane removed)\n",
        um(c.flatness_t_mm),
        um(c.flatness_q_mm)
    );
    let period = c.amplitudes.first().map_or(f64::NAN, |a| a.period_mm);
    s += &format!(
        "amplification          {:.4}  (sinusoids of period {period} mm, {:.2} … {:.2} µm), linearity deviation {:.4} µm\n",
        c.line.coefficient,
        c.amplitudes.first().map_or(f64::NAN, |a| um(a.true_mm)),
        c.amplitudes.last().map_or(f64::NAN, |a| um(a.true_mm)),
        um(c.line.max_deviation)
    );
    s += &format!(
        "step height            {:.3} µm measured of {:.3} µm ({:+.2} %)\n",
        um(c.step_mm.1),
        um(c.step_mm.0),
        100.0 * (c.step_mm.1 / c.step_mm.0 - 1.0)
    );
    s += &match (c.period_limit_mm, c.period_limit_nesting_mm()) {
        (Some((p, true)), Some(n)) => format!(
            "lateral period limit   {p:.4} mm ({:.2} px; 50 % transmission) → nesting index {n} mm\n",
            p / c.pixel_size_mm
        ),
        (Some((p, false)), Some(n)) => format!(
            "lateral period limit   at most {p:.4} mm (every period rendered passed) → nesting index {n} mm\n"
        ),
        _ => "lateral period limit   none: even the longest period lost half its amplitude\n"
            .to_string(),
    };
    s += &format!(
        "trusted waveband       {} … {} mm (S- and L-filter nesting indexes)\n",
        c.waveband.short_mm,
        c.waveband
            .long_mm
            .map_or("none (field too small)".to_string(), |l| l.to_string())
    );
    s
}
