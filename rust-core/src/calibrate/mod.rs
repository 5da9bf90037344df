//! Light calibration from a chrome (mirror) ball.
//!
//! Computes the distant-light directions of a capture from images of a mirror sphere taken
//! under the same lights — the standard chrome-sphere method of the photometric-stereo
//! literature (e.g. Woodham 1980; the UW CSE455 photometric-stereo project; Ackermann &
//! Goesele's survey, 2015). The camera is taken as orthographic, so the view direction is
//! v = (0, 0, 1) everywhere:
//!
//! 1. The ball's silhouette is fitted with a circle (centre, radius) to sub-pixel accuracy
//!    ([`circle::fit_circle`]): sub-pixel boundary points, an algebraic (Kåsa) least-squares fit, then a
//!    geometric Gauss–Newton refinement with iterative 3·MAD outlier rejection.
//! 2. In each image the specular highlight is located as the intensity-weighted centroid of the
//!    single bright blob inside the disk ([`highlight::find_highlight`]).
//! 3. The sphere normal there is n = ((px − cx)/r, −(py − cy)/r, √(1 − nx² − ny²)) (y up), and by
//!    the law of reflection the light is l = 2(n·v)n − v ([`highlight::light_from_highlight`]).
//!
//! Near-field LED positions ([`calibrate_ring`]): with the LEDs ~20 mm from the sample, each
//! LED's direction changes across the field, so a direction per LED is not enough. A ball of
//! known diameter D resting on the sample plane, photographed at two or more places in the
//! field, gives per LED one reflected ray per place: from the highlight's point on the sphere
//! `P = C + (D/2)·n` (centre `C` at height D/2 above the plane, in mm from the pixel size)
//! along `l = 2(n·v)n − v`. The LED is the least-squares intersection of its rays, the point
//! `X` minimising `Σᵢ |(I − lᵢlᵢᵀ)(X − Pᵢ)|²`, i.e. `(Σᵢ Aᵢ) X = Σᵢ Aᵢ Pᵢ` with
//! `Aᵢ = I − lᵢlᵢᵀ`. The highlight gives no brightness, so calibrated LEDs get intensity 1; the
//! flat field ([`crate::flatfield`]) carries their brightness differences.
//!
//! Frame as everywhere in the crate: x = image columns (right), y = image up, z toward the
//! camera. Pixel coordinates are continuous: pixel (column, row) covers
//! [column, column + 1) × [row, row + 1), its centre is at (column + 0.5, row + 0.5), row downward.

pub mod circle;
mod files;
pub mod flat_field;
mod folder;
pub mod highlight;
pub mod ring;

use std::path::Path;

use crate::capture::manifest::lights_json;
use crate::capture::{Capture, Manifest, ManifestFields, ReadLimits};
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::lights::LightModel;
pub use circle::{fit_circle, fit_circle_points, Circle, Silhouette};
pub use files::{
    calibrate_flat_into, calibrate_lights_into, calibrate_ring_into, FlatWritten, LightsWritten,
    ProfileDestination, ProfileOutput, RingWritten, CALIBRATION_FILE,
};
pub use folder::{
    calibrate_lights_in_folder, calibrate_ring_in_folders, folder_mask, read_grey, RingFolders,
};
use highlight::highlight;
pub use highlight::{find_highlight, light_from_highlight};
pub use ring::{calibrate_ring, RingCalibration};

/// The result of [`calibrate_lights`].
#[derive(Debug, Clone, PartialEq)]
pub struct LightCalibration {
    /// Width and height of the calibration images, pixels.
    pub image_size_px: (usize, usize),
    /// The ball's silhouette.
    pub circle: Circle,
    /// Highlight centroid per image (column, row; continuous pixel coordinates).
    pub highlights_px: Vec<[f64; 2]>,
    /// Unit light direction per image (surface to light).
    pub directions: Vec<[f64; 3]>,
    /// Per image, 1 − s / (0.05 r), clamped to [0, 1], with s the RMS spread of the highlight
    /// blob (pixels) and r the ball radius: a compact highlight (a small, distant light)
    /// locates its direction well; one spread over 5 % of the radius gets 0.
    pub confidence: Vec<f64>,
}

