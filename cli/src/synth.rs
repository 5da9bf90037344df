//! `microtexture synth`: a capture folder of a known synthetic surface, with its ground truth.

use std::path::PathBuf;

use clap::builder::TypedValueParser;
use clap::Args;
use microtexture::budget::{self, admit, bytes, Estimate, PROCESS_BYTES};
use microtexture::formats::maps::BitDepth;
use microtexture::lights::Ring;
use microtexture::sim;
use microtexture::{Encoding, LightModel};

use crate::ui::{parse_point_mm, parse_rgb, CliResult};

#[derive(Args)]
pub struct SynthArgs {
    /// Output capture folder.
    #[arg(long)]
    out: PathBuf,
    /// Surface: twill, sandpaper, fdm, jacquard, white-card.
    #[arg(long, default_value = "twill")]
    surface: sim::Surface,
    /// Image width, pixels (2 to 65536).
    #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(2..=65536).map(|v| v as usize))]
    width: usize,
    /// Image height, pixels (2 to 65536).
    #[arg(long, default_value_t = 480, value_parser = clap::value_parser!(u32).range(2..=65536).map(|v| v as usize))]
    height: usize,
    /// Object-space size of one pixel, mm.
    #[arg(long, default_value_t = 0.015)]
    pixel_size_mm: f64,
    /// Light model: `ring` (near-field LEDs) or `distant`.
    #[arg(long, default_value = "ring")]
    lights: String,
    /// Number of LEDs / lights (3 or more: fewer cannot determine a normal).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(3..=256).map(|v| v as usize))]
    count: usize,
    /// Ring radius from the optical axis, mm.
    #[arg(long, default_value_t = 10.25)]
    ring_radius_mm: f64,
    /// Ring height above the sample plane, mm.
    #[arg(long, default_value_t = 20.0)]
    ring_height_mm: f64,
    /// Add a second ring of `--count` LEDs at this radius, mm (with --ring2-height-mm; e.g. 12
    /// and 10: a lower, wider ring), its LEDs half a step round from the first ring's; the
    /// capture states `rings`, LEDs numbered ring after ring.
    #[arg(long, requires = "ring2_height_mm")]
    ring2_radius_mm: Option<f64>,
    /// Height of the second ring above the sample plane, mm (with --ring2-radius-mm).
    #[arg(long, requires = "ring2_radius_mm")]
    ring2_height_mm: Option<f64>,
    /// Elevation of distant lights above the sample plane, degrees (above 0, below 90: at 90
    /// all lights coincide).
    #[arg(long, default_value_t = 60.0, value_parser = parse_elevation_deg)]
    elevation_deg: f64,
    /// Image encoding: `srgb` or `linear`.
    #[arg(long, default_value = "srgb")]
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
    #[arg(long, value_parser = parse_point_mm::<2>)]
    chrome_ball_at_mm: Option<[f64; 2]>,
    /// Diameter of the chrome ball, mm.
    #[arg(long, default_value_t = 3.0)]
    chrome_ball_diameter_mm: f64,
    /// Recolour the surface to this linear RGB albedo (r,g,b in 0..1), keeping its brightness
    /// pattern, e.g. `0.30,0.15,0.07` (brown leather) or `0.30,0.29,0.27` (near-grey).
    #[arg(long, value_parser = parse_rgb)]
    albedo_rgb: Option<[f64; 3]>,
    /// Turn the sample on the stage by this many degrees counter-clockwise (before --move-mm).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    turn_deg: f64,
    /// Move the sample on the stage by x,y mm (x right, y up): a later scan of the same sample
    /// put back a little displaced.
    #[arg(long, value_parser = parse_point_mm::<2>, default_value = "0,0", allow_hyphen_values = true)]
    move_mm: [f64; 2],
    /// Press a round dent into the sample centred here (x,y in mm in the unmoved sample's frame).
    #[arg(long, value_parser = parse_point_mm::<2>, allow_hyphen_values = true)]
    dent_at_mm: Option<[f64; 2]>,
    /// The dent's radius, mm.
    #[arg(long, default_value_t = 0.5)]
    dent_radius_mm: f64,
    /// The dent's depth at its centre, µm.
    #[arg(long, default_value_t = 2.0)]
    dent_depth_um: f64,
    /// Seed of the surface instance and of the noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Replace existing files.
    #[arg(long)]
    force: bool,
}

