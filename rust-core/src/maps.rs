//! Map files: float TIFFs (exact values: height in mm, unit normals, linear albedo) and the
//! 8/16-bit PNG encodings designers and renderers read.

use std::io::{BufReader, Cursor};
use std::path::Path;
use std::str::FromStr;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::imageops::{self, FilterType as ResizeFilter};
use image::{ExtendedColorType, ImageBuffer, ImageEncoder, Luma, Rgb, RgbImage};
use tiff::decoder::{Decoder, DecodingResult};
use tiff::encoder::{colortype, TiffEncoder};

use crate::atomic;
use crate::capture::{linear_to_srgb, Frame, Samples};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;

/// Writes a 1-channel f32 TIFF (e.g. height in mm), atomically.
pub fn write_tiff_f32(path: &Path, map: &Grid<f32>) -> Result<()> {
    let mut bytes = Cursor::new(Vec::new());
    TiffEncoder::new(&mut bytes)
        .and_then(|mut e| {
            e.write_image::<colortype::Gray32Float>(
                map.width() as u32,
                map.height() as u32,
                map.as_slice(),
            )
        })
        .map_err(|e| tiff_error(path, e))?;
    atomic::write_bytes(path, bytes.get_ref())
}

/// Writes a 3-channel f32 TIFF (e.g. unit normals, linear albedo), atomically.
pub fn write_tiff_rgb_f32(path: &Path, map: &Grid<[f32; 3]>) -> Result<()> {
    let flat: Vec<f32> = map.as_slice().iter().flatten().copied().collect();
    let mut bytes = Cursor::new(Vec::new());
    TiffEncoder::new(&mut bytes)
        .and_then(|mut e| {
            e.write_image::<colortype::RGB32Float>(map.width() as u32, map.height() as u32, &flat)
        })
        .map_err(|e| tiff_error(path, e))?;
    atomic::write_bytes(path, bytes.get_ref())
}

