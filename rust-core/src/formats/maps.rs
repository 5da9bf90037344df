//! Map files — the crate's one PNG and TIFF encoder: float TIFFs (exact values: height in mm,
//! unit normals, linear albedo), the 8/16-bit PNG encodings designers and renderers read, and
//! the PNGs of captured or rendered images.

use std::io::{BufReader, Cursor};
use std::path::Path;
use std::str::FromStr;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use tiff::decoder::{Decoder, DecodingResult};
use tiff::encoder::{colortype, TiffEncoder};

use crate::capture::{Frame, Samples};
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::rounding::round_to_u16;
use crate::staging;

/// Writes a 1-channel f32 TIFF (e.g. height in mm), atomically.
pub fn write_tiff_f32(path: &Path, map: &Grid<f32>) -> Result<()> {
    let mut bytes = tiff_buffer(map.as_slice().len());
    TiffEncoder::new(&mut bytes)
        .and_then(|mut e| {
            e.write_image::<colortype::Gray32Float>(
                map.width() as u32,
                map.height() as u32,
                map.as_slice(),
            )
        })
        .map_err(|e| tiff_error(path, e))?;
    staging::write_bytes(path, bytes.get_ref())
}

/// Writes a 3-channel f32 TIFF (e.g. unit normals, linear albedo), atomically.
pub fn write_tiff_rgb_f32(path: &Path, map: &Grid<[f32; 3]>) -> Result<()> {
    let samples = map.as_slice().as_flattened();
    let mut bytes = tiff_buffer(samples.len());
    TiffEncoder::new(&mut bytes)
        .and_then(|mut e| {
            e.write_image::<colortype::RGB32Float>(map.width() as u32, map.height() as u32, samples)
        })
        .map_err(|e| tiff_error(path, e))?;
    staging::write_bytes(path, bytes.get_ref())
}

/// An in-memory TIFF with room for `samples` f32 values and the tags, so encoding never
/// reallocates (and copies) a 5 MP map's 60 MB on the way.
fn tiff_buffer(samples: usize) -> Cursor<Vec<u8>> {
    Cursor::new(Vec::with_capacity(samples * 4 + 4096))
}

/// `(width, height)` of the TIFF at `path`, from its header alone.
pub fn tiff_dimensions(path: &Path) -> Result<(usize, usize)> {
    let file = crate::input::open(path).map_err(|e| Error::io(path, e))?;
    let mut decoder = Decoder::new(BufReader::new(file)).map_err(|e| tiff_error(path, e))?;
    let (width, height) = decoder.dimensions().map_err(|e| tiff_error(path, e))?;
    Ok((width as usize, height as usize))
}

/// Reads a float TIFF: `(width, height, channels, samples)`.
pub fn read_tiff_f32(path: &Path) -> Result<(usize, usize, usize, Vec<f32>)> {
    let file = crate::input::open(path).map_err(|e| Error::io(path, e))?;
    let mut decoder = Decoder::new(BufReader::new(file)).map_err(|e| tiff_error(path, e))?;
    let (width, height) = decoder.dimensions().map_err(|e| tiff_error(path, e))?;
    // A header may state any size: its samples are admitted by the memory budget first.
    let channels = decoder
        .colortype()
        .map_or(1, |c| c.num_samples() as usize)
        .max(1);
    crate::budget::admit(&crate::budget::Estimate::new(
        format!("decoding {} ({width}×{height} px)", path.display()),
        crate::budget::bytes(
            (width as usize).saturating_mul(height as usize),
            4.0 * channels as f64,
        ),
    ))?;
    let samples = match decoder.read_image().map_err(|e| tiff_error(path, e))? {
        DecodingResult::F32(v) => v,
        _ => {
            return Err(Error::Image {
                path: path.to_owned(),
                message: "expected 32-bit float samples".into(),
            })
        }
    };
    let pixels = width as usize * height as usize;
    let channels = samples.len().checked_div(pixels).unwrap_or(0);
    Ok((width as usize, height as usize, channels, samples))
}

