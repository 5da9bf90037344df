//! The `microtexture` command-line tool: a thin layer over the `microtexture` library that
//! parses arguments, shows progress, and reports errors.

mod bench;
mod calibrate;
mod device;
mod eval;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use microtexture::capture::{Capture, Encoding};
use microtexture::export::{write_outputs, ExportOptions};
use microtexture::integrate::Integration;
use microtexture::maps::NormalConvention;
use microtexture::mesh::MeshOptions;
use microtexture::pipeline::{reconstruct, ReconstructOptions, Timings};
use microtexture::solve::Solver;
use microtexture::synth;

#[derive(Parser)]
#[command(
    name = "microtexture",
    version,
    about = "3D micro-texture scanning by photometric stereo"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reconstruct normals, albedo, height and meshes from a capture folder.
    Reconstruct(ReconstructArgs),
    /// Render a capture folder of a known synthetic surface (with ground truth).
    Synth(SynthArgs),
    /// Time each stage on synthetic inputs against a numpy/scipy baseline.
    Bench(bench::BenchArgs),
    /// Mean angular error and solve time of every solver on DiLiGenT (and bunny) objects.
    EvalDiligent(eval::EvalArgs),
    /// Calibrate the device.
    #[command(subcommand)]
    Calibrate(calibrate::CalibrateCommand),
    /// List serial ports (and which one is the LED ring) and cameras.
    Devices,
    /// Scan a sample with the LED ring and the camera into a capture folder.
    Scan(device::ScanArgs),
}

#[derive(Args)]
struct ReconstructArgs {
    /// Capture folder holding capture.json and the images.
    capture: PathBuf,
    /// Device profile (profile.json) describing a folder of images without capture.json.
    #[arg(long)]
    profile: Option<PathBuf>,
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Photometric stereo: `least-squares` or `robust` (shadows and highlights rejected).
    #[arg(long, default_value = "least-squares")]
    solver: Solver,
    /// Normal integration: `poisson` (least squares, Neumann boundary), `weighted-poisson`
    /// (weighted by the solve's confidence) or `frankot-chellappa` (periodic Fourier).
    #[arg(long, default_value = "poisson")]
    integration: Integration,
    /// Remove the least-squares plane from the height (default: only the mean).
    #[arg(long)]
    remove_plane: bool,
    /// Normal-map PNG convention: `opengl` (+Y up) or `directx` (Y flipped).
    #[arg(long, default_value = "opengl")]
    normal_convention: NormalConvention,
    /// Use every N-th pixel row and column for the meshes.
    #[arg(long, default_value_t = 1)]
    mesh_step: usize,
    /// Override the capture's `encoding` (`srgb` or `linear`).
    #[arg(long, value_parser = parse_encoding)]
    encoding: Option<Encoding>,
    /// Replace existing outputs.
    #[arg(long)]
    force: bool,
    /// No progress or summary on stderr.
    #[arg(long)]
    quiet: bool,
}

pub(crate) fn parse_encoding(s: &str) -> Result<Encoding, String> {
    match s {
        "srgb" => Ok(Encoding::Srgb),
        "linear" => Ok(Encoding::Linear),
        other => Err(format!(
            "unknown encoding `{other}`: expected `srgb` or `linear`"
        )),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Reconstruct(args) => run_reconstruct(args),
        Command::Synth(args) => run_synth(args),
        Command::Bench(args) => bench::run(args),
        Command::EvalDiligent(args) => eval::run(args),
        Command::Calibrate(command) => calibrate::run(command),
        Command::Devices => device::run_devices(),
        Command::Scan(args) => device::run_scan(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error}");
            let mut source = std::error::Error::source(&*error);
            while let Some(cause) = source {
                eprintln!("  caused by: {cause}");
                source = cause.source();
            }
            ExitCode::FAILURE
        }
    }
}

pub(crate) type CliResult = Result<(), Box<dyn std::error::Error>>;