/// Reads a float TIFF: `(width, height, channels, samples)`.
pub fn read_tiff_f32(path: &Path) -> Result<(usize, usize, usize, Vec<f32>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut decoder = Decoder::new(BufReader::new(file)).map_err(|e| tiff_error(path, e))?;
    let (width, height) = decoder.dimensions().map_err(|e| tiff_error(path, e))?;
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

/// Writes unit normals as a 16-bit RGB PNG, atomically: channel = round((n + 1)/2 · 65535),
/// with n.y negated for [`NormalConvention::DirectX`]. Non-finite normals are written flat.
pub fn write_normal_png(
    path: &Path,
    normals: &Grid<[f32; 3]>,
    convention: NormalConvention,
) -> Result<()> {
    let flip = match convention {
        NormalConvention::OpenGl => 1.0,
        NormalConvention::DirectX => -1.0,
    };
    let mut bytes = Vec::with_capacity(normals.as_slice().len() * 6);
    for &n in normals.as_slice() {
        let [x, y, z] = finite_normal(n);
        for c in [x, flip * y, z] {
            bytes.extend_from_slice(&unit_to_u16(c).to_ne_bytes());
        }
    }
    write_png(
        path,
        &bytes,
        normals.width(),
        normals.height(),
        ExtendedColorType::Rgb16,
    )
}

/// Writes linear albedo as an 8-bit sRGB PNG (clamped to [0, 1]), atomically.
pub fn write_albedo_png(path: &Path, albedo: &Grid<[f32; 3]>) -> Result<()> {
    let bytes: Vec<u8> = albedo
        .as_slice()
        .iter()
        .flat_map(|rgb| rgb.map(srgb8))
        .collect();
    write_png(
        path,
        &bytes,
        albedo.width(),
        albedo.height(),
        ExtendedColorType::Rgb8,
    )
}

/// Writes a height map as a 16-bit grey PNG, atomically: the lowest finite height → 0, the
/// highest → 65535 (a flat field, and non-finite cells, → 0). Returns `(min_mm, max_mm)` so the
/// grey levels can be read back as heights.
pub fn write_height_png(path: &Path, height: &Grid<f32>) -> Result<(f32, f32)> {
    let (min, max) = finite_range(height.as_slice()).unwrap_or((0.0, 0.0));
    let span = (max - min) as f64;
    let mut bytes = Vec::with_capacity(height.as_slice().len() * 2);
    for &z in height.as_slice() {
        let level = if span > 0.0 && z.is_finite() {
            ((z - min) as f64 / span * 65535.0).round() as u16
        } else {
            0
        };
        bytes.extend_from_slice(&level.to_ne_bytes());
    }
    write_png(
        path,
        &bytes,
        height.width(),
        height.height(),
        ExtendedColorType::L16,
    )?;
    Ok((min, max))
}

/// Widest preview panel: three side by side with the gaps stay near 1920 px.
const PANEL_MAX_WIDTH: u32 = 634;
const PANEL_MAX_HEIGHT: u32 = 960;
/// Smaller inputs are enlarged (nearest neighbour, whole factors) up to about this width.
const PANEL_MIN_WIDTH: u32 = 320;
const PANEL_GAP: u32 = 8;
const PREVIEW_BACKGROUND: Rgb<u8> = Rgb([40, 40, 40]);

/// A preview for judging a scan at a glance: shaded relief of the height field, the albedo, and
/// the normal map ((n + 1)/2, OpenGL), side by side at one panel size, the whole at most about
/// 1920 px wide.
///
/// The relief is a hillshade lit from the upper left at 45° elevation. Slopes are scaled so that
/// the 90th percentile of the gradient magnitude becomes 45°: micro-textures with slopes of a
/// fraction of a degree show as clearly as rough ones (the relief is qualitative, not to scale).
/// It is tinted by height (blue low, amber high, 2nd to 98th percentile) so that form and
/// texture read apart. A larger field is shaded after downscaling, so the relief shown is the
/// one visible at the panel's resolution rather than averaged-out pixel noise.
pub fn render_preview(
    height: &HeightField,
    albedo: &Grid<[f32; 3]>,
    normals: &Grid<[f32; 3]>,
) -> RgbImage {
    let (w, h) = (height.width().max(1) as u32, height.height().max(1) as u32);
    let shrink = f64::min(
        PANEL_MAX_WIDTH as f64 / w as f64,
        PANEL_MAX_HEIGHT as f64 / h as f64,
    )
    .min(1.0);
    let (pw, ph) = (
        (w as f64 * shrink).round().max(1.0) as u32,
        (h as f64 * shrink).round().max(1.0) as u32,
    );
    let enlarge = (PANEL_MIN_WIDTH / pw).min(PANEL_MAX_HEIGHT / ph).max(1);

    let relief = shaded_relief(
        &resized_heights(height, pw, ph),
        height.pixel_size_mm * w as f64 / pw as f64,
    );
    let albedo_panel = rgb_panel(albedo, pw, ph, |c| c.map(srgb8));
    let normal_panel = rgb_panel(normals, pw, ph, |n| {
        finite_normal(n).map(|c| ((c.clamp(-1.0, 1.0) + 1.0) * 0.5 * 255.0).round() as u8)
    });

    let (cw, ch) = (pw * enlarge, ph * enlarge);
    let mut canvas = RgbImage::from_pixel(3 * cw + 2 * PANEL_GAP, ch, PREVIEW_BACKGROUND);
    for (k, panel) in [relief, albedo_panel, normal_panel].iter().enumerate() {
        let panel = if enlarge > 1 {
            imageops::resize(panel, cw, ch, ResizeFilter::Nearest)
        } else {
            panel.clone()
        };
        imageops::replace(&mut canvas, &panel, (k as u32 * (cw + PANEL_GAP)) as i64, 0);
    }
    canvas
}

/// Writes [`render_preview`] as an 8-bit RGB PNG, atomically.
pub fn write_preview_png(
    path: &Path,
    height: &HeightField,
    albedo: &Grid<[f32; 3]>,
    normals: &Grid<[f32; 3]>,
) -> Result<()> {
    let preview = render_preview(height, albedo, normals);
    write_png(
        path,
        preview.as_raw(),
        preview.width() as usize,
        preview.height() as usize,
        ExtendedColorType::Rgb8,
    )
}

/// The height field at `pw × ph`, non-finite cells replaced by the mean (box-filtered when
/// shrinking, so no sample is skipped).
fn resized_heights(height: &HeightField, pw: u32, ph: u32) -> ImageBuffer<Luma<f32>, Vec<f32>> {
    let (w, h) = (height.width() as u32, height.height() as u32);
    let data = height.heights_mm.as_slice();
    let finite: Vec<f64> = data
        .iter()
        .filter(|z| z.is_finite())
        .map(|&z| z as f64)
        .collect();
    let mean = if finite.is_empty() {
        0.0
    } else {
        finite.iter().sum::<f64>() / finite.len() as f64
    };
    let cleaned: Vec<f32> = data
        .iter()
        .map(|&z| if z.is_finite() { z } else { mean as f32 })
        .collect();
    match ImageBuffer::<Luma<f32>, _>::from_raw(w, h, cleaned) {
        Some(image) if (w, h) == (pw, ph) => image,
        Some(image) if w > 0 && h > 0 => imageops::resize(&image, pw, ph, ResizeFilter::Triangle),
        _ => ImageBuffer::from_pixel(pw, ph, Luma([0.0])),
    }
}

/// Hillshade of `heights` (grid spacing `pixel_mm`), see [`render_preview`].
fn shaded_relief(heights: &ImageBuffer<Luma<f32>, Vec<f32>>, pixel_mm: f64) -> RgbImage {
    let (w, h) = heights.dimensions();
    let z = |c: u32, r: u32| heights.get_pixel(c, r)[0] as f64;
    // Central differences (one-sided at the border); y is up, against the row index.
    let mut gradients = Vec::with_capacity((w * h) as usize);
    for r in 0..h {
        let (up, down) = (r.saturating_sub(1), (r + 1).min(h - 1));
        for c in 0..w {
            let (left, right) = (c.saturating_sub(1), (c + 1).min(w - 1));
            let gx = if right > left {
                (z(right, r) - z(left, r)) / ((right - left) as f64 * pixel_mm)
            } else {
                0.0
            };
            let gy = if down > up {
                (z(c, up) - z(c, down)) / ((down - up) as f64 * pixel_mm)
            } else {
                0.0
            };
            gradients.push((gx, gy));
        }
    }
    let mut magnitudes: Vec<f64> = gradients.iter().map(|&(gx, gy)| gx.hypot(gy)).collect();
    let p90 = percentile(&mut magnitudes, 0.9);
    let gain = if p90 > 0.0 && p90.is_finite() {
        1.0 / p90
    } else {
        1.0
    };
    let mut levels: Vec<f64> = heights.as_raw().iter().map(|&v| v as f64).collect();
    let (low, high) = (percentile(&mut levels, 0.02), percentile(&mut levels, 0.98));
    let light = {
        let (azimuth, elevation) = (135f64.to_radians(), 45f64.to_radians());
        [
            azimuth.cos() * elevation.cos(),
            azimuth.sin() * elevation.cos(),
            elevation.sin(),
        ]
    };
    let mut image = RgbImage::new(w, h);
    for (i, pixel) in image.pixels_mut().enumerate() {
        let (gx, gy) = gradients[i];
        let (nx, ny) = (-gain * gx, -gain * gy);
        let shade = ((nx * light[0] + ny * light[1] + light[2]) / (nx * nx + ny * ny + 1.0).sqrt())
            .max(0.0);
        let t = if high > low {
            ((heights.as_raw()[i] as f64 - low) / (high - low)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let tint = height_tint(t);
        // Flat ground (shade ≈ 0.71) sits at about 80 % brightness; shadows keep some tint.
        let brightness = 0.12 + 0.98 * shade;
        *pixel = Rgb(tint.map(|c| (c * brightness * 255.0).round().clamp(0.0, 255.0) as u8));
    }
    image
}

/// A muted blue → grey → amber ramp (display values, 0..1) for the height tint.
fn height_tint(t: f64) -> [f64; 3] {
    const LOW: [f64; 3] = [0.62, 0.78, 1.0];
    const MID: [f64; 3] = [0.92, 0.92, 0.90];
    const HIGH: [f64; 3] = [1.0, 0.80, 0.52];
    let (a, b, s) = if t < 0.5 {
        (LOW, MID, t * 2.0)
    } else {
        (MID, HIGH, t * 2.0 - 1.0)
    };
    [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * s)
}

/// `map` at `pw × ph`, averaged in linear f32 before `encode` turns a cell into 8-bit RGB.
fn rgb_panel(
    map: &Grid<[f32; 3]>,
    pw: u32,
    ph: u32,
    encode: impl Fn([f32; 3]) -> [u8; 3],
) -> RgbImage {
    let (w, h) = (map.width() as u32, map.height() as u32);
    let flat: Vec<f32> = map
        .as_slice()
        .iter()
        .flat_map(|c| c.map(|v| if v.is_finite() { v } else { 0.0 }))
        .collect();
    let source = match ImageBuffer::<Rgb<f32>, _>::from_raw(w, h, flat) {
        Some(image) if w > 0 && h > 0 => image,
        _ => return RgbImage::from_pixel(pw, ph, PREVIEW_BACKGROUND),
    };
    let scaled = if (w, h) == (pw, ph) {
        source
    } else {
        imageops::resize(&source, pw, ph, ResizeFilter::Triangle)
    };
    let mut panel = RgbImage::new(pw, ph);
    for (out, p) in panel.pixels_mut().zip(scaled.pixels()) {
        *out = Rgb(encode(p.0));
    }
    panel
}

/// The `q`-quantile of `values` (reorders them); 0 when empty.
fn percentile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((values.len() - 1) as f64 * q).round() as usize;
    *values.select_nth_unstable_by(k, f64::total_cmp).1
}

fn finite_range(values: &[f32]) -> Option<(f32, f32)> {
    values
        .iter()
        .filter(|v| v.is_finite())
        .fold(None, |range, &v| match range {
            None => Some((v, v)),
            Some((lo, hi)) => Some((f32::min(lo, v), f32::max(hi, v))),
        })
}

fn finite_normal(n: [f32; 3]) -> [f32; 3] {
    if n.iter().all(|c| c.is_finite()) {
        n
    } else {
        [0.0, 0.0, 1.0]
    }
}

fn unit_to_u16(c: f32) -> u16 {
    (((c as f64 + 1.0) * 0.5 * 65535.0).round()).clamp(0.0, 65535.0) as u16
}

/// Linear [0, 1] → 8-bit sRGB (clamped).
pub(crate) fn srgb8(linear: f32) -> u8 {
    (linear_to_srgb(linear) * 255.0).round() as u8
}

/// Encodes to memory (fast deflate, adaptive filters: a few ms for a 640 × 480 16-bit map) and
/// writes atomically.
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
    write_png(path, &bytes, frame.width, frame.height, color)
}

fn u16_bytes(values: &[u16]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_ne_bytes()).collect()
}

