//! Simulation, kept apart from the production layers: known surfaces, rendered captures and
//! simulated devices, for tests, samples, benchmarks and `scan --simulate`.
//!
//! Four analytic micro-textures ([`surfaces`]) give heights with exact gradients;
//! [`sample_surface`] evaluates one at the pixel centres as a [`crate::texture::Texture`] (the
//! ground truth); [`render`] lights it with the models the solver assumes plus effects it does
//! not model; [`write_capture`] writes a capture folder of the [`crate::capture`] contract. The
//! simulated LED ring ([`ring`]) speaks the real protocol on a pseudo-terminal and the simulated
//! camera ([`camera`]) renders under whichever LEDs it has on, so the real driver and scan code
//! run against them. Everything is deterministic in its seeds ([`crate::rng`]).

pub mod artefacts;
pub mod camera;
mod capture_folder;
pub mod elevations;
pub mod gloss_grid;
pub mod glossy;
pub mod imperfections;
pub mod microfacet;
pub mod relighting;
pub mod render;
pub mod ring;
pub mod surfaces;

pub use crate::rng::Rng;
pub use capture_folder::{
    jittered_rings, led_image_name, ring_like_distant_directions, write_capture, CaptureSpec,
    DARK_FILE, GROUND_TRUTH_DIR,
};
pub use imperfections::LedResponse;
pub use render::{
    render, render_chrome_ball, render_dark, ChromeBall, RenderOptions, Specular,
    DISTANT_LIGHT_RADIUS_DEG, LED_RADIUS_MM,
};
pub use surfaces::{sample_analytic, sample_surface, AnalyticSurface, Dent, Surface};

#[cfg(test)]
mod tests {
    use std::fs;

    use nalgebra::Vector3;

    use super::*;
    use crate::capture::{self, Capture};
    use crate::color::Encoding;
    use crate::error::Error;
    use crate::formats::maps::{self, BitDepth};
    use crate::grid::Grid;
    use crate::heightfield::HeightField;
    use crate::lights::{LightModel, Ring};
    use crate::sim::surfaces::GRAIN_CELL_MM;
    use crate::texture::{Provenance, Texture};

    fn field_points(count: usize, seed: u64) -> Vec<(f64, f64)> {
        let mut rng = Rng::new(seed);
        (0..count)
            .map(|_| (rng.uniform(-5.0, 5.0), rng.uniform(-4.0, 4.0)))
            .collect()
    }

    #[test]
    fn analytic_gradients_match_finite_differences() {
        let step = 1e-5;
        for surface in Surface::ALL {
            let analytic = AnalyticSurface::new(surface, 11);
            let mut worst: f64 = 0.0;
            for (x, y) in field_points(4000, 3) {
                let (_, [hx, hy]) = analytic.height_gradient(x, y);
                let fx =
                    (analytic.height(x + step, y) - analytic.height(x - step, y)) / (2.0 * step);
                let fy =
                    (analytic.height(x, y + step) - analytic.height(x, y - step)) / (2.0 * step);
                worst = worst.max((fx - hx).abs()).max((fy - hy).abs());
            }
            assert!(worst < 1e-6, "{surface}: gradient off by {worst:e}");
        }
    }

    #[test]
    fn a_moved_dented_surface_has_exact_gradients_and_is_the_original_moved() {
        let step = 1e-5;
        let dent = Dent {
            centre_mm: [0.4, -0.3],
            radius_mm: 0.6,
            depth_mm: 0.002,
        };
        let plain = AnalyticSurface::new(Surface::Sandpaper, 3);
        let changed = plain.clone().moved([0.05, -0.027]).with_dent(dent).unwrap();
        for (x, y) in field_points(2000, 5) {
            let (_, [hx, hy]) = changed.height_gradient(x, y);
            let fx = (changed.height(x + step, y) - changed.height(x - step, y)) / (2.0 * step);
            let fy = (changed.height(x, y + step) - changed.height(x, y - step)) / (2.0 * step);
            assert!(
                (fx - hx).abs() < 1e-6 && (fy - hy).abs() < 1e-6,
                "({x}, {y})"
            );
            // Away from the dent, the moved surface at p is the original at p − offset.
            let (u, v) = (x - 0.05, y + 0.027);
            if (u - 0.4).hypot(v + 0.3) > 0.6 {
                assert_eq!(changed.height(x, y), plain.height(u, v));
                assert_eq!(changed.albedo(x, y), plain.albedo(u, v));
            }
        }
        // At the centre of the dent: the full depth below the original.
        let centre = (0.45, -0.327);
        let below = plain.height(0.4, -0.3) - changed.height(centre.0, centre.1);
        assert!((below - 0.002).abs() < 1e-12, "{below}");
        let bad = Dent {
            radius_mm: 0.0,
            ..dent
        };
        assert!(plain.with_dent(bad).is_err());
    }

