//! `microtexture calibrate …`: chrome-ball lights, near-field LED positions, flat field — each
//! writing a device profile (`profile.json`) that `reconstruct --profile` and `capture.json`
//! share.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use microtexture::calibrate::flat_field::DEFAULT_DEGREE;
use microtexture::calibrate::{self, DeviceDescription, ProfileDestination, ProfileOutput};
use microtexture::heightfield::check_pixel_size_mm;
use microtexture::Encoding;

use crate::ui::{printable, CliResult};

#[derive(Subcommand)]
pub enum CalibrateCommand {
    /// Light directions from chrome-ball images (one per light, in natural file-name order);
    /// writes calibration.json with a `lights` array ready for capture.json, and with
    /// --profile a device profile of distant lights.
    Lights(LightsArgs),
    /// Near-field LED positions from chrome-ball captures at two or more places in the field
    /// (the ball resting on the sample plane); writes a profile with `point_lights`.
    Ring(RingArgs),
    /// Per-LED flat field from a capture of a white card taken with the profile's device;
    /// adds `flat_field` to the profile.
    Flat(FlatArgs),
}

/// What a new device profile needs beyond the lights.
#[derive(Args)]
pub struct ProfileArgs {
    /// Object-space size of one pixel, mm.
    #[arg(long)]
    pixel_size_mm: Option<f64>,
    /// Encoding of the device's images: `srgb` or `linear`.
    #[arg(long, default_value = "srgb")]
    encoding: Encoding,
    /// Name of the device's dark frame (all LEDs off), if its captures have one.
    #[arg(long)]
    dark: Option<String>,
    /// Replace existing output files.
    #[arg(long)]
    force: bool,
}

#[derive(Args)]
pub struct LightsArgs {
    /// Folder of chrome-ball images; files whose name contains "mask" or "dark" are not lights.
    sphere_dir: PathBuf,
    /// Silhouette mask of the ball (0/255, same size); without it the ball is found in the
    /// per-pixel maximum (or, for a dark ball, minimum) of the images.
    #[arg(long)]
    mask: Option<PathBuf>,
    /// Where to write the calibration (default: SPHERE_DIR/calibration.json).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write a device profile of these lights here (needs --pixel-size-mm).
    #[arg(long)]
    profile: Option<PathBuf>,
    #[command(flatten)]
    device: ProfileArgs,
}

#[derive(Args)]
pub struct RingArgs {
    /// Two or more folders of chrome-ball images, the ball at a different place in each, the
    /// same image names (one per LED) in every folder. A folder may hold the ball's silhouette
    /// mask (0/255, white on the ball): an image whose name contains "mask", needed where the
    /// sample around the ball is lit as brightly as the ball (a second, low ring).
    #[arg(required = true, num_args = 2..)]
    sphere_dirs: Vec<PathBuf>,
    /// Diameter of the chrome ball, mm.
    #[arg(long)]
    ball_diameter_mm: f64,
    /// The device profile to write.
    #[arg(long)]
    profile: PathBuf,
    /// Where to write the calibration details (default: calibration.json beside the profile).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    device: ProfileArgs,
}

#[derive(Args)]
pub struct FlatArgs {
    /// Folder of white-card images named as in the profile (with its dark frame, if any).
    white_dir: PathBuf,
    /// The device profile whose lights the images were taken with.
    #[arg(long)]
    profile: PathBuf,
    /// Total degree of the per-LED polynomial gain (0–8).
    #[arg(long, default_value_t = DEFAULT_DEGREE)]
    degree: usize,
    /// Where to write the profile with its flat field.
    #[arg(
        long,
        required_unless_present = "in_place",
        conflicts_with = "in_place"
    )]
    out: Option<PathBuf>,
    /// Write the flat field into --profile itself instead of --out.
    #[arg(long)]
    in_place: bool,
    /// Replace an existing --out file.
    #[arg(long)]
    force: bool,
}

pub fn run(command: CalibrateCommand) -> CliResult {
    match command {
        CalibrateCommand::Lights(args) => run_lights(args),
        CalibrateCommand::Ring(args) => run_ring(args),
        CalibrateCommand::Flat(args) => run_flat(args),
    }
}