/// Reads a 1-channel float TIFF into a grid.
pub fn read_tiff_grid(path: &Path) -> Result<Grid<f32>> {
    let (width, height, channels, samples) = read_tiff_f32(path)?;
    if channels != 1 {
        return Err(Error::Image {
            path: path.to_owned(),
            message: format!("expected 1 channel, found {channels}"),
        });
    }
    Ok(Grid::from_vec(width, height, samples).expect("size checked"))
}

/// Reads a 3-channel float TIFF into a grid.
pub fn read_tiff_rgb_grid(path: &Path) -> Result<Grid<[f32; 3]>> {
    let (width, height, channels, samples) = read_tiff_f32(path)?;
    if channels != 3 {
        return Err(Error::Image {
            path: path.to_owned(),
            message: format!("expected 3 channels, found {channels}"),
        });
    }
    let cells = samples
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Ok(Grid::from_vec(width, height, cells).expect("size checked"))
}

fn tiff_error(path: &Path, error: tiff::TiffError) -> Error {
    Error::Image {
        path: path.to_owned(),
        message: format!("TIFF: {error}"),
    }
}

/// Which way the green channel of a normal map points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NormalConvention {
    /// Green = +y, image up: Blender, Rhino, Unity, glTF.
    #[default]
    OpenGl,
    /// Green = −y, image down: Unreal, 3ds Max, DirectX engines.
    DirectX,
}

impl NormalConvention {
    /// The name in options and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            NormalConvention::OpenGl => "opengl",
            NormalConvention::DirectX => "directx",
        }
    }
}

impl FromStr for NormalConvention {
    type Err = Error;

    /// `"opengl"` or `"directx"`, any case.
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "opengl" => Ok(NormalConvention::OpenGl),
            "directx" => Ok(NormalConvention::DirectX),
            _ => Err(Error::parameter(
                "normal convention",
                format!("`{s}`; expected `opengl` or `directx`"),
            )),
        }
    }
}

/// Writes unit normals as a 16-bit RGB PNG, stored uncompressed (`MEASURED_PACKING`),
/// atomically: channel = round((n + 1)/2 · 65535), with n.y negated for
/// [`NormalConvention::DirectX`]. Non-finite normals are written flat.
pub fn write_normal_png(
    path: &Path,
    normals: &Grid<[f32; 3]>,
    convention: NormalConvention,
) -> Result<()> {
    let flip = match convention {
        NormalConvention::OpenGl => 1.0,
        NormalConvention::DirectX => -1.0,
    };
    let mut bytes = vec![0u8; normals.as_slice().len() * 6];
    for (out, &n) in bytes.chunks_exact_mut(6).zip(normals.as_slice()) {
        let [x, y, z] = finite_normal(n);
        out[0..2].copy_from_slice(&unit_to_u16(x).to_ne_bytes());
        out[2..4].copy_from_slice(&unit_to_u16(flip * y).to_ne_bytes());
        out[4..6].copy_from_slice(&unit_to_u16(z).to_ne_bytes());
    }
    write_png_packed(
        path,
        &bytes,
        (normals.width(), normals.height()),
        ExtendedColorType::Rgb16,
        MEASURED_PACKING,
    )
}

/// Writes linear albedo as an 8-bit sRGB PNG (clamped to [0, 1]), atomically.
pub fn write_albedo_png(path: &Path, albedo: &Grid<[f32; 3]>) -> Result<()> {
    let (w, h) = (albedo.width(), albedo.height());
    write_png(path, &albedo_srgb8(albedo), w, h, ExtendedColorType::Rgb8)
}

/// Writes a map of 8-bit codes (e.g. [`crate::solve::PixelModel`]) as an 8-bit grey PNG,
/// atomically: each pixel's value is its code.
pub fn write_code_png(path: &Path, codes: &Grid<u8>) -> Result<()> {
    let (w, h) = (codes.width(), codes.height());
    write_png(path, codes.as_slice(), w, h, ExtendedColorType::L8)
}

/// `F₀` that [`write_specular_png`] writes as white: the "specular" convention of Blender's
/// Principled BSDF, Rhino's PBR material and the Disney BRDF, where 0.5 is the `F₀ = 0.04` of
/// common dielectrics (`F₀ = 0.08 · specular`).
pub const SPECULAR_PNG_FULL_F0: f32 = 0.08;

