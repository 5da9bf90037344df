//! Near-field LED positions from chrome balls of known diameter resting on the sample plane.
//!
//! With the LEDs ~20 mm from the sample, each LED's direction changes across the field, so a
//! direction per LED is not enough. A ball of diameter D photographed at two or more places in
//! the field gives per LED one reflected ray per place: from the highlight's point on the sphere
//! `P = C + (D/2)·n` (centre `C` at height D/2 above the plane, in mm from the pixel size) along
//! `l = 2(n·v)n − v`. The LED is the least-squares intersection of its rays, the point `X`
//! minimising `Σᵢ |(I − lᵢlᵢᵀ)(X − Pᵢ)|²`, i.e. `(Σᵢ Aᵢ) X = Σᵢ Aᵢ Pᵢ` with `Aᵢ = I − lᵢlᵢᵀ`.

use nalgebra::{Matrix3, Vector3};

use crate::calibrate::{LightCalibration, CALIBRATION_FORMAT};
use crate::capture::manifest::lights_json;
use crate::error::{Error, Result};
use crate::heightfield::check_pixel_size_mm;
use crate::lights::LightModel;

/// Smallest eigenvalue of `Σ Aᵢ` (in units of rays) below which an LED's rays count as parallel.
const MIN_RAY_SPREAD: f64 = 1e-4;
/// How far the silhouette radius may differ from the stated ball diameter (relative).
const BALL_SIZE_TOLERANCE: f64 = 0.1;

/// The result of [`calibrate_ring`].
#[derive(Debug, Clone, PartialEq)]
pub struct RingCalibration {
    /// LED positions in mm (x, y in the sample plane from the optical axis, z above it).
    pub positions_mm: Vec<[f64; 3]>,
    /// Per LED, the RMS distance of the position from its reflected rays, mm.
    pub ray_rms_mm: Vec<f64>,
    /// Per LED, the largest angle between two of its rays, degrees: the wider, the better the
    /// distance to the LED is determined.
    pub ray_spread_deg: Vec<f64>,
    /// Per ball capture, the ball's centre in mm.
    pub ball_centres_mm: Vec<[f64; 3]>,
}