/// The device's pixel size, which every profile needs.
fn pixel_size_mm(device: &ProfileArgs) -> Result<f64, Box<dyn std::error::Error>> {
    let pixel_size_mm = device
        .pixel_size_mm
        .filter(|&p| check_pixel_size_mm(p).is_ok());
    Ok(pixel_size_mm.ok_or(
        "--pixel-size-mm: a device profile needs the positive object-space pixel size in mm",
    )?)
}

/// The device the profile describes, from the arguments.
fn device_of(device: &ProfileArgs) -> Result<DeviceDescription, Box<dyn std::error::Error>> {
    Ok(DeviceDescription {
        pixel_size_mm: pixel_size_mm(device)?,
        encoding: device.encoding,
        dark: device.dark.clone(),
    })
}

fn run_lights(args: LightsArgs) -> CliResult {
    let device = match &args.profile {
        // The pixel size is checked before the work, not after it.
        Some(_) => Some(device_of(&args.device)?),
        None => None,
    };
    let profile = args
        .profile
        .as_deref()
        .zip(device.as_ref())
        .map(|(path, device)| ProfileOutput { path, device });
    let written = calibrate::calibrate_lights_into(
        &args.sphere_dir,
        args.mask.as_deref(),
        args.out.as_deref(),
        profile,
        args.device.force,
    )?;
    let calibration = &written.calibration;
    for ((image, direction), confidence) in written
        .images
        .iter()
        .zip(&calibration.directions)
        .zip(&calibration.confidence)
    {
        eprintln!(
            "{image}: direction [{:.4}, {:.4}, {:.4}], confidence {confidence:.2}",
            direction[0], direction[1], direction[2]
        );
    }
    let circle = calibration.circle;
    eprintln!(
        "ball at ({:.2}, {:.2}) px, radius {:.2} px; wrote {}",
        circle.centre_px[0],
        circle.centre_px[1],
        circle.radius_px,
        written.calibration_file.display()
    );
    if let Some(path) = &args.profile {
        eprintln!("wrote the device profile {}", path.display());
    }
    Ok(())
}

fn run_ring(args: RingArgs) -> CliResult {
    let device = device_of(&args.device)?;
    let dirs: Vec<&Path> = args.sphere_dirs.iter().map(PathBuf::as_path).collect();
    let written = calibrate::calibrate_ring_into(
        &dirs,
        args.ball_diameter_mm,
        ProfileOutput {
            path: &args.profile,
            device: &device,
        },
        args.out.as_deref(),
        args.device.force,
    )?;
    let ring = &written.ring;
    for (dir, mask) in dirs.iter().zip(&written.masks) {
        match mask {
            Some(mask) => eprintln!(
                "{}: the ball's silhouette from {}",
                dir.display(),
                mask.display()
            ),
            None => eprintln!("{}: the ball's silhouette from the images", dir.display()),
        }
    }
    for (k, image) in written.images.iter().enumerate() {
        let [x, y, z] = ring.positions_mm[k];
        eprintln!(
            "{image}: LED at ({x:.3}, {y:.3}, {z:.3}) mm; rays {:.3} mm RMS from it, {:.1}° apart",
            ring.ray_rms_mm[k], ring.ray_spread_deg[k]
        );
    }
    eprintln!(
        "wrote {} and the device profile {}",
        written.calibration_file.display(),
        args.profile.display()
    );
    Ok(())
}

fn run_flat(args: FlatArgs) -> CliResult {
    let destination = match &args.out {
        Some(out) => ProfileDestination::File(out),
        None => ProfileDestination::InPlace,
    };
    let written = calibrate::calibrate_flat_into(
        &args.white_dir,
        &args.profile,
        args.degree,
        destination,
        args.force,
    )?;
    for warning in &written.warnings {
        eprintln!("warning: {}", printable(warning));
    }
    let field = written.profile.flat_field.as_ref().expect("fitted");
    for ((image, coefficients), residual) in written
        .profile
        .images
        .iter()
        .zip(&field.coefficients)
        .zip(&written.residual_percent)
    {
        eprintln!(
            "{image}: mean gain {:.3}, fit residual {residual:.2} % RMS",
            coefficients[0]
        );
    }
    eprintln!(
        "wrote the degree-{} flat field into {}",
        args.degree,
        written.profile_file.display()
    );
    Ok(())
}