/// Writes a roughness map (glTF perceptual roughness `r`, 0..=1) as an 8-bit grey PNG, linear
/// (no transfer curve: glTF, Rhino and Blender read roughness maps as non-colour data),
/// atomically: level = round(255 r), clamped.
pub fn write_roughness_png(path: &Path, roughness: &Grid<f32>) -> Result<()> {
    let (w, h) = (roughness.width(), roughness.height());
    write_png(
        path,
        &unit_levels(roughness, 1.0),
        w,
        h,
        ExtendedColorType::L8,
    )
}

/// Writes a specular map (`F₀`, the reflectance at normal incidence) as an 8-bit grey PNG in
/// the renderers' "specular" convention, linear, atomically: level = round(255 F₀ /
/// [`SPECULAR_PNG_FULL_F0`]), clamped (an `F₀` above 0.08, a metal's, saturates).
pub fn write_specular_png(path: &Path, f0: &Grid<f32>) -> Result<()> {
    let (w, h) = (f0.width(), f0.height());
    let levels = unit_levels(f0, 1.0 / SPECULAR_PNG_FULL_F0);
    write_png(path, &levels, w, h, ExtendedColorType::L8)
}

/// Writes glTF's occlusion–roughness–metallic pack as an 8-bit RGB PNG, linear, atomically:
/// red the ambient occlusion (1: none measured), green the roughness (round(255 r)), blue the
/// metalness (0: a dielectric) — the channels glTF 2.0's `occlusionTexture` (R) and
/// `metallicRoughnessTexture` (G, B) read.
pub fn write_orm_png(path: &Path, roughness: &Grid<f32>) -> Result<()> {
    let (w, h) = (roughness.width(), roughness.height());
    write_png(path, &orm_levels(roughness), w, h, ExtendedColorType::Rgb8)
}

/// The samples of [`write_orm_png`]: per cell `[255, round(255 r), 0]`.
pub(crate) fn orm_levels(roughness: &Grid<f32>) -> Vec<u8> {
    unit_levels(roughness, 1.0)
        .into_iter()
        .flat_map(|g| [255, g, 0])
        .collect()
}

/// Unit normals as 8-bit RGB samples, OpenGL convention (+Y up): `round((n + 1)/2 · 255)`;
/// non-finite normals flat.
pub(crate) fn normal_levels8(normals: &Grid<[f32; 3]>) -> Vec<u8> {
    normals
        .as_slice()
        .iter()
        .flat_map(|&n| finite_normal(n).map(|c| round_to_u16((c as f64 + 1.0) * 127.5) as u8))
        .collect()
}

/// A map's PNG in memory, deflated as every 8-bit map (`what` names it in the error).
pub(crate) fn encode_map_png(
    what: &'static str,
    data: &[u8],
    (width, height): (usize, usize),
    color: ExtendedColorType,
) -> Result<Vec<u8>> {
    encode_png(data, width, height, color, MAP_PACKING).map_err(|message| Error::Parameter {
        name: what,
        message,
    })
}

/// `round(255 · clamp(scale · v, 0, 1))` per cell; non-finite cells 0.
pub(crate) fn unit_levels(map: &Grid<f32>, scale: f32) -> Vec<u8> {
    map.as_slice()
        .iter()
        .map(|&v| {
            let v = if v.is_finite() {
                (scale * v).clamp(0.0, 1.0)
            } else {
                0.0
            };
            round_to_u16(v as f64 * 255.0) as u8
        })
        .collect()
}

/// The PNG [`write_albedo_png`] writes, in memory (a library record's thumbnail).
pub fn encode_albedo_png(albedo: &Grid<[f32; 3]>) -> Result<Vec<u8>> {
    let (w, h) = (albedo.width(), albedo.height());
    encode_png(
        &albedo_srgb8(albedo),
        w,
        h,
        ExtendedColorType::Rgb8,
        MAP_PACKING,
    )
    .map_err(|message| Error::Parameter {
        name: "albedo",
        message,
    })
}