/// Triangulates each LED from chrome-ball calibrations of the same LEDs (image k of every
/// capture lit by LED k) with the ball at different places: `balls` holds a name for messages
/// (the capture folder) and the [`LightCalibration`] of each; the images are `width × height`
/// pixels of `pixel_size_mm`; the ball's diameter is `ball_diameter_mm`. See the module doc.
///
/// Errors: fewer than 2 captures; captures with different numbers of images; a silhouette more
/// than 10 % off the stated diameter (wrong pixel size or ball); rays of an LED that are
/// (nearly) parallel (balls too close together); an LED found below the sample plane.
pub fn calibrate_ring(
    balls: &[(String, LightCalibration)],
    width: usize,
    height: usize,
    pixel_size_mm: f64,
    ball_diameter_mm: f64,
) -> Result<RingCalibration> {
    if balls.len() < 2 {
        return Err(Error::parameter(
            "chrome-ball captures",
            format!(
                "{} given: triangulating the LEDs needs the ball at 2 or more places in the field",
                balls.len()
            ),
        ));
    }
    check_pixel_size_mm(pixel_size_mm)?;
    if !(ball_diameter_mm.is_finite() && ball_diameter_mm > 0.0) {
        return Err(Error::parameter(
            "ball diameter",
            format!("{ball_diameter_mm} mm: must be positive"),
        ));
    }
    let leds = balls[0].1.directions.len();
    let radius_mm = 0.5 * ball_diameter_mm;
    let mut rays: Vec<Vec<(Vector3<f64>, Vector3<f64>)>> = vec![Vec::new(); leds];
    let mut ball_centres_mm = Vec::with_capacity(balls.len());
    for (name, ball) in balls {
        if ball.directions.len() != leds {
            return Err(Error::parameter(
                "chrome-ball captures",
                format!(
                    "{name} has {} images, but {} has {leds}: every capture needs one image per LED",
                    ball.directions.len(),
                    balls[0].0
                ),
            ));
        }
        let circle = ball.circle;
        let seen_mm = circle.radius_px * pixel_size_mm;
        if (seen_mm / radius_mm - 1.0).abs() > BALL_SIZE_TOLERANCE {
            return Err(Error::parameter(
                "ball diameter",
                format!(
                    "{name}: the ball's silhouette is {:.3} mm across ({:.1} px at {pixel_size_mm} mm/px), not the stated {ball_diameter_mm} mm: check the pixel size and the ball",
                    2.0 * seen_mm,
                    2.0 * circle.radius_px
                ),
            ));
        }
        let centre = Vector3::new(
            (circle.centre_px[0] - 0.5 * width as f64) * pixel_size_mm,
            (0.5 * height as f64 - circle.centre_px[1]) * pixel_size_mm,
            radius_mm,
        );
        ball_centres_mm.push([centre.x, centre.y, centre.z]);
        for (k, direction) in ball.directions.iter().enumerate() {
            let light = Vector3::from(*direction);
            // The sphere normal at the highlight bisects the view and light directions.
            let normal = (light + Vector3::z()).normalize();
            rays[k].push((centre + radius_mm * normal, light));
        }
    }
    let mut calibration = RingCalibration {
        positions_mm: Vec::with_capacity(leds),
        ray_rms_mm: Vec::with_capacity(leds),
        ray_spread_deg: Vec::with_capacity(leds),
        ball_centres_mm,
    };
    for (k, rays) in rays.iter().enumerate() {
        let mut normal_matrix = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for (point, direction) in rays {
            let a = Matrix3::identity() - direction * direction.transpose();
            normal_matrix += a;
            rhs += a * point;
        }
        let smallest = normal_matrix
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let spread = rays
            .iter()
            .flat_map(|(_, a)| rays.iter().map(move |(_, b)| a.angle(b)))
            .fold(0.0, f64::max)
            .to_degrees();
        let position = normal_matrix
            .try_inverse()
            .filter(|_| smallest > MIN_RAY_SPREAD * rays.len() as f64)
            .map(|inverse| inverse * rhs)
            .ok_or_else(|| {
                Error::parameter(
                    "chrome-ball captures",
                    format!(
                        "LED {k} (image {k}): its reflections in the balls are parallel within {spread:.2}°, so its distance is undetermined; place the ball farther apart (e.g. in opposite corners of the field)"
                    ),
                )
            })?;
        if position.z <= 0.0 {
            return Err(Error::parameter(
                "chrome-ball captures",
                format!(
                    "LED {k} (image {k}) triangulates below the sample plane ({:.2} mm): are the images in the same LED order in every capture?",
                    position.z
                ),
            ));
        }
        let rms = (rays
            .iter()
            .map(|(point, direction)| {
                let offset = position - point;
                (offset - offset.dot(direction) * direction).norm_squared()
            })
            .sum::<f64>()
            / rays.len() as f64)
            .sqrt();
        calibration
            .positions_mm
            .push([position.x, position.y, position.z]);
        calibration.ray_rms_mm.push(rms);
        calibration.ray_spread_deg.push(spread);
    }
    Ok(calibration)
}

impl RingCalibration {
    /// The LEDs as calibrated point lights of nominal intensity (a highlight says nothing of
    /// brightness; the flat field carries it).
    pub fn light_model(&self) -> LightModel {
        LightModel::Points {
            positions_mm: self.positions_mm.iter().map(|&p| p.into()).collect(),
            intensities: vec![1.0; self.positions_mm.len()],
        }
    }

    /// `calibration.json` of a ring calibration: `point_lights` ready for `capture.json`, and
    /// per LED and per ball what they rest on.
    pub fn to_json(
        &self,
        images: &[String],
        balls: &[LightCalibration],
        masks: &[Option<std::path::PathBuf>],
    ) -> serde_json::Value {
        let (_, point_lights) = lights_json(&self.light_model(), images);
        let per_led: Vec<serde_json::Value> = images
            .iter()
            .zip(&self.ray_rms_mm)
            .zip(&self.ray_spread_deg)
            .map(|((image, rms), spread)| {
                serde_json::json!({"image": image, "ray_rms_mm": rms, "ray_spread_deg": spread})
            })
            .collect();
        let per_ball: Vec<serde_json::Value> = balls
            .iter()
            .zip(&self.ball_centres_mm)
            .zip(masks)
            .map(|((ball, centre), mask)| {
                serde_json::json!({
                    "centre_mm": centre,
                    "silhouette": mask.as_ref().map_or_else(
                        || "from the images".to_string(),
                        |m| m.display().to_string()
                    ),
                    "circle": {"centre_px": ball.circle.centre_px, "radius_px": ball.circle.radius_px},
                    "highlights_px": ball.highlights_px,
                })
            })
            .collect();
        serde_json::json!({
            "format": CALIBRATION_FORMAT,
            "method": "chrome balls on the sample plane, orthographic, least-squares intersection of reflected rays",
            "point_lights": point_lights,
            "leds": per_led,
            "balls": per_ball,
        })
    }
}