pub(crate) fn progress_bar(quiet: bool) -> ProgressBar {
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

fn run_reconstruct(args: ReconstructArgs) -> CliResult {
    let bar = progress_bar(args.quiet);
    let mut decode = Timings::default();
    bar.set_message("decode");
    let mut capture = decode.time("decode", || match &args.profile {
        Some(profile) => Capture::open_with_profile(&args.capture, profile),
        None => Capture::open(&args.capture),
    })?;
    if let Some(encoding) = args.encoding {
        capture.set_encoding(encoding);
    }
    for warning in capture.warnings() {
        bar.suspend(|| eprintln!("warning: {warning}"));
    }
    let options = ReconstructOptions {
        solver: args.solver,
        integration: args.integration,
        remove_plane: args.remove_plane,
    };
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((10.0 + fraction * 60.0) as u64);
        bar.set_message(stage.to_string());
        true
    };
    let reconstruction = reconstruct(&capture, &options, &mut progress)?;
    bar.set_message("write");
    bar.set_position(70);
    let export = ExportOptions {
        normal_convention: args.normal_convention,
        mesh: MeshOptions {
            step: args.mesh_step,
            ..MeshOptions::default()
        },
        replace: args.force,
    };
    let report = write_outputs(&args.out, &capture, &reconstruction, &decode, &export)?;
    bar.finish_and_clear();
    if !args.quiet {
        eprintln!(
            "{}×{} px at {} mm/px: height {:.4} … {:.4} mm; {:.0} ms; outputs in {}",
            capture.width(),
            capture.height(),
            capture.manifest().pixel_size_mm,
            report.height_min_mm,
            report.height_max_mm,
            report.total_ms,
            args.out.display()
        );
    }
    Ok(())
}

#[derive(Args)]
struct SynthArgs {
    /// Output capture folder.
    #[arg(long)]
    out: PathBuf,
    /// Surface: twill, sandpaper, fdm, jacquard, white-card.
    #[arg(long, default_value = "twill")]
    surface: synth::Surface,
    #[arg(long, default_value_t = 640)]
    width: usize,
    #[arg(long, default_value_t = 480)]
    height: usize,
    /// Object-space size of one pixel, mm.
    #[arg(long, default_value_t = 0.015)]
    pixel_size_mm: f64,
    /// Light model: `ring` (near-field LEDs) or `distant`.
    #[arg(long, default_value = "ring")]
    lights: String,
    /// Number of LEDs / lights.
    #[arg(long, default_value_t = 8)]
    count: usize,
    /// Ring radius from the optical axis, mm.
    #[arg(long, default_value_t = 10.25)]
    ring_radius_mm: f64,
    /// Ring height above the sample plane, mm.
    #[arg(long, default_value_t = 20.0)]
    ring_height_mm: f64,
    /// Elevation of distant lights above the sample plane, degrees.
    #[arg(long, default_value_t = 60.0)]
    elevation_deg: f64,
    /// Image encoding: `srgb` or `linear`.
    #[arg(long, default_value = "srgb", value_parser = parse_encoding)]
    encoding: Encoding,
    /// Bits per sample: 8 or 16.
    #[arg(long, default_value_t = 8)]
    bit_depth: u8,
    /// Standard deviation of additive sensor noise, linear units (0..1).
    #[arg(long, default_value_t = 0.002)]
    noise: f32,
    /// Render cast shadows.
    #[arg(long)]
    shadows: bool,
    /// Blinn–Phong highlight strength (0 = matte).
    #[arg(long, default_value_t = 0.0)]
    specular: f32,
    /// Blinn–Phong exponent.
    #[arg(long, default_value_t = 40.0)]
    shininess: f32,
    /// Constant ambient light in every image, linear units; use with --dark.
    #[arg(long, default_value_t = 0.0)]
    ambient: f32,
    /// Also write a dark frame (all LEDs off).
    #[arg(long)]
    dark: bool,
    /// Move each ring LED by a random offset of this standard deviation per axis, mm, and
    /// state the moved positions as `point_lights` (a ring as built, not as drawn).
    #[arg(long, default_value_t = 0.0)]
    ring_jitter_mm: f64,
    /// LED brightness differences: each LED 1 ± up to this fraction (e.g. 0.2 = ±20 %).
    #[arg(long, default_value_t = 0.0)]
    led_gain_spread: f64,
    /// LED emission lobe cos^m θ from the LED's axis (straight down); 0 = isotropic.
    #[arg(long, default_value_t = 0.0)]
    led_lobe_exponent: f64,
    /// Lens vignetting: the fraction of light lost at the image corners.
    #[arg(long, default_value_t = 0.0)]
    vignetting: f64,
    /// Put a chrome ball resting on the surface here (x,y in mm from the optical axis);
    /// writes no ground truth then.
    #[arg(long, value_parser = parse_point_mm)]
    chrome_ball_at_mm: Option<[f64; 2]>,
    /// Diameter of the chrome ball, mm.
    #[arg(long, default_value_t = 3.0)]
    chrome_ball_diameter_mm: f64,
    /// Seed of the surface instance and of the noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Replace existing files.
    #[arg(long)]
    force: bool,
}