fn write_png(
    path: &Path,
    data: &[u8],
    width: usize,
    height: usize,
    color: ExtendedColorType,
) -> Result<()> {
    let image_error = |message: String| Error::Image {
        path: path.to_owned(),
        message,
    };
    let (w, h) = (
        u32::try_from(width).map_err(|_| image_error("too wide for PNG".into()))?,
        u32::try_from(height).map_err(|_| image_error("too tall for PNG".into()))?,
    );
    let mut bytes = Vec::new();
    PngEncoder::new_with_quality(&mut bytes, CompressionType::Fast, FilterType::Adaptive)
        .write_image(data, w, h, color)
        .map_err(|e| image_error(format!("PNG: {e}")))?;
    atomic::write_bytes(path, &bytes)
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

    /// A test surface: a dome with a few µm of ridges and a scratch on a 20 × 15 mm tile.
    fn test_scan(w: usize, h: usize) -> (HeightField, Grid<[f32; 3]>, Grid<[f32; 3]>) {
        let pixel = 20.0 / w as f64;
        let plane = crate::lights::SamplePlane {
            width: w,
            height: h,
            pixel_size_mm: pixel,
        };
        let z = |x: f64, y: f64| {
            let dome = 0.05 * (-(x * x + y * y) / 40.0).exp();
            let ridges = 0.004 * (x * 2.5 + 0.3 * y).sin();
            let scratch = -0.01 * (-((y - 0.4 * x - 2.0) / 0.15).powi(2)).exp();
            dome + ridges + scratch
        };
        let heights = Grid::from_fn(w, h, |c, r| {
            let (x, y) = plane.position_mm(c, r);
            z(x, y) as f32
        });
        let normals = Grid::from_fn(w, h, |c, r| {
            let (x, y) = plane.position_mm(c, r);
            let e = 1e-4;
            let gx = (z(x + e, y) - z(x - e, y)) / (2.0 * e);
            let gy = (z(x, y + e) - z(x, y - e)) / (2.0 * e);
            let l = (gx * gx + gy * gy + 1.0).sqrt();
            [(-gx / l) as f32, (-gy / l) as f32, (1.0 / l) as f32]
        });
        let albedo = Grid::from_fn(w, h, |c, r| {
            let (x, y) = plane.position_mm(c, r);
            let spot = if (x - 4.0).hypot(y + 3.0) < 2.0 {
                0.5
            } else {
                1.0
            };
            [0.45 * spot as f32, 0.3, 0.2 + 0.05 * (x as f32 / 10.0)]
        });
        (
            HeightField {
                heights_mm: heights,
                pixel_size_mm: pixel,
            },
            albedo,
            normals,
        )
    }

    #[test]
    fn preview_layout() {
        for (w, h) in [(640, 480), (1600, 1200), (100, 80), (3, 2)] {
            let (height, albedo, normals) = test_scan(w, h);
            let preview = render_preview(&height, &albedo, &normals);
            assert!(
                preview.width() <= 1920 + 2 * PANEL_GAP,
                "{w}×{h} → {}",
                preview.width()
            );
            let panel = (preview.width() - 2 * PANEL_GAP) / 3;
            assert_eq!(preview.width(), 3 * panel + 2 * PANEL_GAP);
            assert!((preview.height() as f64 / panel as f64 - h as f64 / w as f64).abs() < 0.05);
            if w == 640 {
                // The relief has contrast, the gaps are background.
                let lum: Vec<u8> = (0..panel)
                    .map(|x| preview.get_pixel(x, preview.height() / 2)[1])
                    .collect();
                let (lo, hi) = (lum.iter().min().unwrap(), lum.iter().max().unwrap());
                assert!(hi - lo > 60, "relief contrast {lo}..{hi}");
                assert_eq!(*preview.get_pixel(panel + 1, 5), PREVIEW_BACKGROUND);
            }
        }
        let empty = HeightField {
            heights_mm: Grid::filled(0, 0, 0.0),
            pixel_size_mm: 0.01,
        };
        let none = Grid::filled(0, 0, [0.0f32; 3]);
        assert!(
            render_preview(&empty, &none, &none).width() > 0,
            "no panic on empty maps"
        );
    }
}
