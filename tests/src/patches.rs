//! Patches of measured topographies scanned as the scanner would scan them: another
//! instrument's file levelled, its non-measured points filled by the nearest measured one,
//! enlarged to the scanner's pixel with its slopes kept (lateral and vertical scaled alike),
//! cut into windows that may be turned and resampled, rendered as a near-field ring capture
//! with a Blinn–Phong gloss (8-bit sRGB, sensor noise, cast shadows) and reconstructed with
//! the default options. Rendered families go through the same capture and reconstruction.

use std::collections::VecDeque;
use std::path::Path;

use microtexture::capture::{Capture, Frame, Samples};
use microtexture::color::luminance;
use microtexture::formats::{self, ReadLimits};
use microtexture::heightfield::Edges;
use microtexture::pipeline::{reconstruct, ReconstructOptions};
use microtexture::sim::{render, CaptureSpec, RenderOptions, Specular, Surface};
use microtexture::{Grid, HeightField, NoProgress, Provenance, Texture};

/// The scanner's pixel the patches are enlarged to, mm.
pub const SCANNER_PIXEL_MM: f64 = 0.0148;
/// The grey of every rendered sample (linear), so that only the geometry tells them apart.
pub const ALBEDO: f32 = 0.45;
/// The Blinn–Phong exponent of the gloss.
pub const SHININESS: f32 = 40.0;
/// Sensor noise of the rendered captures, linear.
pub const NOISE_SIGMA: f32 = 0.003;

/// A measured topography, levelled and filled, on its own grid.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Heights, mm, on the file's grid; row 0 the top.
    pub heights_mm: Grid<f64>,
    /// The file's pixel, mm.
    pub pixel_mm: f64,
    /// Columns and rows of the part of the file patches may use, `[c0, c1) × [r0, r1)`.
    pub usable: ([usize; 2], [usize; 2]),
}

impl Measured {
    /// Reads `path`, keeps the rows of `rows` (all when `None`), removes the least-squares
    /// plane of the measured points and fills every non-measured point with the height of the
    /// nearest measured one (4-neighbour breadth-first order).
    pub fn read(path: &Path, rows: Option<[usize; 2]>) -> Measured {
        let topography = formats::read_topography(path, &ReadLimits::default())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (w, h) = topography.size();
        let [r0, r1] = rows.unwrap_or([0, h]);
        let mut z = Grid::from_fn(w, r1 - r0, |c, r| {
            *topography.heights_m.get(c, r + r0) * 1e3
        });
        level(&mut z);
        fill_nearest(&mut z);
        Measured {
            heights_mm: z,
            pixel_mm: topography.dx_m * 1e3,
            usable: ([0, w], [0, r1 - r0]),
        }
    }

    /// Height at the fractional grid position `(x, y)` (columns, rows), bilinear, clamped to
    /// the grid.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let (w, h) = (self.heights_mm.width(), self.heights_mm.height());
        let x = x.clamp(0.0, (w - 1) as f64);
        let y = y.clamp(0.0, (h - 1) as f64);
        let (c0, r0) = (x.floor() as usize, y.floor() as usize);
        let (c1, r1) = ((c0 + 1).min(w - 1), (r0 + 1).min(h - 1));
        let (fx, fy) = (x - c0 as f64, y - r0 as f64);
        let z = |c, r| *self.heights_mm.get(c, r);
        (z(c0, r0) * (1.0 - fx) + z(c1, r0) * fx) * (1.0 - fy)
            + (z(c0, r1) * (1.0 - fx) + z(c1, r1) * fx) * fy
    }
}

/// A window of a measured topography to scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Centre, in the file's columns and rows.
    pub centre: [f64; 2],
    /// Columns and rows of the scan.
    pub size: (usize, usize),
    /// The sample turned on the stage, degrees counter-clockwise.
    pub turned_deg: f64,
    /// The scan's pixel over the scanner's ([`SCANNER_PIXEL_MM`]): 1.1 is a 10 % coarser scan.
    pub pixel_ratio: f64,
}