    #[test]
    fn a_turned_surface_is_the_original_under_the_inverse_turn_with_exact_gradients() {
        let step = 1e-5;
        let plain = AnalyticSurface::new(Surface::Jacquard, 4);
        let turned = plain.clone().moved([0.1, 0.0]).turned(90.0);
        for (x, y) in field_points(1000, 6) {
            // Moved by +0.1 mm along x, then turned a quarter: the point at (x, y) was at
            // R⁻¹(x, y) = (y, −x) before the turn, and at (y − 0.1, −x) before the move.
            let (u, v) = (y - 0.1, -x);
            assert!((turned.height(x, y) - plain.height(u, v)).abs() < 1e-12);
            let (a, b) = (turned.albedo(x, y), plain.albedo(u, v));
            assert!(
                (0..3).all(|c| (a[c] - b[c]).abs() < 1e-12),
                "{a:?} vs {b:?}"
            );
            let (_, [hx, hy]) = turned.height_gradient(x, y);
            let fx = (turned.height(x + step, y) - turned.height(x - step, y)) / (2.0 * step);
            let fy = (turned.height(x, y + step) - turned.height(x, y - step)) / (2.0 * step);
            assert!(
                (fx - hx).abs() < 1e-6 && (fy - hy).abs() < 1e-6,
                "({x}, {y})"
            );
        }
    }

    #[test]
    fn scales_are_those_of_micro_texture() {
        for surface in Surface::TEXTURES {
            let sample = sample_surface(surface, 640, 480, 0.015, 5).unwrap();
            let (low, high) = sample.height_field().range_mm();
            let relief = (high - low) as f64;
            assert!(
                (0.02..=0.2).contains(&relief),
                "{surface}: relief {relief} mm"
            );
            let steepest = sample
                .normals()
                .as_slice()
                .iter()
                .map(|n| n[2])
                .fold(1.0, f32::min);
            assert!(steepest > 0.5, "{surface}: normal z down to {steepest}");
            for a in sample.albedo().as_slice() {
                assert!(
                    a.iter().all(|c| (0.0..=1.0).contains(c)),
                    "{surface}: albedo {a:?}"
                );
            }
        }
    }

    #[test]
    fn surfaces_are_deterministic_in_the_seed() {
        for surface in Surface::TEXTURES {
            let a = sample_surface(surface, 64, 48, 0.015, 9).unwrap();
            assert_eq!(
                a,
                sample_surface(surface, 64, 48, 0.015, 9).unwrap(),
                "{surface}"
            );
            assert_ne!(
                a.height_field(),
                sample_surface(surface, 64, 48, 0.015, 10)
                    .unwrap()
                    .height_field(),
                "{surface}"
            );
        }
        let sample = sample_surface(Surface::Twill, 32, 24, 0.015, 1).unwrap();
        let lights = LightModel::Distant {
            directions: vec![Vector3::z()],
        };
        let options = RenderOptions {
            noise_sigma: 0.01,
            seed: 4,
            ..RenderOptions::default()
        };
        assert_eq!(
            render(&sample, &lights, &options),
            render(&sample, &lights, &options)
        );
    }

    #[test]
    fn names_round_trip() {
        for surface in Surface::ALL {
            assert_eq!(surface.as_str().parse::<Surface>().unwrap(), surface);
        }
        assert!("felt".parse::<Surface>().is_err());
    }

    type Transform = fn(f64, f64) -> (f64, f64);

    /// RMS of `h(p) − h(transform(p))` relative to the RMS relief.
    fn asymmetry(analytic: &AnalyticSurface, transform: impl Fn(f64, f64) -> (f64, f64)) -> f64 {
        let points = field_points(3000, 8);
        let heights: Vec<f64> = points.iter().map(|&(x, y)| analytic.height(x, y)).collect();
        let mean = heights.iter().sum::<f64>() / heights.len() as f64;
        let spread = heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>();
        let difference: f64 = points
            .iter()
            .zip(&heights)
            .map(|(&(x, y), h)| {
                let (u, v) = transform(x, y);
                (h - analytic.height(u, v)).powi(2)
            })
            .sum();
        (difference / spread).sqrt()
    }

