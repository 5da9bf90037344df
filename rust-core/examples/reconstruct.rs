//! Reconstruct a capture folder and print its height range and roughness.
//! Run from the repository: cargo run --release -p microtexture --example reconstruct
use std::path::PathBuf;

use microtexture::analysis::{analyze, AnalysisOptions};
use microtexture::{reconstruct, Capture, NoProgress, ReconstructOptions};

fn main() -> microtexture::Result<()> {
    let folder = std::env::args_os()
        .nth(1)
        .map_or("samples/twill".into(), PathBuf::from);
    // capture.json and one image per LED, checked against the capture contract.
    let capture = Capture::open(&folder)?;
    let scan = reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress)?;
    let texture = &scan.texture; // height (mm), normals, albedo, pixel size
    let (width, height) = texture.size();
    let heights = texture.height_field().heights_mm.as_slice();
    let (low, high) = heights
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &z| (lo.min(z), hi.max(z)));
    println!(
        "{width}×{height} px at {} mm/px, height {low:.4} to {high:.4} mm",
        texture.pixel_size_mm()
    );
    // ISO 25178 areal parameters after the default plane form removal.
    let analysis = analyze(texture, &AnalysisOptions::default())?;
    let p = &analysis.parameters;
    println!(
        "Sa {:.2} µm, Sq {:.2} µm, Sdq {:.3}",
        p.height.sa_um, p.height.sq_um, p.hybrid.sdq
    );
    Ok(())
}
