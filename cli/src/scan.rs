//! `microtexture scan`: the LED ring and the camera, real or simulated, driven by
//! `microtexture::scan`, into a capture folder (and optionally its reconstruction).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use clap::builder::TypedValueParser;
use clap::Args;
use microtexture::export::{claim_outputs, reconstruct_into, ExportOptions};
use microtexture::scan::{scan_devices, Devices, ScanSettings};
use microtexture::sim::camera::CameraFault;
use microtexture::sim::ring::RingFault;
use microtexture::sim::Surface;
use microtexture::{Manifest, ReconstructOptions, Timings};

use crate::ui::{parse_size, printable, progress_bar, CliResult};

#[derive(Args)]
pub struct ScanArgs {
    /// The device profile (profile.json from `microtexture calibrate`).
    #[arg(long)]
    profile: PathBuf,
    /// The capture folder to write.
    #[arg(long)]
    out: PathBuf,
    /// Serial port of the LED ring, or `auto` for the first port that answers the handshake.
    #[arg(long, default_value = "auto")]
    ring: String,
    /// Camera index or a part of its name (needs a build with `--features camera`).
    #[arg(long, default_value = "0")]
    camera: String,
    /// Requested camera resolution, e.g. 640x480 (default: the camera's highest).
    #[arg(long, value_parser = parse_size)]
    resolution: Option<(usize, usize)>,
    /// Frames always discarded after each LED change.
    #[arg(long, default_value_t = ScanSettings::default().settle_frames, value_parser = clap::value_parser!(u16).range(0..=1000).map(usize::from))]
    settle_frames: usize,
    /// Further frames discarded at most while the image still changes (0: no check).
    #[arg(long, default_value_t = ScanSettings::default().max_settle_frames, value_parser = clap::value_parser!(u16).range(0..=1000).map(usize::from))]
    max_settle_frames: usize,
    /// Frames averaged into each image.
    #[arg(long, default_value_t = ScanSettings::default().average_frames, value_parser = clap::value_parser!(u16).range(1..=1000).map(usize::from))]
    average_frames: usize,
    /// LED brightness, 1–255 (white).
    #[arg(long, default_value_t = 255, value_parser = clap::value_parser!(u8).range(1..))]
    brightness: u8,
    /// Also reconstruct the scan into this folder.
    #[arg(long)]
    reconstruct: Option<PathBuf>,
    /// Without hardware: a simulated ring and a camera rendering this synthetic surface
    /// (twill, sandpaper, fdm, jacquard, white-card) under the profile's lights.
    #[arg(long)]
    simulate: Option<Surface>,
    /// Image size of the simulated camera.
    #[arg(long, default_value = "640x480", value_parser = parse_size)]
    simulate_size: (usize, usize),
    /// Replace existing files.
    #[arg(long)]
    force: bool,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: ScanArgs) -> CliResult {
    let (profile, warnings) = Manifest::read_profile(&args.profile)?;
    for warning in warnings {
        eprintln!("warning: {}", printable(&warning));
    }
    let cancelled = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancelled);
    // The first Ctrl-C asks the scan to stop between frames and switch the LEDs off; a second
    // one quits at once (the ring's watchdog then switches off).
    crate::ui::cancel_on_first_interrupt(flag);

    // The reconstruction's folder is claimed before the first LED lights.
    let export = ExportOptions {
        replace: args.force,
        ..ExportOptions::default()
    };
    let reconstruct_claim = match &args.reconstruct {
        Some(out) => Some((out, claim_outputs(out, &export)?)),
        None => None,
    };
    // A simulated camera's frames at their size, before any work (a real camera's size is
    // known once it is opened).
    if args.simulate.is_some() {
        use microtexture::budget::{admit, bytes, Estimate, PROCESS_BYTES};
        let (w, h) = args.simulate_size;
        let frames = profile.images.len() + 1 + args.average_frames;
        admit(
            &Estimate::new(
                format!("scanning {frames} frames of {w}×{h} px"),
                bytes(w * h, 16.0 * frames as f64 + 96.0),
            )
            .plus(PROCESS_BYTES),
        )?;
    }
    let devices = match args.simulate {
        Some(surface) => Devices::Simulated {
            surface,
            width: args.simulate_size.0,
            height: args.simulate_size.1,
            ring_fault: RingFault::None,
            camera_fault: CameraFault::None,
        },
        None => Devices::Hardware {
            ring_port: (args.ring != "auto").then(|| args.ring.clone()),
            camera: args.camera.clone(),
            resolution: args.resolution.map(|(w, h)| (w as u32, h as u32)),
        },
    };
    let settings = ScanSettings {
        settle_frames: args.settle_frames,
        max_settle_frames: args.max_settle_frames,
        average_frames: args.average_frames,
        colour: [args.brightness; 3],
        replace: args.force,
    };
    let bar = progress_bar(args.quiet);
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((fraction * 100.0) as u64);
        bar.set_message(stage.to_string());
        !cancelled.load(Ordering::SeqCst)
    };
    let result = scan_devices(&devices, &profile, &settings, &args.out, &mut progress);
    bar.finish_and_clear();
    let done = result?;
    // The profile's characterization travels with the capture, so that its reconstructions
    // state the characterised noise and waveband (`report.json` `instrument_limits`).
    let characterization = args
        .profile
        .with_file_name(microtexture::characteristics::CHARACTERIZATION_FILE);
    if characterization.is_file() {
        let copy = args
            .out
            .join(microtexture::characteristics::CHARACTERIZATION_FILE);
        std::fs::copy(&characterization, &copy)
            .map_err(|e| format!("{}: cannot copy into the capture: {e}", copy.display()))?;
    }
    for warning in &done.warnings {
        eprintln!("warning: {}", printable(warning));
    }
    if !args.quiet {
        eprintln!(
            "scanned {} images of {}×{} px into {} in {:.0} ms",
            done.capture.frames().len(),
            done.capture.width(),
            done.capture.height(),
            args.out.display(),
            done.timings.total()
        );
    }
    if let Some((out, claim)) = reconstruct_claim {
        let (_, report) = reconstruct_into(
            claim,
            &done.capture,
            &ReconstructOptions::default(),
            &export,
            &Timings::default(),
            &mut |_: f64, _: &str| !cancelled.load(Ordering::SeqCst),
        )?;
        if !args.quiet {
            eprintln!(
                "height {:.4} … {:.4} mm; outputs in {}",
                report.height_min_mm,
                report.height_max_mm,
                out.display()
            );
        }
    }
    Ok(())
}
