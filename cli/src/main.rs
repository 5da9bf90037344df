//! The `microtexture` command-line tool: a thin layer over the `microtexture` library that
//! parses arguments, shows progress, and reports errors. One module per command; [`ui`] holds
//! what they share.

mod analyze;
mod bench;
mod bench_displace;
mod bench_library;
mod bench_markdown;
#[cfg(unix)]
mod bench_memory;
mod bench_ratios;
mod bench_remix;
mod calibrate;
mod characterize;
mod devices;
mod displace;
mod eval;
mod gltf;
mod library;
mod print;
mod reconstruct;
mod remix;
mod scan;
mod synth;
mod ui;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "microtexture",
    version,
    about = "3D micro-texture scanning by photometric stereo"
)]
struct Cli {
    /// Most MiB of memory the run may use: work whose estimated peak (from the inputs' headers
    /// and the options) is larger is refused before it starts, naming what it would need
    /// (default: 75 % of the physical memory; an address-space limit, `ulimit -v`, lowers it).
    #[arg(long, global = true, value_name = "MIB", value_parser = clap::value_parser!(u64).range(1..=(1u64 << 40)))]
    max_memory_mib: Option<u64>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reconstruct normals, albedo, height and meshes from a capture folder.
    Reconstruct(reconstruct::ReconstructArgs),
    /// ISO 25178 roughness parameters, spectra and statistics of a scan into analysis.json.
    Analyze(analyze::AnalyzeArgs),
    /// New textures from scans: seamless tiles, synthesis to any size, blends, target roughness.
    #[command(subcommand)]
    Remix(remix::RemixCommand),
    /// Put a texture's relief on a design: a mesh (OBJ, PLY, STL) displaced along its normals.
    Displace(displace::DisplaceArgs),
    /// A material library: scans with their metrology, searched by similarity.
    #[command(subcommand)]
    Library(library::LibraryCommand),
    /// Render a capture folder of a known synthetic surface (with ground truth).
    Synth(synth::SynthArgs),
    /// A watertight solid for 3D printing (3MF or STL) from a reconstruction or remix folder.
    Print(print::PrintArgs),
    /// A glTF 2.0 binary (.glb) of a texture: its mesh and measured material, for renderers.
    Gltf(gltf::GltfArgs),
    /// Time each stage on synthetic inputs against a numpy/scipy baseline.
    Bench(bench::BenchArgs),
    /// Mean angular error and solve time of every solver on DiLiGenT (and bunny) objects.
    EvalDiligent(eval::EvalArgs),
    /// The instrument's limits (ISO 25178-600): noise, flatness, amplification, lateral period
    /// limit and trusted waveband of a device profile, on rendered artefacts.
    Characterize(characterize::CharacterizeArgs),
    /// Calibrate the device.
    #[command(subcommand)]
    Calibrate(calibrate::CalibrateCommand),
    /// List serial ports and cameras; with --probe, ask each port whether it is the LED ring.
    Devices(devices::DevicesArgs),
    /// Scan a sample with the LED ring and the camera into a capture folder.
    Scan(scan::ScanArgs),
}

/// Large buffers on transparent huge pages (`microtexture::memory`: fewer page faults).
#[global_allocator]
static ALLOCATOR: microtexture::memory::HugePageAllocator = microtexture::memory::HugePageAllocator;

fn main() -> ExitCode {
    microtexture::budget::fit_allocator_to_address_space_limit();
    let cli = Cli::parse();
    microtexture::budget::set_process_limit(cli.max_memory_mib.map(|mib| mib << 20));
    // Every command: an interrupt or a termination removes what the run staged, then exits.
    if let Err(error) = ui::remove_staging_on_interrupt() {
        ui::print_error(&*error);
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::Reconstruct(args) => reconstruct::run(args),
        Command::Analyze(args) => analyze::run(args),
        Command::Remix(command) => remix::run(command),
        Command::Displace(args) => displace::run(args),
        Command::Library(command) => library::run(command),
        Command::Synth(args) => synth::run(args),
        Command::Print(args) => print::run(args),
        Command::Gltf(args) => gltf::run(args),
        Command::Bench(args) => bench::run(args),
        Command::EvalDiligent(args) => eval::run(args),
        Command::Characterize(args) => characterize::run(args),
        Command::Calibrate(command) => calibrate::run(command),
        Command::Devices(args) => devices::run(args),
        Command::Scan(args) => scan::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            ui::print_error(&*error);
            ExitCode::FAILURE
        }
    }
}