/// Calibrates distant lights from images of a chrome ball, one image per light, all
/// `width × height` grey linear samples. The ball's circle comes from `mask` (0/255) when
/// given, otherwise from the per-pixel maximum of the images (see [`fit_circle`]); then each
/// image's highlight gives its light ([`find_highlight`], [`light_from_highlight`]).
///
/// Errors: fewer than 3 images; an image or the mask of the wrong length; no ball, or a ball
/// cut by the border; an image with no, several, or a saturated highlight (named).
pub fn calibrate_lights(
    images: &[(String, Vec<f32>)],
    width: usize,
    height: usize,
    mask: Option<&[u8]>,
) -> Result<LightCalibration> {
    if images.len() < 3 {
        return Err(Error::parameter(
            "images",
            format!(
                "{} chrome-ball image(s) given; at least 3 lights are needed",
                images.len()
            ),
        ));
    }
    for (name, samples) in images {
        if samples.len() != width * height {
            return Err(Error::Image {
                path: name.into(),
                message: format!("holds {} grey samples, not {width}×{height}", samples.len()),
            });
        }
    }
    let circle = match mask {
        Some(mask) => fit_circle(Silhouette::Mask(mask), width, height)
            .map_err(|m| Error::parameter("mask", m))?,
        None => {
            let (mut max, mut min) = (
                vec![f32::MIN; width * height],
                vec![f32::MAX; width * height],
            );
            for (_, samples) in images {
                for ((high, low), &v) in max.iter_mut().zip(min.iter_mut()).zip(samples) {
                    *high = high.max(v);
                    *low = low.min(v);
                }
            }
            // A ball on a dark background is brightest in the maximum image; a mirror ball that
            // reflects dark surroundings on a lit sample is darkest in the minimum image, where
            // no highlight remains.
            let darkness: Vec<f32> = min.iter().map(|v| -v).collect();
            fit_circle(Silhouette::Grey(&max), width, height)
                .or_else(|bright| {
                    fit_circle(Silhouette::Grey(&darkness), width, height).map_err(|dark| {
                        format!("{bright}; as a dark ball on a lighter background (minimum image): {dark}")
                    })
                })
                .map_err(|message| Error::Image {
                    path: format!(
                        "maximum of {} … {}",
                        images[0].0,
                        images[images.len() - 1].0
                    )
                    .into(),
                    message,
                })?
        }
    };
    let mut calibration = LightCalibration {
        image_size_px: (width, height),
        circle,
        highlights_px: Vec::with_capacity(images.len()),
        directions: Vec::with_capacity(images.len()),
        confidence: Vec::with_capacity(images.len()),
    };
    for (name, samples) in images {
        let h = highlight(samples, width, height, &circle).map_err(|message| Error::Image {
            path: name.into(),
            message,
        })?;
        let l = light_from_highlight(&circle, h.centre_px);
        calibration.highlights_px.push(h.centre_px);
        calibration.directions.push([l.x, l.y, l.z]);
        calibration
            .confidence
            .push((1.0 - h.spread_px / (0.05 * circle.radius_px)).clamp(0.0, 1.0));
    }
    Ok(calibration)
}

/// The `format` of `calibration.json`.
pub const CALIBRATION_FORMAT: &str = "microtexture-calibration/1";

impl LightCalibration {
    /// The calibrated lights as a distant light model.
    pub fn light_model(&self) -> LightModel {
        LightModel::Distant {
            directions: self.directions.iter().map(|&d| d.into()).collect(),
        }
    }