impl Window {
    /// The largest window of `size`'s aspect (at most `size`) turned by `turned_deg` about
    /// `centre` whose corners stay in the usable part of `measured`.
    pub fn fitted(
        measured: &Measured,
        centre: [f64; 2],
        size: (usize, usize),
        turned_deg: f64,
        pixel_ratio: f64,
    ) -> Window {
        let step = pixel_ratio;
        // Nearer a quarter turn than none, the scan frames the turned patch upright.
        let quarter = (turned_deg.rem_euclid(180.0) - 90.0).abs() < 45.0;
        let size = if quarter { (size.1, size.0) } else { size };
        let (cos, sin) = (
            turned_deg.to_radians().cos().abs(),
            turned_deg.to_radians().sin().abs(),
        );
        let half = |n: usize| (n as f64 - 1.0) * step / 2.0;
        let (hw, hh) = (half(size.0), half(size.1));
        let ([c0, c1], [r0, r1]) = measured.usable;
        let room_x = (centre[0] - c0 as f64).min(c1 as f64 - 1.0 - centre[0]);
        let room_y = (centre[1] - r0 as f64).min(r1 as f64 - 1.0 - centre[1]);
        let t = (room_x / (hw * cos + hh * sin))
            .min(room_y / (hw * sin + hh * cos))
            .min(1.0);
        Window {
            centre,
            size: (
                ((size.0 as f64 * t).floor() as usize).max(16),
                ((size.1 as f64 * t).floor() as usize).max(16),
            ),
            turned_deg,
            pixel_ratio,
        }
    }

    /// The window's heights, mm, at the scan's pixel `SCANNER_PIXEL_MM · pixel_ratio`: the
    /// file's heights scaled by `SCANNER_PIXEL_MM / file pixel` (slopes kept).
    pub fn height_field(&self, measured: &Measured) -> HeightField {
        let scale = SCANNER_PIXEL_MM / measured.pixel_mm;
        let (w, h) = self.size;
        let (sin, cos) = self.turned_deg.to_radians().sin_cos();
        let step = self.pixel_ratio;
        // Turning the sample counter-clockwise (y up) moves what the camera sees at image
        // offset (u, v) to the sample's (u cos + v sin, −u sin + v cos) with v measured up.
        let heights = Grid::from_fn(w, h, |c, r| {
            let u = (c as f64 - (w as f64 - 1.0) / 2.0) * step;
            let v = -(r as f64 - (h as f64 - 1.0) / 2.0) * step;
            let (x, y) = (u * cos + v * sin, -u * sin + v * cos);
            (measured.at(self.centre[0] + x, self.centre[1] - y) * scale) as f32
        });
        let mut field = HeightField::square(heights, SCANNER_PIXEL_MM * step);
        field.remove_plane();
        field
    }
}

/// The least-squares plane of the finite values removed.
fn level(z: &mut Grid<f64>) {
    let (w, h) = (z.width(), z.height());
    // Normal equations of z = a + b·x + c·y over the measured points.
    let mut m = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    for r in 0..h {
        for c in 0..w {
            let v = *z.get(c, r);
            if v.is_finite() {
                let basis = [1.0, c as f64, r as f64];
                for i in 0..3 {
                    for j in 0..3 {
                        m[i][j] += basis[i] * basis[j];
                    }
                    rhs[i] += basis[i] * v;
                }
            }
        }
    }
    let solution = microtexture::nalgebra::Matrix3::from_fn(|i, j| m[i][j])
        .lu()
        .solve(&microtexture::nalgebra::Vector3::from(rhs))
        .expect("a plane through the measured points");
    for r in 0..h {
        for c in 0..w {
            let plane = solution[0] + solution[1] * c as f64 + solution[2] * r as f64;
            z.as_mut_slice()[r * w + c] -= plane;
        }
    }
}