fn parse_point_mm(s: &str) -> Result<[f64; 2], String> {
    let numbers: Option<Vec<f64>> = s.split(',').map(|v| v.trim().parse().ok()).collect();
    numbers
        .and_then(|v| <[f64; 2]>::try_from(v).ok())
        .ok_or_else(|| format!("`{s}`: expected two numbers x,y in mm"))
}

fn run_synth(args: SynthArgs) -> CliResult {
    let ring = microtexture::lights::Ring {
        count: args.count,
        radius_mm: args.ring_radius_mm,
        height_mm: args.ring_height_mm,
        first_azimuth_deg: 0.0,
    };
    let lights = match args.lights.as_str() {
        "ring" if args.ring_jitter_mm > 0.0 => {
            synth::SynthLights::jittered_ring(&ring, args.ring_jitter_mm, args.seed)
        }
        "ring" => synth::SynthLights::Ring(ring),
        "distant" => synth::SynthLights::Distant {
            directions: synth::ring_like_distant_directions(args.count, args.elevation_deg),
        },
        other => {
            return Err(format!(
                "--lights: unknown light model `{other}`: expected `ring` or `distant`"
            )
            .into())
        }
    };
    let bit_depth = match args.bit_depth {
        8 => synth::BitDepth::Eight,
        16 => synth::BitDepth::Sixteen,
        other => {
            return Err(format!("--bit-depth: {other} is not supported: expected 8 or 16").into())
        }
    };
    let spec = synth::CaptureSpec {
        surface: args.surface,
        surface_seed: args.seed,
        width: args.width,
        height: args.height,
        pixel_size_mm: args.pixel_size_mm,
        lights,
        render: synth::RenderOptions {
            cast_shadows: args.shadows,
            specular: (args.specular > 0.0).then_some(synth::Specular {
                strength: args.specular,
                shininess: args.shininess,
            }),
            noise_sigma: args.noise,
            ambient: args.ambient,
            seed: args.seed,
            led_response: synth::LedResponse {
                gain_spread: args.led_gain_spread,
                lobe_exponent: args.led_lobe_exponent,
                vignetting: args.vignetting,
                seed: args.seed,
            },
        },
        encoding: args.encoding,
        bit_depth,
        dark_frame: args.dark,
        chrome_ball: args.chrome_ball_at_mm.map(|centre_mm| synth::ChromeBall {
            centre_mm,
            diameter_mm: args.chrome_ball_diameter_mm,
        }),
    };
    synth::write_capture(&spec, &args.out, args.force)?;
    if spec.chrome_ball.is_some() {
        eprintln!(
            "wrote {}; its capture.json states the true lights",
            args.out.display()
        );
    } else {
        eprintln!(
            "wrote {} with ground truth in {}",
            args.out.display(),
            args.out.join("ground_truth").display()
        );
    }
    Ok(())
}