    /// `calibration.json`: the `lights` array ready for `capture.json` (image names as given),
    /// and the circle, highlights and confidence per light behind it.
    pub fn to_json(&self, images: &[String]) -> serde_json::Value {
        let (_, lights) = lights_json(&self.light_model(), images);
        let per_light: Vec<serde_json::Value> = images
            .iter()
            .zip(&self.highlights_px)
            .zip(&self.confidence)
            .map(|((image, highlight), confidence)| {
                serde_json::json!({"image": image, "highlight_px": highlight, "confidence": confidence})
            })
            .collect();
        serde_json::json!({
            "format": CALIBRATION_FORMAT,
            "method": "chrome ball, orthographic, law of reflection",
            "circle": {"centre_px": self.circle.centre_px, "radius_px": self.circle.radius_px},
            "lights": lights,
            "highlights": per_light,
        })
    }
}

/// What a device profile states beyond its lights.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceDescription {
    /// Object-space size of one pixel, mm.
    pub pixel_size_mm: f64,
    /// Encoding of the device's images.
    pub encoding: Encoding,
    /// Name of the device's dark frame (all LEDs off), if its captures have one.
    pub dark: Option<String>,
}

impl DeviceDescription {
    /// A device profile of `lights`, light `k` writing `images[k]`, checked by the contract's
    /// validator; `origin` names the profile in messages.
    pub fn profile(
        &self,
        origin: &Path,
        lights: LightModel,
        images: Vec<String>,
    ) -> Result<Manifest> {
        Manifest::new(
            origin,
            ManifestFields {
                pixel_size_mm: self.pixel_size_mm,
                encoding: self.encoding,
                lights,
                images,
                dark: self.dark.clone(),
                flat_field: None,
            },
        )
    }
}