pub(crate) fn albedo_srgb8(albedo: &Grid<[f32; 3]>) -> Vec<u8> {
    albedo
        .as_slice()
        .iter()
        .flat_map(|rgb| rgb.map(|c| Encoding::Srgb.encode_u8(c)))
        .collect()
}

/// Writes a height map as a 16-bit grey PNG, stored uncompressed (`MEASURED_PACKING`),
/// atomically: the lowest finite height → 0, the highest → 65535 (a flat field, and non-finite
/// cells, → 0). Returns `(min_mm, max_mm)` so the grey levels can be read back as heights.
pub fn write_height_png(path: &Path, height: &Grid<f32>) -> Result<(f32, f32)> {
    let range = finite_range(height.as_slice()).unwrap_or((0.0, 0.0));
    write_height_png_spanning(path, height, range)?;
    Ok(range)
}

/// [`write_height_png`] for a caller that has the finite range `(min, max)` of `height` already.
pub(crate) fn write_height_png_spanning(
    path: &Path,
    height: &Grid<f32>,
    (min, max): (f32, f32),
) -> Result<()> {
    let span = (max - min) as f64;
    let mut bytes = vec![0u8; height.as_slice().len() * 2];
    for (out, &z) in bytes.chunks_exact_mut(2).zip(height.as_slice()) {
        let level = if span > 0.0 && z.is_finite() {
            round_to_u16((z - min) as f64 / span * 65535.0)
        } else {
            0
        };
        out.copy_from_slice(&level.to_ne_bytes());
    }
    write_png_packed(
        path,
        &bytes,
        (height.width(), height.height()),
        ExtendedColorType::L16,
        MEASURED_PACKING,
    )
}

/// Blue of [`write_difference_png`]'s most negative value (B lower than A), sRGB.
pub const DIFFERENCE_LOWER: [u8; 3] = [59, 76, 192];
/// Red of [`write_difference_png`]'s most positive value (B higher than A), sRGB.
pub const DIFFERENCE_HIGHER: [u8; 3] = [180, 4, 38];

/// Writes a signed map (a height difference, mm) as an 8-bit RGB PNG, atomically: a diverging
/// scale symmetric about zero — white at 0, [`DIFFERENCE_LOWER`] at −m, [`DIFFERENCE_HIGHER`]
/// at +m, linear in sRGB between — with `m` the largest finite |value| (non-finite cells
/// white). Returns `m`, so a colour can be read back as a value.
pub fn write_difference_png(path: &Path, map: &Grid<f32>) -> Result<f32> {
    let largest = map
        .as_slice()
        .iter()
        .filter(|v| v.is_finite())
        .fold(0f32, |m, v| m.max(v.abs()));
    let bytes: Vec<u8> = map
        .as_slice()
        .iter()
        .flat_map(|&v| {
            let t = if largest > 0.0 && v.is_finite() {
                v / largest
            } else {
                0.0
            };
            let end = if t < 0.0 {
                DIFFERENCE_LOWER
            } else {
                DIFFERENCE_HIGHER
            };
            end.map(|c| (255.0 + t.abs() * (c as f32 - 255.0)).round() as u8)
        })
        .collect();
    write_png(
        path,
        &bytes,
        map.width(),
        map.height(),
        ExtendedColorType::Rgb8,
    )?;
    Ok(largest)
}

pub(crate) fn finite_range(values: &[f32]) -> Option<(f32, f32)> {
    values
        .iter()
        .filter(|v| v.is_finite())
        .fold(None, |range, &v| match range {
            None => Some((v, v)),
            Some((lo, hi)) => Some((f32::min(lo, v), f32::max(hi, v))),
        })
}

pub(crate) fn finite_normal(n: [f32; 3]) -> [f32; 3] {
    if n.iter().all(|c| c.is_finite()) {
        n
    } else {
        [0.0, 0.0, 1.0]
    }
}

#[inline]
fn unit_to_u16(c: f32) -> u16 {
    round_to_u16((c as f64 + 1.0) * 0.5 * 65535.0)
}

/// Sample depth of a written image PNG.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BitDepth {
    /// 8 bits per sample.
    Eight,
    /// 16 bits per sample.
    Sixteen,
}

