//! Calibration inputs read from folders: chrome-ball images (one per light, natural file-name
//! order, masks and dark frames skipped), decoded and scaled by [`crate::capture::frame`] and
//! [`crate::capture::linearize`] like any capture's. For a ring calibration each folder may
//! carry the ball's silhouette mask ([`folder_mask`]).

use std::path::{Path, PathBuf};

use crate::calibrate::ring::{calibrate_ring, RingCalibration};
use crate::calibrate::{calibrate_lights, LightCalibration};
use crate::capture::frame::Frame;
use crate::capture::linearize::linear_grey;
use crate::capture::{Manifest, MANIFEST_FILE};
use crate::color::Encoding;
use crate::error::{Error, Result};

/// Calibrates the lights from a folder of chrome-ball images, one image per light: the images
/// its `capture.json` names, in its order, when it has one (a scan's or `synth`'s folder);
/// otherwise every PNG, TIFF or JPEG file in `dir` except the mask (and files whose name
/// contains `mask` or `dark`), in natural order (`ball.2.png` before `ball.10.png`). Returns the
/// image names and the calibration; all images must have one size, and the mask the same size.
pub fn calibrate_lights_in_folder(
    dir: &Path,
    mask: Option<&Path>,
) -> Result<(Vec<String>, LightCalibration)> {
    let names = if dir.join(MANIFEST_FILE).exists() {
        Manifest::read(dir)?.0.images.clone()
    } else {
        image_files(dir, mask)?
    };
    calibrate_named_images(dir, &names, mask).map(|calibration| (names, calibration))
}

/// The PNG, TIFF and JPEG files of a folder, in natural order.
fn folder_images(dir: &Path) -> Result<Vec<String>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let extension = Path::new(&name)
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase());
        let is_image = matches!(
            extension.as_deref(),
            Some("png" | "tif" | "tiff" | "jpg" | "jpeg")
        );
        if is_image && entry.path().is_file() {
            names.push(name);
        }
    }
    names.sort_by_key(|n| natural_key(n));
    Ok(names)
}

/// Whether an image's name marks it as a silhouette mask, not a light.
fn is_mask_name(name: &str) -> bool {
    name.to_lowercase().contains("mask")
}

/// The image files of a folder that are not masks or dark frames, in natural order.
fn image_files(dir: &Path, mask: Option<&Path>) -> Result<Vec<String>> {
    let mask_name = mask.and_then(|m| m.file_name()).map(|n| n.to_os_string());
    Ok(folder_images(dir)?
        .into_iter()
        .filter(|name| {
            !is_mask_name(name)
                && !name.to_lowercase().contains("dark")
                && Some(std::ffi::OsStr::new(name)) != mask_name.as_deref()
        })
        .collect())
}

/// The silhouette mask a chrome-ball folder carries: its one image file whose name contains
/// `mask` (any case; 0/255, the images' size, white on the ball), or `None` when it has none.
/// A folder with several is refused, naming them. The ring calibration reads each folder's own
/// mask, since the ball lies elsewhere in each.
pub fn folder_mask(dir: &Path) -> Result<Option<PathBuf>> {
    let masks: Vec<String> = folder_images(dir)?
        .into_iter()
        .filter(|name| is_mask_name(name))
        .collect();
    match masks.as_slice() {
        [] => Ok(None),
        [mask] => Ok(Some(dir.join(mask))),
        several => Err(Error::Image {
            path: dir.to_owned(),
            message: format!(
                "holds {} silhouette masks ({}): keep one image whose name contains \"mask\"",
                several.len(),
                several.join(", ")
            ),
        }),
    }
}

/// [`calibrate_lights`] on the images `names` of `dir` (and the mask).
fn calibrate_named_images(
    dir: &Path,
    names: &[String],
    mask: Option<&Path>,
) -> Result<LightCalibration> {
    let mut images = Vec::with_capacity(names.len());
    let mut size = None;
    for name in names {
        let path = dir.join(name);
        let (w, h, grey) = read_grey(&path)?;
        match size {
            None => size = Some((w, h)),
            Some((sw, sh)) if (sw, sh) != (w, h) => {
                return Err(Error::Image {
                    path,
                    message: format!(
                        "is {w}×{h} pixels, but {} is {sw}×{sh}: all images must have one size",
                        names[0]
                    ),
                })
            }
            Some(_) => {}
        }
        images.push((name.clone(), grey));
    }
    let Some((width, height)) = size else {
        return Err(Error::Image {
            path: dir.to_owned(),
            message: "holds no PNG, TIFF or JPEG images of the chrome ball".into(),
        });
    };
    let mask_values = match mask {
        None => None,
        Some(path) => {
            let (w, h, grey) = read_grey(path)?;
            if (w, h) != (width, height) {
                return Err(Error::Image {
                    path: path.to_owned(),
                    message: format!("is {w}×{h} pixels, but the images are {width}×{height}"),
                });
            }
            Some(
                grey.iter()
                    .map(|&v| if v >= 0.5 { 255u8 } else { 0 })
                    .collect::<Vec<u8>>(),
            )
        }
    };
    // The calibration names images as given; name them in their folder, and say what finds a
    // ball its images cannot show.
    calibrate_lights(&images, width, height, mask_values.as_deref()).map_err(|e| match e {
        Error::Image { path, message } if path.is_relative() => Error::Image {
            path: dir.join(path),
            message: if mask.is_none() && message.contains("no ball found") {
                format!(
                    "{message}; a silhouette mask of the ball finds it instead (an image of \
                     the images' size, white on the ball: `--mask` for one folder, or in each \
                     folder of a ring calibration a file whose name contains \"mask\")"
                )
            } else {
                message
            },
        },
        other => other,
    })
}