/// Fits the flat field ([`flat_field::fit_capture`], total degree `degree`) to the white-card
/// images in `white_dir`, named as in `profile` and taken with its device, and returns the
/// profile with it and each LED's fit residual in percent. A flat field already in the profile
/// is replaced: the fit uses the raw images.
pub fn profile_with_flat_field(
    profile: &Manifest,
    white_dir: &Path,
    degree: usize,
) -> Result<(Manifest, Vec<f64>)> {
    let mut fields = profile.clone().into_fields();
    fields.flat_field = None;
    let origin = Path::new("profile");
    let capture = Capture::open_with(
        white_dir,
        Manifest::new(origin, fields.clone())?,
        Vec::new(),
        &ReadLimits::default(),
    )?;
    let fit = flat_field::fit_capture(&capture, degree)?;
    fields.flat_field = Some(fit.field);
    Ok((Manifest::new(origin, fields)?, fit.residual_percent))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::{Capture, Manifest, ManifestFields};
    use crate::color::{luminance, Encoding};
    use crate::lights::LightModel;
    use nalgebra::Vector3;
    use std::path::PathBuf;

    const W: usize = 220;
    const H: usize = 170;
    const TRUE: Circle = Circle {
        centre_px: [108.3, 83.7],
        radius_px: 55.2,
    };

    fn unit(elevation_deg: f64, azimuth_deg: f64) -> Vector3<f64> {
        let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
        Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
    }

    /// A grey disk (4×4 supersampled edge) over a textured background, with a Gaussian
    /// highlight where n = normalize(l + v) for each light of `lights`.
    fn render(circle: &Circle, lights: &[Vector3<f64>], disk_level: f32) -> Vec<f32> {
        let [cx, cy] = circle.centre_px;
        let r = circle.radius_px;
        let spots: Vec<[f64; 2]> = lights
            .iter()
            .map(|l| {
                let h = (l + Vector3::z()).normalize();
                [cx + r * h.x, cy - r * h.y]
            })
            .collect();
        let mut image = vec![0.0f32; W * H];
        for row in 0..H {
            for col in 0..W {
                let mut cover = 0.0;
                for sy in 0..4 {
                    for sx in 0..4 {
                        let x = col as f64 + (sx as f64 + 0.5) / 4.0;
                        let y = row as f64 + (sy as f64 + 0.5) / 4.0;
                        if (x - cx).hypot(y - cy) < r {
                            cover += 1.0 / 16.0;
                        }
                    }
                }
                let (x, y) = (col as f64 + 0.5, row as f64 + 0.5);
                let background = 0.1 + 0.05 * (0.7 * x).sin() * (0.5 * y).cos();
                let mut ball = f64::from(disk_level);
                for s in &spots {
                    let d2 = (x - s[0]).powi(2) + (y - s[1]).powi(2);
                    ball += 0.6 * (-d2 / (2.0 * 2.5 * 2.5)).exp();
                }
                image[row * W + col] = (cover * ball + (1.0 - cover) * background) as f32;
            }
        }
        image
    }

    fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        a.normalize()
            .dot(&b.normalize())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    fn truth() -> Vec<Vector3<f64>> {
        [
            (85.0, 10.0),
            (70.0, 45.0),
            (60.0, 150.0),
            (50.0, 230.0),
            (40.0, 300.0),
            (35.0, 20.0),
        ]
        .iter()
        .map(|&(e, a)| unit(e, a))
        .collect()
    }

    #[test]
    fn calibrate_synthetic_mirror_ball() {
        let lights = truth();
        let images: Vec<(String, Vec<f32>)> = lights
            .iter()
            .enumerate()
            .map(|(k, l)| (format!("ball_{k}.png"), render(&TRUE, &[*l], 0.3)))
            .collect();
        let calibration = calibrate_lights(&images, W, H, None).unwrap();
        let c = calibration.circle;
        let centre_error =
            (c.centre_px[0] - TRUE.centre_px[0]).hypot(c.centre_px[1] - TRUE.centre_px[1]);
        let radius_error = (c.radius_px - TRUE.radius_px).abs();
        assert!(centre_error < 0.3 && radius_error < 0.3, "{c:?}");
        for (k, l) in lights.iter().enumerate() {
            let got = Vector3::from(calibration.directions[k]);
            assert!((got.norm() - 1.0).abs() < 1e-12);
            let error = angle_deg(&got, l);
            assert!(error < 0.5, "light {k}: {error:.3}° off");
            assert!(calibration.confidence[k] > 0.0 && calibration.confidence[k] <= 1.0);
        }
        // The mask path: a binary mask of the true disk.
        let mask: Vec<u8> = (0..W * H)
            .map(|i| {
                let (x, y) = ((i % W) as f64 + 0.5, (i / W) as f64 + 0.5);
                if (x - TRUE.centre_px[0]).hypot(y - TRUE.centre_px[1]) < TRUE.radius_px {
                    255
                } else {
                    0
                }
            })
            .collect();
        let m = fit_circle(Silhouette::Mask(&mask), W, H).unwrap();
        assert!((m.centre_px[0] - TRUE.centre_px[0]).abs() < 0.3, "{m:?}");
        assert!((m.centre_px[1] - TRUE.centre_px[1]).abs() < 0.3, "{m:?}");
        assert!((m.radius_px - TRUE.radius_px).abs() < 0.3, "{m:?}");
    }

    #[test]
    fn calibrate_light_from_highlight_geometry() {
        let c = Circle {
            centre_px: [10.0, 10.0],
            radius_px: 5.0,
        };
        // Centre of the ball: the light is behind the camera.
        assert!((light_from_highlight(&c, [10.0, 10.0]) - Vector3::z()).norm() < 1e-12);
        // Up (smaller row) on the ball at 45° normal tilt: the light is straight up (+y).
        let s = 5.0 * std::f64::consts::FRAC_1_SQRT_2;
        let l = light_from_highlight(&c, [10.0, 10.0 - s]);
        assert!((l - Vector3::y()).norm() < 1e-12, "{l}");
    }

    #[test]
    fn calibrate_rejects_bad_input() {
        // Flat noise: no ball.
        let mut state = 12345u64;
        let mut noise = || {
            (0..W * H)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    0.4 + 0.2 * ((state >> 40) as f32 / (1u64 << 24) as f32)
                })
                .collect::<Vec<f32>>()
        };
        let images: Vec<(String, Vec<f32>)> = (0..3)
            .map(|k| (format!("noise_{k}.png"), noise()))
            .collect();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no ball"), "{e}");

        // A ball cut by the border.
        let cut = Circle {
            centre_px: [30.0, 80.0],
            radius_px: 50.0,
        };
        let lights = truth();
        let images: Vec<(String, Vec<f32>)> = lights[..3]
            .iter()
            .enumerate()
            .map(|(k, l)| (format!("cut_{k}.png"), render(&cut, &[*l], 0.3)))
            .collect();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cut by the image border"), "{e}");

        // Two highlights in one image, then one saturated image.
        let mut images: Vec<(String, Vec<f32>)> = lights[..4]
            .iter()
            .enumerate()
            .map(|(k, l)| (format!("ball_{k}.png"), render(&TRUE, &[*l], 0.3)))
            .collect();
        images[2].1 = render(&TRUE, &[lights[1], lights[3]], 0.3);
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ball_2.png") && e.contains("2 highlights"),
            "{e}"
        );
        images[2].1 = render(&TRUE, &[lights[2]], 1.0)
            .iter()
            .map(|v| v.min(1.0))
            .collect();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ball_2.png") && e.contains("saturated"), "{e}");
        // Too few images, wrong length.
        assert!(calibrate_lights(&images[..2], W, H, None).is_err());
        images[1].1.pop();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ball_1.png"), "{e}");
    }

    /// Grey linear images of a synthetic chrome ball on twill under `lights`, 640 × 480 at
    /// 0.015 mm/px, with noise and ±20 % LED gains.
    fn rendered_ball(
        lights: &crate::lights::LightModel,
        centre_mm: [f64; 2],
        diameter_mm: f64,
    ) -> Vec<(String, Vec<f32>)> {
        use crate::sim::{self, ChromeBall, LedResponse, RenderOptions, Surface};
        let sample = sim::sample_surface(Surface::Twill, 640, 480, 0.015, 3).unwrap();
        let options = RenderOptions {
            noise_sigma: 0.003,
            seed: 5,
            led_response: LedResponse {
                gain_spread: 0.2,
                lobe_exponent: 1.0,
                vignetting: 0.2,
                seed: 1,
            },
            ..RenderOptions::default()
        };
        let ball = ChromeBall {
            centre_mm,
            diameter_mm,
        };
        sim::render_chrome_ball(&sample, &ball, lights, &options)
            .iter()
            .enumerate()
            .map(|(k, image)| {
                let grey = image
                    .as_slice()
                    .iter()
                    .map(|&p| luminance(p).min(1.0))
                    .collect();
                (format!("led_{k}.png"), grey)
            })
            .collect()
    }

    #[test]
    fn rendered_chrome_ball_gives_distant_directions_within_half_a_degree() {
        let truth = truth();
        let lights = crate::lights::LightModel::Distant {
            directions: truth.clone(),
        };
        let images = rendered_ball(&lights, [0.6, -0.4], 4.0);
        let calibration = calibrate_lights(&images, 640, 480, None).unwrap();
        for (k, l) in truth.iter().enumerate() {
            let error = angle_deg(&Vector3::from(calibration.directions[k]), l);
            assert!(error < 0.5, "light {k}: {error:.3}° off");
        }
    }

    const BALL_PLACES: [[f64; 2]; 4] = [[-2.6, 1.5], [2.6, -1.5], [2.6, 1.5], [-2.6, -1.5]];

    /// `rings` as built (every LED moved by σ 0.3 mm per axis), calibrated from a 3 mm chrome
    /// ball at [`BALL_PLACES`] — its silhouette from the images, or with `masked` from a mask
    /// of its disc as a user draws one —: the balls' calibrations, the ring calibration, and
    /// the worst LED's distance from its true position, mm.
    fn triangulated(
        rings: &[crate::lights::Ring],
        masked: bool,
    ) -> (Vec<(String, LightCalibration)>, RingCalibration, f64) {
        let built = crate::sim::jittered_rings(rings, 0.3, 2);
        let LightModel::Points { positions_mm, .. } = &built else {
            unreachable!()
        };
        let balls: Vec<(String, LightCalibration)> = BALL_PLACES
            .iter()
            .map(|&centre| {
                let images = rendered_ball(&built, centre, 3.0);
                let name = format!("ball at {centre:?}");
                let disc: Vec<u8> = (0..640 * 480)
                    .map(|i| {
                        let x = ((i % 640) as f64 + 0.5 - 320.0) * 0.015 - centre[0];
                        let y = (240.0 - (i / 640) as f64 - 0.5) * 0.015 - centre[1];
                        if x.hypot(y) < 1.5 {
                            255
                        } else {
                            0
                        }
                    })
                    .collect();
                let mask = masked.then_some(&disc[..]);
                (name, calibrate_lights(&images, 640, 480, mask).unwrap())
            })
            .collect();
        let calibration = calibrate_ring(&balls, 640, 480, 0.015, 3.0).unwrap();
        let mut worst: f64 = 0.0;
        for (k, (got, truth)) in calibration
            .positions_mm
            .iter()
            .zip(positions_mm)
            .enumerate()
        {
            let error = (Vector3::from(*got) - truth).norm();
            eprintln!(
                "LED {k}: {got:.3?} vs {truth:.3?}: {error:.3} mm, ray rms {:.3} mm, spread {:.1}°",
                calibration.ray_rms_mm[k], calibration.ray_spread_deg[k]
            );
            worst = worst.max(error);
        }
        (balls, calibration, worst)
    }

    #[test]
    fn the_leds_of_two_rings_at_two_elevations_triangulate_within_0_3_mm_given_the_balls_mask() {
        use crate::sim::elevations::{HIGH_RING, LOW_RING};
        // The low ring lights the sample around the ball as brightly as the ball: the
        // silhouette is not found from the images, and a mask is needed.
        let built = crate::sim::jittered_rings(&[HIGH_RING, LOW_RING], 0.3, 2);
        let images = rendered_ball(&built, BALL_PLACES[0], 3.0);
        let e = calibrate_lights(&images, 640, 480, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no ball found"), "{e}");
        let (_, calibration, worst) = triangulated(&[HIGH_RING, LOW_RING], true);
        assert_eq!(calibration.positions_mm.len(), 16);
        assert!(worst <= 0.3, "worst LED {worst:.3} mm off");
    }

    #[test]
    fn ring_positions_triangulate_within_0_3_mm() {
        let (balls, calibration, worst) = triangulated(&[crate::sim::elevations::HIGH_RING], false);
        let places = BALL_PLACES;
        assert!(worst <= 0.3, "worst LED {worst:.3} mm off");
        for (centre, place) in calibration.ball_centres_mm.iter().zip(places) {
            assert!(
                (centre[0] - place[0]).hypot(centre[1] - place[1]) < 0.01,
                "{centre:?}"
            );
        }

        // Two captures at one place: the rays are parallel and the distance undetermined.
        let same = [balls[0].clone(), balls[0].clone()];
        let e = calibrate_ring(&same, 640, 480, 0.015, 3.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("parallel"), "{e}");
        // A wrong ball diameter or pixel size is caught by the silhouette.
        let e = calibrate_ring(&balls, 640, 480, 0.015, 4.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ball at") && e.contains("not the stated 4 mm"),
            "{e}"
        );
        let e = calibrate_ring(&balls[..1], 640, 480, 0.015, 3.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("2 or more places"), "{e}");
    }

    fn uw() -> PathBuf {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/uw-psm");
        assert!(
            dir.join("chrome/chrome.mask.png").is_file()
                && dir.join("gray/gray.mask.png").is_file(),
            "UW photometric-stereo data not found at {} (see ARCHITECTURE.md: Test data)",
            dir.display()
        );
        dir
    }

    fn mask_of(path: &Path) -> (usize, usize, Vec<u8>) {
        let (w, h, grey) = read_grey(path).unwrap();
        (
            w,
            h,
            grey.iter().map(|v| (v * 255.0).round() as u8).collect(),
        )
    }

    /// Mean angular error (degrees) of a least-squares solve of the grey ball under `directions`,
    /// against the sphere normals of its mask's circle, inside 85 % of the radius.
    fn grey_ball_error(dir: &Path, directions: &[[f64; 3]]) -> f64 {
        let (w, h, mask) = mask_of(&dir.join("gray/gray.mask.png"));
        let circle = fit_circle(Silhouette::Mask(&mask), w, h).unwrap();
        let images: Vec<String> = (0..12).map(|k| format!("gray.{k}.png")).collect();
        let frames = images
            .iter()
            .map(|name| crate::capture::Frame::read(&dir.join("gray").join(name)).unwrap())
            .collect();
        let fields = ManifestFields {
            pixel_size_mm: 1.0,
            encoding: Encoding::Linear,
            lights: LightModel::Distant {
                directions: directions.iter().map(|&d| d.into()).collect(),
            },
            images,
            dark: None,
            flat_field: None,
        };
        let manifest = Manifest::new(dir, fields).unwrap();
        let capture = Capture::new(manifest, frames, None).unwrap();
        let solution = crate::solve::least_squares(&capture);
        let (mut sum, mut count) = (0.0, 0usize);
        for row in 0..h {
            for col in 0..w {
                let nx = (col as f64 + 0.5 - circle.centre_px[0]) / circle.radius_px;
                let ny = -(row as f64 + 0.5 - circle.centre_px[1]) / circle.radius_px;
                if nx.hypot(ny) >= 0.85 {
                    continue;
                }
                let truth = Vector3::new(nx, ny, (1.0 - nx * nx - ny * ny).sqrt());
                let n = solution.normals.get(col, row);
                let n = Vector3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2]));
                sum += angle_deg(&n, &truth);
                count += 1;
            }
        }
        sum / count as f64
    }

    #[test]
    #[ignore = "needs ../shared (see ARCHITECTURE.md: Test data)"]
    fn calibrate_uw_chrome_ball() {
        let dir = uw();
        let (w, h, mask) = mask_of(&dir.join("chrome/chrome.mask.png"));
        let images: Vec<(String, Vec<f32>)> = (0..12)
            .map(|k| {
                let name = format!("chrome.{k}.png");
                let (iw, ih, grey) = read_grey(&dir.join("chrome").join(&name)).unwrap();
                assert_eq!((iw, ih), (w, h));
                (name, grey)
            })
            .collect();
        let calibration = calibrate_lights(&images, w, h, Some(&mask)).unwrap();
        eprintln!("chrome ball: {:?}", calibration.circle);
        let published: Vec<[f64; 3]> = std::fs::read_to_string(dir.join("lights/lights.txt"))
            .unwrap()
            .lines()
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
        assert_eq!(published.len(), 12);
        let mut total = 0.0;
        for (k, truth) in published.iter().enumerate() {
            let d = angle_deg(
                &Vector3::from(calibration.directions[k]),
                &Vector3::from(*truth),
            );
            eprintln!(
                "light {k}: highlight ({:.2}, {:.2}) px, confidence {:.2}, {d:.2}° from published",
                calibration.highlights_px[k][0],
                calibration.highlights_px[k][1],
                calibration.confidence[k]
            );
            total += d;
        }
        let mean = total / 12.0;
        eprintln!("mean difference from the published directions: {mean:.2}°");
        assert!(mean < 5.0, "{mean:.2}°");

        let ours = grey_ball_error(&dir, &calibration.directions);
        let theirs = grey_ball_error(&dir, &published);
        eprintln!("grey ball mean normal error: {ours:.2}° calibrated, {theirs:.2}° published");
        assert!(
            (theirs - 4.6).abs() < 0.2,
            "evaluation off: {theirs:.2}° with published lights"
        );
        assert!(ours <= 4.7, "{ours:.2}° with the calibrated lights");
    }
}