/// Every NaN replaced by the value of its nearest finite neighbour (breadth-first over
/// 4-neighbours from every measured point at once).
fn fill_nearest(z: &mut Grid<f64>) {
    let (w, h) = (z.width(), z.height());
    let mut queue: VecDeque<(usize, usize)> = VecDeque::new();
    for r in 0..h {
        for c in 0..w {
            if z.get(c, r).is_finite() {
                queue.push_back((c, r));
            }
        }
    }
    assert!(!queue.is_empty(), "no measured point");
    while let Some((c, r)) = queue.pop_front() {
        let v = *z.get(c, r);
        let neighbours = [
            (c.wrapping_sub(1), r),
            (c + 1, r),
            (c, r.wrapping_sub(1)),
            (c, r + 1),
        ];
        for (nc, nr) in neighbours {
            if nc < w && nr < h && z.get(nc, nr).is_nan() {
                z.as_mut_slice()[nr * w + nc] = v;
                queue.push_back((nc, nr));
            }
        }
    }
}

/// The render options of a scan with Blinn–Phong `gloss` (strength relative to the albedo,
/// 0–0.1), cast shadows and sensor noise seeded by `seed`.
pub fn render_options(gloss: f32, seed: u64) -> RenderOptions {
    RenderOptions {
        cast_shadows: true,
        specular: (gloss > 0.0).then_some(Specular {
            strength: gloss * luminance([ALBEDO; 3]),
            shininess: SHININESS,
        }),
        noise_sigma: NOISE_SIGMA,
        seed,
        ..RenderOptions::default()
    }
}

/// The capture of `sample` under the shipped ring with `render`, quantised as 8-bit sRGB
/// files would be, reconstructed with the default options.
pub fn scan_sample(sample: &Texture, render_with: &RenderOptions) -> Texture {
    let (width, height) = sample.size();
    let spec = CaptureSpec {
        width,
        height,
        pixel_size_mm: sample.pixel_size_mm(),
        render: *render_with,
        ..CaptureSpec::default()
    };
    let images = render(sample, &spec.lights, render_with);
    let frames = images
        .iter()
        .map(|image| Frame {
            width,
            height,
            channels: 3,
            samples: Samples::U8(
                image
                    .as_slice()
                    .iter()
                    .flatten()
                    .map(|&v| spec.encoding.encode_u8(v))
                    .collect(),
            ),
        })
        .collect();
    let manifest = spec.manifest(Path::new("rendered")).unwrap();
    let capture = Capture::new(manifest, frames, None).unwrap();
    reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress)
        .unwrap()
        .texture
}

/// A grey sample of the height field `field` (normals from its heights).
pub fn sample_of(field: HeightField) -> Texture {
    let normals = field.normals(Edges::OneSided);
    let albedo = Grid::from_fn(field.width(), field.height(), |_, _| [ALBEDO; 3]);
    Texture::new(field, normals, albedo, Provenance::new("measured patch")).unwrap()
}

/// The scan of `window` of `measured` with `gloss` (0–0.1).
pub fn scan_window(measured: &Measured, window: &Window, gloss: f32, seed: u64) -> Texture {
    let sample = sample_of(window.height_field(measured));
    scan_sample(&sample, &render_options(gloss, seed))
}

/// The scan of a rendered family `surface` (seed 1), `moved_mm` across it, turned by
/// `turned_deg`, at `pixel_ratio` times the scanner's pixel, `size` pixels, with `gloss`.
pub fn scan_family(
    surface: Surface,
    moved_mm: [f64; 2],
    turned_deg: f64,
    pixel_ratio: f64,
    size: (usize, usize),
    gloss: f32,
    seed: u64,
) -> Texture {
    let spec = CaptureSpec {
        surface,
        surface_seed: 1,
        width: size.0,
        height: size.1,
        pixel_size_mm: SCANNER_PIXEL_MM * pixel_ratio,
        turned_deg,
        moved_mm,
        albedo_rgb: Some([ALBEDO as f64; 3]),
        ..CaptureSpec::default()
    };
    let sample = spec.sample().unwrap();
    scan_sample(&sample, &render_options(gloss, seed))
}