    #[test]
    fn sandpaper_has_no_symmetry_or_period() {
        let sandpaper = AnalyticSurface::new(Surface::Sandpaper, 2);
        let transforms: [(&str, Transform); 6] = [
            ("point", |x, y| (-x, -y)),
            ("mirror x", |x, y| (-x, y)),
            ("mirror y", |x, y| (x, -y)),
            ("transpose", |x, y| (y, x)),
            ("shift 1 cell", |x, y| (x + GRAIN_CELL_MM, y)),
            ("shift 4 cells", |x, y| (x, y + 4.0 * GRAIN_CELL_MM)),
        ];
        for (name, transform) in transforms {
            let a = asymmetry(&sandpaper, transform);
            assert!(a > 0.8, "sandpaper is nearly invariant under {name}: {a}");
        }
        let fdm = AnalyticSurface::new(Surface::FdmLayers, 2);
        assert!(asymmetry(&fdm, |x, y| (-x, -y)) > 0.5);
        assert!(asymmetry(&fdm, |x, y| (-x, y)) > 0.5);
    }

    #[test]
    fn distant_lambertian_pixels_are_albedo_times_cosine() {
        let sample = sample_surface(Surface::Jacquard, 80, 60, 0.015, 3).unwrap();
        let l = Vector3::new(0.3, -0.2, 0.9).normalize();
        let images = render(
            &sample,
            &LightModel::Distant {
                directions: vec![l],
            },
            &RenderOptions::default(),
        );
        for ((pixel, n), albedo) in images[0]
            .as_slice()
            .iter()
            .zip(sample.normals().as_slice())
            .zip(sample.albedo().as_slice())
        {
            let cosine = Vector3::from(n.map(|c| c as f64)).dot(&l).max(0.0);
            for c in 0..3 {
                assert!((pixel[c] as f64 - albedo[c] as f64 * cosine).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn flat_level_sample_under_a_ring_renders_albedo_times_irradiance_z() {
        let ring = Ring {
            count: 8,
            radius_mm: 10.25,
            height_mm: 20.0,
            first_azimuth_deg: 10.0,
        };
        // A flat, level, grey sample renders exactly ρ·s_z.
        let (w, h) = (40, 30);
        let flat = Texture::new(
            HeightField::square(Grid::filled(w, h, 0.0), 0.015),
            Grid::filled(w, h, [0.0, 0.0, 1.0]),
            Grid::filled(w, h, [0.5; 3]),
            Provenance::new("test"),
        )
        .unwrap();
        let model = LightModel::Ring(ring);
        let images = render(&flat, &model, &RenderOptions::default());
        let plane = flat.plane();
        for (k, image) in images.iter().enumerate() {
            for (col, row) in [(0, 0), (w - 1, 7), (20, h - 1)] {
                let (x, y) = plane.position_mm(col, row);
                let expected = 0.5 * model.irradiance(k, x, y).z;
                assert!((image.get(col, row)[0] as f64 - expected).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn shadows_and_highlights_change_only_what_they_should() {
        let sample = sample_surface(Surface::Sandpaper, 120, 90, 0.015, 4).unwrap();
        let low = LightModel::Distant {
            directions: vec![Vector3::new(1.0, 0.3, 0.2).normalize()],
        };
        let plain = render(&sample, &low, &RenderOptions::default());
        let options = RenderOptions {
            cast_shadows: true,
            ..RenderOptions::default()
        };
        let shadowed = render(&sample, &low, &options);
        let (mut dark, mut changed_lit) = (0, 0);
        for (p, s) in plain[0].as_slice().iter().zip(shadowed[0].as_slice()) {
            if s[0] == 0.0 && p[0] > 0.0 {
                dark += 1;
            } else if s != p {
                changed_lit += 1;
            }
        }
        assert!(dark > 50, "only {dark} pixels in cast shadow");
        assert_eq!(changed_lit, 0);
        // Overhead light casts nothing.
        let top = LightModel::Distant {
            directions: vec![Vector3::z()],
        };
        assert_eq!(
            render(&sample, &top, &options),
            render(&sample, &top, &RenderOptions::default())
        );
        // Specular only adds, most where n is near the half vector.
        let shiny = RenderOptions {
            specular: Some(Specular {
                strength: 0.5,
                shininess: 40.0,
            }),
            ..RenderOptions::default()
        };
        let glossy = render(&sample, &top, &shiny);
        let matte = render(&sample, &top, &RenderOptions::default());
        for ((g, m), n) in glossy[0]
            .as_slice()
            .iter()
            .zip(matte[0].as_slice())
            .zip(sample.normals().as_slice())
        {
            let expected = 0.5 * (n[2] as f64).powf(40.0); // ĥ = z for an overhead light
            assert!((g[1] as f64 - m[1] as f64 - expected).abs() < 1e-6);
        }
    }

    #[test]
    fn dark_frame_is_ambient_plus_noise() {
        let sample = sample_surface(Surface::FdmLayers, 200, 150, 0.015, 1).unwrap();
        let options = RenderOptions {
            ambient: 0.05,
            noise_sigma: 0.01,
            seed: 3,
            ..RenderOptions::default()
        };
        let dark = render_dark(&sample, &options);
        let values: Vec<f64> = dark
            .as_slice()
            .iter()
            .flatten()
            .map(|&v| v as f64)
            .collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let sd =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        assert!(
            (mean - 0.05).abs() < 3e-4 && (sd - 0.01).abs() < 3e-4,
            "{mean} ± {sd}"
        );
    }

    fn small_spec() -> CaptureSpec {
        CaptureSpec {
            width: 96,
            height: 72,
            ..CaptureSpec::default()
        }
    }

    #[test]
    fn written_ring_capture_opens_with_its_ground_truth() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("twill");
        let spec = small_spec();
        let sample = write_capture(&spec, &out, false).unwrap();
        let capture = Capture::open(&out).unwrap();
        assert_eq!((capture.width(), capture.height()), (96, 72));
        assert_eq!(capture.manifest().lights.clone(), spec.lights.clone());
        assert_eq!(capture.manifest().pixel_size_mm, 0.015);
        assert!(capture.dark().is_none() && capture.warnings().is_empty());

        // Decoded intensities match the render within 8-bit sRGB quantisation and the noise.
        let clean = RenderOptions::default();
        let rendered = render(&sample, &spec.lights.clone(), &clean);
        let row = capture.linear_row_rgb(36);
        for (k, image) in rendered.iter().enumerate() {
            for col in 0..96 {
                let (got, want) = (row[k * 96 + col], image.get(col, 36));
                for c in 0..3 {
                    assert!(
                        (got[c] - want[c]).abs() < 0.012,
                        "led {k} col {col}: {got:?} vs {want:?}"
                    );
                }
            }
        }

        let truth = out.join(GROUND_TRUTH_DIR);
        assert_eq!(
            maps::read_tiff_grid(&truth.join("height.tiff")).unwrap(),
            sample.height_field().heights_mm
        );
        assert_eq!(
            maps::read_tiff_rgb_grid(&truth.join("normals.tiff")).unwrap(),
            *sample.normals()
        );
        assert_eq!(
            maps::read_tiff_rgb_grid(&truth.join("albedo.tiff")).unwrap(),
            *sample.albedo()
        );
        let hidden: Vec<_> = fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(hidden.is_empty(), "left behind: {hidden:?}");

        let again = write_capture(&spec, &out, false);
        assert!(
            matches!(again, Err(Error::OutputExists { .. })),
            "{again:?}"
        );
        let other = CaptureSpec {
            surface: Surface::Sandpaper,
            ..small_spec()
        };
        let replaced = write_capture(&other, &out, true).unwrap();
        assert_eq!(
            maps::read_tiff_grid(&truth.join("height.tiff")).unwrap(),
            replaced.height_field().heights_mm
        );
        assert_eq!(fs::read_dir(&out).unwrap().count(), 8 + 2);
    }

    #[test]
    fn written_distant_capture_has_dark_frame_and_16_bit_linear_images() {
        let dir = tempfile::tempdir().unwrap();
        let spec = CaptureSpec {
            surface: Surface::Jacquard,
            lights: LightModel::Distant {
                directions: ring_like_distant_directions(6, 50.0),
            },
            render: RenderOptions {
                ambient: 0.02,
                ..RenderOptions::default()
            },
            encoding: Encoding::Linear,
            bit_depth: BitDepth::Sixteen,
            dark_frame: true,
            ..small_spec()
        };
        let sample = write_capture(&spec, dir.path(), false).unwrap();
        let capture = Capture::open(dir.path()).unwrap();
        let LightModel::Distant { directions } = capture.manifest().lights.clone() else {
            panic!("expected distant lights");
        };
        let LightModel::Distant { directions: sent } = spec.lights.clone() else {
            unreachable!()
        };
        assert_eq!(directions.len(), 6);
        for (got, want) in directions.iter().zip(&sent) {
            assert!((got - want).norm() < 1e-12);
        }
        assert!(matches!(
            capture.frames()[0].samples,
            capture::Samples::U16(_)
        ));
        // Ambient cancels against the dark frame, leaving the Lambertian term.
        let row = capture.linear_row_rgb(10);
        let clean = render(&sample, &spec.lights.clone(), &RenderOptions::default());
        for (k, image) in clean.iter().enumerate() {
            for col in 0..96 {
                let (got, want) = (row[k * 96 + col][2], image.get(col, 10)[2]);
                assert!((got - want).abs() < 2e-5, "{got} vs {want}");
            }
        }
    }
}
