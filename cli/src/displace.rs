//! `microtexture displace MESH --texture TEXTURE --mapping … --tile-mm W[xH] --out OUT`: a
//! texture's relief on a design (`microtexture::displace`), written as one mesh file.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use microtexture::displace::{
    displace_file, Axis, DisplaceOptions, Mapping, TileSize, DEFAULT_MAX_FACES,
};

use crate::ui::{option_error, parse_point_mm, progress_bar, CliResult};

#[derive(Args)]
pub struct DisplaceArgs {
    /// The design: a triangle mesh (.obj, .ply ascii or binary, .stl binary or ascii), in mm
    /// unless --units says otherwise.
    mesh: PathBuf,
    /// Reconstruction or remix folder whose height is the relief.
    #[arg(long)]
    texture: PathBuf,
    /// How the texture is laid on the design.
    #[arg(long, value_enum)]
    mapping: MappingArg,
    /// What one texture tile covers on the design, mm: W or WxH (H from the tile's aspect).
    #[arg(long)]
    tile_mm: TileSize,
    /// Output mesh; the format from its extension (.obj, .ply, .stl).
    #[arg(long)]
    out: PathBuf,
    /// Projection direction (planar), cylinder axis, or polar axis (spherical).
    #[arg(long, value_enum, default_value = "z")]
    axis: AxisArg,
    /// Origin of the projection, mm: x,y,z (default: the centre of the design's bounding box).
    #[arg(long, value_parser = parse_point_mm::<3>, allow_hyphen_values = true)]
    origin_mm: Option<[f64; 3]>,
    /// Radius of the cylinder or sphere the texture wraps, mm (default: the design's largest).
    #[arg(long)]
    radius_mm: Option<f64>,
    /// Multiplies the heights.
    #[arg(long, default_value_t = 1.0)]
    relief_exaggeration: f64,
    /// Most triangles of the result; refinement stops before exceeding it.
    #[arg(long, default_value_t = DEFAULT_MAX_FACES)]
    max_faces: usize,
    /// The design's length unit (the output keeps it).
    #[arg(long, value_enum, default_value = "mm")]
    units: Units,
    /// Crop the texture to whole structural periods before making it seamless.
    #[arg(long)]
    whole_periods: bool,
    /// Replace an existing output file.
    #[arg(long)]
    force: bool,
    /// No progress or summary on stderr.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum MappingArg {
    Planar,
    Box,
    Cylindrical,
    Spherical,
    Uv,
}

#[derive(Clone, Copy, ValueEnum)]
enum AxisArg {
    X,
    Y,
    Z,
}

#[derive(Clone, Copy, ValueEnum)]
enum Units {
    Mm,
    Cm,
    M,
    In,
}

pub fn run(args: DisplaceArgs) -> CliResult {
    let mapping = match args.mapping {
        MappingArg::Planar => Mapping::Planar,
        MappingArg::Box => Mapping::Box,
        MappingArg::Cylindrical => Mapping::Cylindrical,
        MappingArg::Spherical => Mapping::Spherical,
        MappingArg::Uv => Mapping::Uv,
    };
    let options = DisplaceOptions {
        axis: match args.axis {
            AxisArg::X => Axis::X,
            AxisArg::Y => Axis::Y,
            AxisArg::Z => Axis::Z,
        },
        origin_mm: args.origin_mm,
        radius_mm: args.radius_mm,
        whole_periods: args.whole_periods,
        relief_exaggeration: args.relief_exaggeration,
        max_faces: args.max_faces,
        unit_mm: match args.units {
            Units::Mm => 1.0,
            Units::Cm => 10.0,
            Units::M => 1000.0,
            Units::In => 25.4,
        },
        ..DisplaceOptions::new(mapping, args.tile_mm)
    };
    let texture =
        crate::ui::open_complete_texture(&args.texture).map_err(|e| format!("--texture {e}"))?;
    let bar = progress_bar(args.quiet);
    let mut progress = |fraction: f64, stage: &str| {
        bar.set_position((fraction * 100.0) as u64);
        bar.set_message(stage.to_string());
        true
    };
    let report = displace_file(
        &args.mesh,
        &texture,
        &args.out,
        &options,
        args.force,
        &mut progress,
    )
    .map_err(|e| option_error(e, OPTIONS, &[]))?;
    bar.finish_and_clear();
    if !args.quiet {
        let budget = if report.stopped_at_face_budget {
            format!(
                " (stopped at the face budget; a texture pixel is {:.4} mm)",
                report.texture_pixel_mm
            )
        } else {
            String::new()
        };
        eprintln!(
            "{} → {} triangles, longest edge {:.4} mm{budget}; tile {:.3} × {:.3} mm; offsets {:.4} … {:.4} mm; written to {}",
            report.input_triangles,
            report.triangles,
            report.longest_edge_mm,
            report.tile_mm[0],
            report.tile_mm[1],
            report.offset_range_mm[0],
            report.offset_range_mm[1],
            args.out.display()
        );
    }
    Ok(())
}

/// The library's parameter names that are this command's options.
const OPTIONS: &[&str] = &[
    "tile_mm",
    "radius_mm",
    "origin_mm",
    "max_faces",
    "mapping",
    "relief_exaggeration",
];