fn parse_elevation_deg(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|e| *e > 0.0 && *e < 90.0)
        .ok_or_else(|| format!("`{s}`: expected an angle above 0 and below 90 degrees"))
}

/// Bytes per pixel of a rendering beside its images: the surface's height, normals and albedo
/// in f64 and f32, and its ground-truth maps.
const SYNTH_BYTES_PER_PIXEL: f64 = 96.0;

pub fn run(args: SynthArgs) -> CliResult {
    let ring = Ring {
        count: args.count,
        radius_mm: args.ring_radius_mm,
        height_mm: args.ring_height_mm,
        first_azimuth_deg: 0.0,
    };
    let mut rings = vec![ring];
    if let (Some(radius_mm), Some(height_mm)) = (args.ring2_radius_mm, args.ring2_height_mm) {
        rings.push(Ring {
            radius_mm,
            height_mm,
            first_azimuth_deg: 180.0 / args.count as f64,
            ..ring
        });
    }
    let lights = match args.lights.as_str() {
        "ring" if args.ring_jitter_mm > 0.0 => {
            sim::jittered_rings(&rings, args.ring_jitter_mm, args.seed)
        }
        "ring" if rings.len() > 1 => LightModel::Rings(rings),
        "ring" => LightModel::Ring(ring),
        "distant" if rings.len() > 1 => {
            return Err("--ring2-radius-mm: a second ring needs `--lights ring`".into())
        }
        "distant" => LightModel::Distant {
            directions: sim::ring_like_distant_directions(args.count, args.elevation_deg),
        },
        other => {
            return Err(format!(
                "--lights: unknown light model `{other}`: expected `ring` or `distant`"
            )
            .into())
        }
    };
    let bit_depth = match args.bit_depth {
        8 => BitDepth::Eight,
        16 => BitDepth::Sixteen,
        other => {
            return Err(format!("--bit-depth: {other} is not supported: expected 8 or 16").into())
        }
    };
    let spec = sim::CaptureSpec {
        surface: args.surface,
        surface_seed: args.seed,
        feature_scale: 1.0,
        width: args.width,
        height: args.height,
        pixel_size_mm: args.pixel_size_mm,
        lights,
        render: sim::RenderOptions {
            cast_shadows: args.shadows,
            specular: (args.specular > 0.0).then_some(sim::Specular {
                strength: args.specular,
                shininess: args.shininess,
            }),
            microfacet: None,
            noise_sigma: args.noise,
            ambient: args.ambient,
            seed: args.seed,
            led_response: sim::LedResponse {
                gain_spread: args.led_gain_spread,
                lobe_exponent: args.led_lobe_exponent,
                vignetting: args.vignetting,
                seed: args.seed,
            },
        },
        encoding: args.encoding,
        bit_depth,
        dark_frame: args.dark,
        chrome_ball: args.chrome_ball_at_mm.map(|centre_mm| sim::ChromeBall {
            centre_mm,
            diameter_mm: args.chrome_ball_diameter_mm,
        }),
        albedo_rgb: args.albedo_rgb,
        turned_deg: args.turn_deg,
        moved_mm: args.move_mm,
        dents: args
            .dent_at_mm
            .map(|centre_mm| sim::Dent {
                centre_mm,
                radius_mm: args.dent_radius_mm,
                depth_mm: args.dent_depth_um * 1e-3,
            })
            .into_iter()
            .collect(),
    };
    // The surface and its ground truth, one rendered image at a time per thread with its
    // encoding: a bound that refuses sizes no machine renders, before any work.
    let images = spec.lights.len() + usize::from(args.dark);
    admit(
        &Estimate::new(
            format!(
                "rendering {images} images of {}×{} px",
                args.width, args.height
            ),
            bytes(
                args.width.saturating_mul(args.height),
                SYNTH_BYTES_PER_PIXEL + 24.0 * (budget::threads() + 1) as f64,
            ),
        )
        .plus(PROCESS_BYTES),
    )?;
    sim::write_capture(&spec, &args.out, args.force)?;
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