/// Orders names with embedded numbers numerically: `a2` < `a10`.
fn natural_key(name: &str) -> Vec<(u64, String)> {
    let mut key = Vec::new();
    let mut rest = name;
    while !rest.is_empty() {
        let digits = rest
            .find(|c: char| !c.is_ascii_digit())
            .unwrap_or(rest.len());
        if digits > 0 {
            key.push((rest[..digits].parse().unwrap_or(u64::MAX), String::new()));
            rest = &rest[digits..];
        } else {
            let text = rest
                .find(|c: char| c.is_ascii_digit())
                .unwrap_or(rest.len());
            key.push((0, rest[..text].to_string()));
            rest = &rest[text..];
        }
    }
    key
}

/// What [`calibrate_ring_in_folders`] found.
#[derive(Debug, Clone)]
pub struct RingFolders {
    /// The LED images, one per LED, as named in every folder.
    pub images: Vec<String>,
    /// Each folder's silhouette mask ([`folder_mask`]), where it has one.
    pub masks: Vec<Option<PathBuf>>,
    /// The light calibration of each folder.
    pub balls: Vec<LightCalibration>,
    /// The LED positions.
    pub ring: RingCalibration,
}

/// [`calibrate_ring`] from chrome-ball capture folders, each read by
/// [`calibrate_lights_in_folder`] with its own silhouette mask ([`folder_mask`]) where it has
/// one — needed when the sample around the ball is lit as brightly as the ball, as by a second,
/// low ring; every folder must hold the same image names.
pub fn calibrate_ring_in_folders(
    dirs: &[&Path],
    pixel_size_mm: f64,
    ball_diameter_mm: f64,
) -> Result<RingFolders> {
    let mut balls = Vec::with_capacity(dirs.len());
    let mut masks = Vec::with_capacity(dirs.len());
    let mut names: Option<Vec<String>> = None;
    let mut size = None;
    for dir in dirs {
        let mask = folder_mask(dir)?;
        let (images, calibration) = calibrate_lights_in_folder(dir, mask.as_deref())?;
        masks.push(mask);
        match &names {
            None => names = Some(images.clone()),
            Some(first) if *first != images => {
                return Err(Error::Image {
                    path: dir.to_path_buf(),
                    message: format!(
                    "holds the images {}, but {} holds {}: every capture needs the same LED images",
                    images.join(", "),
                    dirs[0].display(),
                    first.join(", ")
                ),
                })
            }
            Some(_) => {}
        }
        let (w, h) = calibration.image_size_px;
        match size {
            None => size = Some((w, h)),
            Some((sw, sh)) if (sw, sh) != (w, h) => {
                return Err(Error::Image {
                    path: dir.join(&images[0]),
                    message: format!(
                        "is {w}×{h} pixels, but the images of {} are {sw}×{sh}",
                        dirs[0].display()
                    ),
                })
            }
            Some(_) => {}
        }
        balls.push((dir.display().to_string(), calibration));
    }
    let (width, height) = size.ok_or_else(|| {
        Error::parameter("chrome-ball captures", "none given: at least 2 are needed")
    })?;
    let ring = calibrate_ring(&balls, width, height, pixel_size_mm, ball_diameter_mm)?;
    Ok(RingFolders {
        images: names.unwrap_or_default(),
        masks,
        balls: balls.into_iter().map(|(_, c)| c).collect(),
        ring,
    })
}

/// Reads an image as grey: Rec. 709 luminance of its samples scaled to [0, 1], taken as
/// LINEAR (no sRGB decoding — chrome-ball calibration images are usually linear, like the UW
/// data). Returns (width, height, samples row-major, top row first).
pub fn read_grey(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    let frame = Frame::read(path)?;
    Ok((
        frame.width,
        frame.height,
        linear_grey(&frame, Encoding::Linear),
    ))
}