/// Writes linear RGB intensities (a rendered or averaged capture frame) as an RGB PNG,
/// atomically: `encoding`'s transfer curve, clamped to [0, 1], rounded to `depth` bits.
pub fn write_image_png(
    path: &Path,
    image: &Grid<[f32; 3]>,
    encoding: Encoding,
    depth: BitDepth,
) -> Result<()> {
    let samples = image.as_slice().iter().flatten();
    let (bytes, color): (Vec<u8>, _) = match depth {
        BitDepth::Eight => (
            samples.map(|&v| encoding.encode_u8(v)).collect(),
            ExtendedColorType::Rgb8,
        ),
        BitDepth::Sixteen => (
            samples
                .flat_map(|&v| encoding.encode_u16(v).to_ne_bytes())
                .collect(),
            ExtendedColorType::Rgb16,
        ),
    };
    write_png_packed(
        path,
        &bytes,
        (image.width(), image.height()),
        color,
        FRAME_PACKING,
    )
}

/// Writes a captured 8- or 16-bit grey or RGB frame as a PNG of the same depth, atomically.
pub fn write_frame_png(path: &Path, frame: &Frame) -> Result<()> {
    let (bytes, color) = match (&frame.samples, frame.channels) {
        (Samples::U8(v), 1) => (v.clone(), ExtendedColorType::L8),
        (Samples::U8(v), 3) => (v.clone(), ExtendedColorType::Rgb8),
        (Samples::U16(v), 1) => (u16_bytes(v), ExtendedColorType::L16),
        (Samples::U16(v), 3) => (u16_bytes(v), ExtendedColorType::Rgb16),
        _ => {
            return Err(Error::Image {
                path: path.to_owned(),
                message: "PNG holds 8- or 16-bit grey or RGB samples only".into(),
            })
        }
    };
    write_png_packed(
        path,
        &bytes,
        (frame.width, frame.height),
        color,
        FRAME_PACKING,
    )
}

fn u16_bytes(values: &[u16]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_ne_bytes()).collect()
}

/// How a PNG's samples are packed into its image data.
#[derive(Debug, Clone, Copy)]
enum Packing {
    /// Fast deflate of rows run through a filter.
    Deflated(FilterType),
    /// Stored deflate blocks of unfiltered rows: no compression, and nothing to spend on it.
    Stored,
}

/// 8-bit maps, previews and plots: fast deflate after Paeth, the smallest files of the fixed
/// filters (the twill's albedo 3.5× smaller than its samples).
const MAP_PACKING: Packing = Packing::Deflated(FilterType::Paeth);

/// 16-bit measured maps (normals, heights) are stored: their low bytes are sensor noise, so
/// fast deflate saves little — 19 % of the twill's normal map and 6 % of its height map — at
/// 6× and 5× the time of storing them (12.4 against 1.9 ms and 2.7 against 0.5 ms at
/// 640 × 480), more than the solve itself takes.
const MEASURED_PACKING: Packing = Packing::Stored;

/// Capture frames: Up. Frames are decoded on every reconstruct, and Up is undone in one
/// vectorised pass: on the twill's 8-bit frames decoding takes 1.9 ms instead of Paeth's 3.5 ms
/// at 640 × 480 (33 instead of 57 ms at 5 MP), for files 2–3 % larger.
const FRAME_PACKING: Packing = Packing::Deflated(FilterType::Up);

/// Encodes to memory (fast deflate, Paeth filter) and writes atomically.
pub(crate) fn write_png(
    path: &Path,
    data: &[u8],
    width: usize,
    height: usize,
    color: ExtendedColorType,
) -> Result<()> {
    write_png_packed(path, data, (width, height), color, MAP_PACKING)
}

fn write_png_packed(
    path: &Path,
    data: &[u8],
    (width, height): (usize, usize),
    color: ExtendedColorType,
    packing: Packing,
) -> Result<()> {
    let png = encode_png(data, width, height, color, packing).map_err(|message| Error::Image {
        path: path.to_owned(),
        message,
    })?;
    staging::write_bytes(path, &png)
}

