//! Displacing a design file: read ([`crate::formats::mesh_read`]), displace, write, with the
//! output refused before any work when it cannot be written.

use std::path::Path;

use super::{displace, read_target, write_displaced, DisplaceOptions, DisplaceReport, MeshFile};
use crate::error::{Error, Result};
use crate::progress::{Part, Progress};
use crate::staging::FileClaim;
use crate::texture::Texture;

/// Reads the design `design`, displaces it by `texture` and writes the result to `out` (format
/// from its extension): [`claim_displaced`] before any work, then [`displace_into`].
pub fn displace_file(
    design: &Path,
    texture: &Texture,
    out: &Path,
    options: &DisplaceOptions,
    replace: bool,
    progress: &mut dyn Progress,
) -> Result<DisplaceReport> {
    let mut inputs = vec![design.to_owned()];
    for source in &texture.provenance().sources {
        inputs.extend(crate::formats::texture_folder::texture_files(source));
    }
    let claim = claim_displaced(out, replace, &inputs)?;
    displace_into(claim, design, texture, options, progress)
}

/// Claims `out` before any work ([`FileClaim`]: its folder's lock, its staging): refuses an `out`
/// that is not a mesh file name, that is a folder, that exists (unless `replace`), or that is
/// one of `inputs` (the design itself, the texture's files).
pub fn claim_displaced(
    out: &Path,
    replace: bool,
    inputs: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<FileClaim> {
    MeshFile::of_path(out)?;
    if out.is_dir() {
        return Err(Error::Output {
            path: out.to_owned(),
            message: "is a folder; the output is one mesh file".into(),
        });
    }
    FileClaim::new(out, replace, inputs)
}

/// Reads `design`, displaces it by `texture` and writes the result into the claimed file
/// ([`claim_displaced`]); a kill leaves only the claim's staging folder, which the next run into
/// that folder removes.
pub fn displace_into(
    claim: FileClaim,
    design: &Path,
    texture: &Texture,
    options: &DisplaceOptions,
    progress: &mut dyn Progress,
) -> Result<DisplaceReport> {
    let target = read_target(design, options.max_faces)?;
    let displaced = displace(
        &target,
        texture,
        options,
        &mut Part::new(progress, 0.0, 0.9),
    )?;
    drop(target);
    if !progress.report(0.9, "write") {
        return Err(Error::Cancelled);
    }
    let staged = claim.path();
    // The staged name keeps the output's extension, which chooses the format.
    write_displaced(&displaced.mesh()?, &staged)?;
    claim.commit()?;
    progress.report(1.0, "written");
    Ok(displaced.report)
}