/// A PNG of `data` in memory; the error says what is wrong.
fn encode_png(
    data: &[u8],
    width: usize,
    height: usize,
    color: ExtendedColorType,
    packing: Packing,
) -> std::result::Result<Vec<u8>, String> {
    let (w, h) = (
        u32::try_from(width).map_err(|_| "too wide for PNG".to_string())?,
        u32::try_from(height).map_err(|_| "too tall for PNG".to_string())?,
    );
    // Room for the samples stored as they are (what fast deflate of noisy 16-bit data nearly
    // gives), so a large map's PNG is not copied by reallocation as it grows.
    let mut bytes = Vec::with_capacity(data.len() + data.len() / 64 + 4096);
    let (compression, filter) = match packing {
        Packing::Deflated(filter) => (CompressionType::Fast, filter),
        Packing::Stored => (CompressionType::Uncompressed, FilterType::NoFilter),
    };
    PngEncoder::new_with_quality(&mut bytes, compression, filter)
        .write_image(data, w, h, color)
        .map_err(|e| format!("PNG: {e}"))?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere_normals(w: usize, h: usize) -> Grid<[f32; 3]> {
        Grid::from_fn(w, h, |c, r| {
            let x = (c as f32 + 0.5) / w as f32 * 2.0 - 1.0;
            let y = 1.0 - (r as f32 + 0.5) / h as f32 * 2.0;
            let z = (1.0 - (x * x + y * y).min(0.99)).sqrt();
            let l = (x * x + y * y + z * z).sqrt();
            [x / l, y / l, z / l]
        })
    }

    #[test]
    fn normal_png_round_trip_and_directx_flips_green() {
        let dir = tempfile::tempdir().unwrap();
        let normals = sphere_normals(17, 11);
        for convention in [NormalConvention::OpenGl, NormalConvention::DirectX] {
            let path = dir.path().join(format!("{}.png", convention.as_str()));
            write_normal_png(&path, &normals, convention).unwrap();
            let decoded = image::open(&path).unwrap();
            assert_eq!(decoded.color(), image::ColorType::Rgb16);
            let decoded = decoded.into_rgb16();
            let flip = if convention == NormalConvention::DirectX {
                -1.0
            } else {
                1.0
            };
            for (p, n) in decoded.pixels().zip(normals.as_slice()) {
                let back = p.0.map(|v| v as f32 / 65535.0 * 2.0 - 1.0);
                for (k, expected) in [n[0], flip * n[1], n[2]].into_iter().enumerate() {
                    assert!(
                        (back[k] - expected).abs() <= 2.0 / 65535.0,
                        "{back:?} vs {n:?}"
                    );
                }
            }
        }
        // The top row tilts toward +y: green high in OpenGL, low in DirectX.
        let green = |name: &str| {
            image::open(dir.path().join(name))
                .unwrap()
                .into_rgb16()
                .get_pixel(8, 0)[1]
        };
        assert!(green("opengl.png") > 50000 && green("directx.png") < 15000);
        assert_eq!(
            "DirectX".parse::<NormalConvention>().unwrap(),
            NormalConvention::DirectX
        );
        assert_eq!(
            "opengl".parse::<NormalConvention>().unwrap(),
            NormalConvention::OpenGl
        );
        assert!("vulkan".parse::<NormalConvention>().is_err());
    }

    #[test]
    fn sixteen_bit_maps_are_stored_and_decode_to_the_written_levels() {
        let dir = tempfile::tempdir().unwrap();
        let (w, h) = (23, 13);
        let normals = sphere_normals(w, h);
        let heights = Grid::from_fn(w, h, |c, r| (c as f32 * 0.37).sin() + r as f32 * 0.01);
        let (normal_path, height_path) = (dir.path().join("n.png"), dir.path().join("h.png"));
        write_normal_png(&normal_path, &normals, NormalConvention::OpenGl).unwrap();
        let (low, high) = write_height_png(&height_path, &heights).unwrap();
        // Stored: the samples and one filter byte a row, plus headers and block framing.
        for (path, row_bytes) in [(&normal_path, 6 * w), (&height_path, 2 * w)] {
            let stored = h * (row_bytes + 1);
            let size = std::fs::metadata(path).unwrap().len() as usize;
            assert!(
                (stored..stored + 128).contains(&size),
                "{size} B for {stored} B of rows"
            );
        }
        let decoded = image::open(&normal_path).unwrap().into_rgb16();
        for (p, n) in decoded.pixels().zip(normals.as_slice()) {
            for k in 0..3 {
                let expected = ((n[k] as f64 + 1.0) * 0.5 * 65535.0).round() as u16;
                assert_eq!(p[k], expected);
            }
        }
        let decoded = image::open(&height_path).unwrap().into_luma16();
        for (p, &z) in decoded.pixels().zip(heights.as_slice()) {
            let expected = ((z - low) as f64 / (high - low) as f64 * 65535.0).round() as u16;
            assert_eq!(p[0], expected);
        }
    }

    #[test]
    fn height_png_maps_min_and_max() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("height.png");
        let heights =
            Grid::from_vec(3, 2, vec![-0.02f32, 0.0, 0.01, 0.03, f32::NAN, 0.005]).unwrap();
        let (min, max) = write_height_png(&path, &heights).unwrap();
        assert_eq!((min, max), (-0.02, 0.03));
        let decoded = image::open(&path).unwrap();
        assert_eq!(decoded.color(), image::ColorType::L16);
        let levels: Vec<u16> = decoded.into_luma16().into_raw();
        assert_eq!(levels[0], 0);
        assert_eq!(levels[3], 65535);
        assert_eq!(levels[1], (0.02f64 / 0.05 * 65535.0).round() as u16);
        assert_eq!(levels[4], 0, "non-finite → 0");
        let flat = Grid::filled(4, 4, 0.25f32);
        assert_eq!(write_height_png(&path, &flat).unwrap(), (0.25, 0.25));
        assert!(image::open(&path)
            .unwrap()
            .into_luma16()
            .pixels()
            .all(|p| p[0] == 0));
    }

    #[test]
    fn reflectance_pngs_are_linear_levels_of_their_conventions() {
        let dir = tempfile::tempdir().unwrap();
        let roughness = Grid::from_vec(4, 1, vec![0.0f32, 0.5, 1.0, 1.7]).unwrap();
        let f0 = Grid::from_vec(4, 1, vec![0.0f32, 0.04, 0.02, 0.2]).unwrap();
        let paths = ["roughness.png", "specular.png", "orm.png"].map(|n| dir.path().join(n));
        write_roughness_png(&paths[0], &roughness).unwrap();
        write_specular_png(&paths[1], &f0).unwrap();
        write_orm_png(&paths[2], &roughness).unwrap();
        let grey = |path: &Path| {
            let decoded = image::open(path).unwrap();
            assert_eq!(decoded.color(), image::ColorType::L8);
            decoded.into_luma8().into_raw()
        };
        assert_eq!(grey(&paths[0]), [0, 128, 255, 255]);
        // 0.04, the dielectric F₀, is the renderers' specular 0.5.
        assert_eq!(grey(&paths[1]), [0, 128, 64, 255]);
        let orm = image::open(&paths[2]).unwrap();
        assert_eq!(orm.color(), image::ColorType::Rgb8);
        let orm = orm.into_rgb8();
        assert_eq!(orm.get_pixel(1, 0).0, [255, 128, 0]);
        assert_eq!(orm.get_pixel(2, 0).0, [255, 255, 0]);
    }

    #[test]
    fn albedo_png_is_srgb() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("albedo.png");
        let albedo = Grid::from_vec(
            4,
            1,
            vec![[0.0f32, 0.5, 1.0], [2.0, -1.0, 0.5], [0.5; 3], [0.0; 3]],
        )
        .unwrap();
        write_albedo_png(&path, &albedo).unwrap();
        let decoded = image::open(&path).unwrap();
        assert_eq!(decoded.color(), image::ColorType::Rgb8);
        let decoded = decoded.into_rgb8();
        assert_eq!(decoded.get_pixel(0, 0).0, [0, 188, 255]);
        assert_eq!(decoded.get_pixel(1, 0).0, [255, 0, 188], "clamped");
    }
}
