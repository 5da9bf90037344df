//! Robust photometric stereo against independent truth: DiLiGenT's measured normals, the
//! RobustPhotometricStereo bunny's rendered normals (both from `../shared/`: those tests are
//! `#[ignore]`d, run by CI with `-- --ignored`), and synthetic ring captures with cast shadows and highlights.

use std::path::PathBuf;

use microtexture::color::{luminance, Encoding};
use microtexture::formats::maps::BitDepth;
use microtexture::formats::maps::{read_tiff_grid, read_tiff_rgb_grid};
use microtexture::heightfield::HeightField;
use microtexture::integrate::Integration;
use microtexture::lights::{LightModel, Ring};
use microtexture::pipeline::{reconstruct, ReconstructOptions};
use microtexture::progress::NoProgress;
use microtexture::reference::{evaluate, load_bunny, load_diligent, Measurement};
use microtexture::sim::{self, glossy, CaptureSpec, RenderOptions, Specular, Surface};
use microtexture::solve::SharedLobe;
use microtexture::solve::{PixelModel, Solver};
use microtexture::Capture;
use microtexture_e2e::{height_error_after_plane, mean_angular_error_deg, shared_data};

fn diligent(object: &str) -> PathBuf {
    shared_data()
        .expect("../shared/ with DiLiGenT (see README: Test data)")
        .join("data/diligent")
        .join(object)
}

fn error_of(measurements: &[Measurement], lights: usize, solver: Solver) -> f64 {
    measurements
        .iter()
        .find(|m| m.lights == lights && m.solver == solver)
        .expect("measured")
        .mean_angular_error_deg
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn diligent_ball_least_squares_is_as_published_and_robust_beats_shi_et_al() {
    let dir = diligent("ball");
    let measurements = evaluate(&load_diligent(&dir).unwrap(), 8, 1).unwrap();
    eprintln!("{measurements:#?}");
    let (ls, robust) = (
        error_of(&measurements, 96, Solver::least_squares()),
        error_of(&measurements, 96, Solver::named("robust").unwrap()),
    );
    assert!(
        (ls - 4.10).abs() <= 0.15,
        "least squares {ls:.3}° vs published 4.10°"
    );
    assert!(
        robust <= 0.7 * ls,
        "robust {robust:.3}° vs least squares {ls:.3}°"
    );
    // Shi et al. 2014's 1.74° (the glossy-materials target: + 0.3°); measured 0.94° with the shading
    // offset, 1.97° before it (2.03° before the highlight-tail rejection).
    assert!(robust <= 1.74, "robust {robust:.3}°");
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn diligent_cat_least_squares_is_as_published_and_robust_beats_shi_et_al() {
    let dir = diligent("cat");
    let measurements = evaluate(&load_diligent(&dir).unwrap(), 8, 1).unwrap();
    eprintln!("{measurements:#?}");
    let (ls, robust) = (
        error_of(&measurements, 96, Solver::least_squares()),
        error_of(&measurements, 96, Solver::named("robust").unwrap()),
    );
    assert!(
        (ls - 8.41).abs() <= 0.15,
        "least squares {ls:.3}° vs published 8.41°"
    );
    assert!(robust < ls, "robust {robust:.3}° vs least squares {ls:.3}°");
    // Shi et al. 2014's 6.12° (the glossy-materials target: + 0.3°); measured 5.84° with the shading
    // offset, 6.39° before it (6.62° before the highlight-tail rejection).
    assert!(robust <= 6.12, "robust {robust:.3}°");
}

/// The bunny variant `name` unpacked into a temporary folder (the tarballs stay in
/// `../shared/`), with the folder holding lights, ground truth and mask.
fn bunny(name: &str) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let data = shared_data()
        .expect("../shared/ with the bunny (see README: Test data)")
        .join("data/bunny");
    let unpacked = tempfile::tempdir().unwrap();
    let status = std::process::Command::new("tar")
        .arg("-xzf")
        .arg(data.join(format!("{name}.tar.gz")))
        .arg("-C")
        .arg(unpacked.path())
        .status();
    assert!(
        status.is_ok_and(|s| s.success()),
        "cannot unpack {name}.tar.gz with tar"
    );
    let images = unpacked.path().join(name);
    (unpacked, images, data)
}

fn bunny_errors(name: &str) -> (f64, f64) {
    let (_unpacked, images, data) = bunny(name);
    let measurements = evaluate(&load_bunny(&images, &data).unwrap(), 0, 1).unwrap();
    eprintln!("{measurements:#?}");
    let lights = measurements[0].lights;
    (
        error_of(&measurements, lights, Solver::least_squares()),
        error_of(&measurements, lights, Solver::named("robust").unwrap()),
    )
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn bunny_with_cast_shadows_robust_is_within_3_degrees() {
    let (ls, robust) = bunny_errors("bunny_lambert");
    // The RobustPhotometricStereo repository's own least squares gives 4.16° here; robust
    // measured 0.16° with the shading offset, 2.86° before it.
    assert!((ls - 4.16).abs() < 0.3, "least squares {ls:.3}°");
    assert!(robust <= 1.0, "robust {robust:.3}°");
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn bunny_with_highlights_robust_is_within_3_degrees() {
    let (ls, robust) = bunny_errors("bunny_specular");
    // Least squares: 18.47° with that repository's solver. Robust measured 0.28° with the
    // shading offset, 3.73° before it.
    assert!((ls - 18.47).abs() < 0.5, "least squares {ls:.3}°");
    assert!(robust <= 1.0, "robust {robust:.3}°");
}

/// Renders `surface` under `lights` with cast shadows and highlights (16-bit linear, sensor
/// noise) and reconstructs it with least squares + Poisson and with the robust solver +
/// confidence-weighted Poisson: `[(normal error °, height RMSE mm); 2]` against the render's
/// ground truth, and the robust solve's mean kept count.
fn shadowed_and_glossy(surface: Surface, lights: LightModel) -> ([(f64, f64); 2], f64) {
    shadowed_with(
        surface,
        lights,
        Some(Specular {
            strength: 0.4,
            shininess: 80.0,
        }),
    )
}

/// [`shadowed_and_glossy`] with the highlight `specular` (none: the same capture rendered matte).
fn shadowed_with(
    surface: Surface,
    lights: LightModel,
    specular: Option<Specular>,
) -> ([(f64, f64); 2], f64) {
    let spec = CaptureSpec {
        surface,
        surface_seed: 5,
        width: 320,
        height: 240,
        lights,
        render: RenderOptions {
            cast_shadows: true,
            specular,
            noise_sigma: 0.002,
            ..CaptureSpec::default().render
        },
        encoding: Encoding::Linear,
        bit_depth: BitDepth::Sixteen,
        ..CaptureSpec::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let capture_dir = dir.path().join("capture");
    sim::write_capture(&spec, &capture_dir, false).unwrap();
    let capture = Capture::open(&capture_dir).unwrap();
    let gt = capture_dir.join("ground_truth");
    let true_normals = read_tiff_rgb_grid(&gt.join("normals.tiff")).unwrap();
    let true_height = HeightField::square(
        read_tiff_grid(&gt.join("height.tiff")).unwrap(),
        spec.pixel_size_mm,
    );
    let mut kept = 0.0;
    let errors = [
        (Solver::least_squares(), Integration::Poisson),
        (
            Solver::named("robust").unwrap(),
            Integration::WeightedPoisson,
        ),
    ]
    .map(|(solver, integration)| {
        let options = ReconstructOptions {
            solver,
            integration,
            ..Default::default()
        };
        let result = reconstruct(&capture, &options, &mut NoProgress).unwrap();
        let kept_counts = result.diagnostics.kept.as_slice();
        kept = kept_counts.iter().map(|&k| k as f64).sum::<f64>() / kept_counts.len() as f64;
        (
            mean_angular_error_deg(result.texture.normals(), &true_normals, 2),
            height_error_after_plane(result.texture.height_field(), &true_height).0,
        )
    });
    eprintln!("{surface:?}: least squares, robust (normal °, height mm): {errors:?}; robust kept {kept:.2}");
    (errors, kept)
}

fn assert_robust_wins(surface: Surface, lights: LightModel) {
    let count = lights.len() as f64;
    let ([(ls_normal, ls_height), (robust_normal, robust_height)], kept) =
        shadowed_and_glossy(surface, lights);
    assert!(
        robust_normal < 0.8 * ls_normal,
        "normals: robust {robust_normal:.3}° vs {ls_normal:.3}°"
    );
    assert!(
        robust_height < 0.9 * ls_height,
        "height: robust {robust_height:.5} mm vs {ls_height:.5} mm"
    );
    // Shadows and highlights were rejected somewhere, but most observations kept.
    assert!(
        kept < count && kept > 0.5 * count,
        "kept {kept:.2} of {count}"
    );
}

fn ring() -> LightModel {
    LightModel::Ring(Ring {
        count: 8,
        radius_mm: 10.25,
        height_mm: 20.0,
        first_azimuth_deg: 0.0,
    })
}

#[test]
fn ring_capture_of_a_glossy_jacquard_with_cast_shadows_robust_beats_least_squares() {
    assert_robust_wins(Surface::Jacquard, ring());
}

#[test]
fn ring_capture_of_glossy_sandpaper_with_cast_shadows_robust_beats_least_squares() {
    assert_robust_wins(Surface::Sandpaper, ring());
}

#[test]
fn distant_six_lights_of_a_glossy_twill_robust_beats_least_squares() {
    let lights = LightModel::Distant {
        directions: sim::ring_like_distant_directions(6, 50.0),
    };
    assert_robust_wins(Surface::Twill, lights);
}

/// The highlight-tail rule (`solve/robust.rs`, tuned on DiLiGenT) on data it was not tuned on:
/// 48 distant lights at one elevation, about 5° apart, on glossy sandpaper. What the highlights
/// cost is measured against the same capture rendered matte (same surface, shadows, noise and
/// lights): least squares shows their whole effect, and the robust solver must remove most of
/// it — at least three quarters, in the normals and in the heights.
#[test]
fn dense_distant_lights_on_glossy_sandpaper_robust_drops_the_highlights_tails() {
    let lights = || LightModel::Distant {
        directions: sim::ring_like_distant_directions(48, 50.0),
    };
    let ([(ls_normal, ls_height), (robust_normal, robust_height)], _) =
        shadowed_and_glossy(Surface::Sandpaper, lights());
    let ([(ls_matte_normal, ls_matte_height), (matte_normal, matte_height)], _) =
        shadowed_with(Surface::Sandpaper, lights(), None);
    let (ls_cost, robust_cost) = (ls_normal - ls_matte_normal, robust_normal - matte_normal);
    assert!(
        ls_cost > 0.5,
        "the highlights barely move least squares ({ls_cost:.3}°): the test shows nothing"
    );
    assert!(
        robust_cost <= 0.25 * ls_cost,
        "the highlights cost robust {robust_cost:.3}° (matte {matte_normal:.3}°), least squares \
         {ls_cost:.3}°"
    );
    let (ls_cost, robust_cost) = (ls_height - ls_matte_height, robust_height - matte_height);
    assert!(
        robust_cost <= 0.25 * ls_cost,
        "the highlights cost robust's heights {robust_cost:.5} mm, least squares' {ls_cost:.5} mm"
    );
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn diligent_frame_is_ours_normals_point_out_of_the_contour_and_images_are_lit_from_their_light() {
    let dir = diligent("ball");
    let object = load_diligent(&dir).unwrap();
    let (w, h) = (object.mask.width(), object.mask.height());
    let inside = |col: usize, row: usize| *object.mask.get(col, row);
    // Along the top of the contour (pixel above outside) normals point up (+y, y up); along
    // the left, toward −x.
    let (mut up, mut left, mut n, mut n_left) = (0.0, 0.0, 0, 0);
    for row in 1..h - 1 {
        for col in 1..w - 1 {
            if inside(col, row) && !inside(col, row - 1) && inside(col, row + 1) {
                up += object.normals.get(col, row)[1] as f64;
                n += 1;
            }
            if inside(col, row) && !inside(col - 1, row) && inside(col + 1, row) {
                left += object.normals.get(col, row)[0] as f64;
                n_left += 1;
            }
        }
    }
    let (n, n_left) = (n as f64, n_left as f64);
    assert!(
        up / n > 0.5 && left / n_left < -0.5,
        "up {up} left {left} n {n}"
    );
    // The image of the light farthest toward +x is brighter on the right half of the ball.
    let directions = object.directions();
    let k = (0..directions.len())
        .max_by(|&a, &b| directions[a][0].total_cmp(&directions[b][0]))
        .unwrap();
    let mut halves = [0.0f64; 2];
    let frame = &object.capture.frames()[k];
    let microtexture::capture::Samples::F32(values) = &frame.samples else {
        panic!("f32 frames")
    };
    let (min_col, max_col) = (0..w)
        .filter(|&c| (0..h).any(|r| inside(c, r)))
        .fold((w, 0), |(lo, hi), c| (lo.min(c), hi.max(c)));
    let middle = (min_col + max_col) / 2;
    for row in 0..h {
        for col in 0..w {
            if inside(col, row) {
                halves[usize::from(col > middle)] += values[row * w + col] as f64;
            }
        }
    }
    assert!(
        halves[1] > 2.0 * halves[0],
        "left {} right {}",
        halves[0],
        halves[1]
    );
}

#[test]
#[ignore = "needs ../shared and python3 with scipy (see README: Test data)"]
fn mat_reader_agrees_with_scipy_on_diligent_ground_truth() {
    let dir = diligent("cat");
    let python = microtexture_e2e::python_with_scipy()
        .expect("python3 with scipy (pip install numpy scipy)");
    let path = dir.join("Normal_gt.mat");
    let ours = microtexture::reference::matfile::read_array(
        &path,
        "Normal_gt",
        &[Some(512), Some(612), Some(3)],
    )
    .unwrap();
    let script = "import sys, scipy.io as s; n = s.loadmat(sys.argv[1])['Normal_gt']; \
                  print(' '.join(repr(float(n[r, c, k])) for r, c, k in \
                  [(100, 200, 0), (256, 300, 1), (300, 310, 2), (411, 250, 0), (0, 0, 2)]))";
    let output = std::process::Command::new(python)
        .args(["-c", script])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let theirs: Vec<f64> = String::from_utf8(output.stdout)
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let indices = [
        [100, 200, 0],
        [256, 300, 1],
        [300, 310, 2],
        [411, 250, 0],
        [0, 0, 2],
    ];
    for (index, expected) in indices.iter().zip(&theirs) {
        assert_eq!(ours.at(index), *expected, "at {index:?}");
    }
    assert!(
        theirs.iter().any(|v| v.abs() > 0.1),
        "the samples include the object: {theirs:?}"
    );
}

/// The glossy material `material` with `gloss` of the glossy-materials grid (near-field ring, 8-bit sRGB, noise
/// σ 0.003, cast shadows) written as a capture folder at 320 × 240 and reconstructed like a
/// user's with each of `solvers` (confidence-weighted Poisson, plane removed): per solver the
/// mean normal error (°), the height RMSE over the true RMS relief, and the shares of pixels
/// solved by the dichromatic, the specular-lobe and the dichromatic-lobe model, and the lobe
/// the near-grey pixels shared.
fn glossy_errors(
    material: glossy::Material,
    gloss: glossy::Gloss,
    solvers: &[Solver],
) -> Vec<(f64, f64, [f64; 3], Option<SharedLobe>)> {
    let spec = glossy::spec(material, gloss, (320, 240));
    let dir = tempfile::tempdir().unwrap();
    sim::write_capture(&spec, dir.path(), false).unwrap();
    let capture = Capture::open(dir.path()).unwrap();
    let gt = dir.path().join("ground_truth");
    let true_normals = read_tiff_rgb_grid(&gt.join("normals.tiff")).unwrap();
    let true_height = HeightField::square(
        read_tiff_grid(&gt.join("height.tiff")).unwrap(),
        spec.pixel_size_mm,
    );
    let errors: Vec<(f64, f64, [f64; 3], Option<SharedLobe>)> = solvers
        .iter()
        .map(|&solver| {
            let options = ReconstructOptions {
                solver,
                integration: Integration::WeightedPoisson,
                form: microtexture::analysis::filter::Form::Plane,
                ..Default::default()
            };
            let result = reconstruct(&capture, &options, &mut NoProgress).unwrap();
            let (rmse, rms) = height_error_after_plane(result.texture.height_field(), &true_height);
            let models = result.diagnostics.model.as_slice();
            let share = |model: PixelModel| {
                models.iter().filter(|&&m| m == model as u8).count() as f64 / models.len() as f64
            };
            (
                mean_angular_error_deg(result.texture.normals(), &true_normals, 2),
                rmse / rms,
                [
                    share(PixelModel::Dichromatic),
                    share(PixelModel::SpecularLobe),
                    share(PixelModel::DichromaticLobe),
                ],
                result.diagnostics.shared_lobe,
            )
        })
        .collect();
    eprintln!(
        "{} {gloss:?}: {solvers:?} (normal °, height RMSE / RMS, model shares): {errors:?}",
        material.as_str()
    );
    errors
}

#[test]
fn glossy_brown_leather_under_the_ring_auto_reaches_1_5_degrees_and_heights_within_30_percent() {
    for gloss in glossy::GLOSSES {
        let errors = glossy_errors(
            glossy::Material::Leather,
            gloss,
            &[
                Solver::named("robust").unwrap(),
                Solver::named("dichromatic").unwrap(),
                Solver::named("auto").unwrap(),
            ],
        );
        let [(robust, robust_height, ..), (dichromatic, height, [coloured, ..], _), (auto, auto_height, [colour_only, _, lobes], _)] =
            errors[..]
        else {
            unreachable!()
        };
        // The fit on the diffuse magnitude alone: 1.51–1.55°, its sensor noise's limit.
        assert!(dichromatic <= 1.6, "dichromatic {dichromatic:.3}°");
        assert!(
            dichromatic < 0.4 * robust,
            "{dichromatic:.3}° vs robust {robust:.3}°"
        );
        assert!(
            height <= 0.3 && height < 0.2 * robust_height,
            "height {height:.3}"
        );
        // Brown is coloured everywhere: every pixel on the colour path.
        assert!(coloured > 0.99, "dichromatic share {coloured}");
        // The coloured glossy target, 1.5°, by auto's joint fit of the illuminant axis with a lobe (measured
        // 1.14–1.21°), on most pixels; the rest keep the fit on J.
        assert!(
            auto <= 1.5 && auto < 0.85 * dichromatic,
            "auto {auto:.3}° vs dichromatic {dichromatic:.3}°"
        );
        assert!(auto_height <= 0.3, "auto height {auto_height:.3}");
        assert!(
            lobes > 0.5 && lobes + colour_only > 0.99,
            "dichromatic-lobe share {lobes}, dichromatic {colour_only}"
        );
    }
}

#[test]
fn glossy_near_grey_abrasive_falls_back_from_colour_and_the_shared_lobe_reaches_3_degrees() {
    for gloss in glossy::GLOSSES {
        let solvers = [
            Solver::named("robust").unwrap(),
            Solver::named("dichromatic").unwrap(),
            Solver::named("auto").unwrap(),
        ];
        let errors = glossy_errors(glossy::Material::Abrasive, gloss, &solvers);
        let [(robust, robust_height, ..), (dichromatic, _, [coloured, ..], _), (auto, auto_height, [_, lobe, _], shared)] =
            errors[..]
        else {
            unreachable!()
        };
        // Near-grey: colour cannot separate the highlight, so the dichromatic solver is the
        // robust one on (almost) every pixel.
        assert!(coloured < 0.01, "dichromatic share {coloured}");
        assert!(
            (dichromatic - robust).abs() < 0.05,
            "{dichromatic} vs {robust}"
        );
        // Auto's lobe shared by the capture's pixels on most of them, and the near-grey targets, 3° and
        // heights within 30 % at both highlights: measured 0.47° / 2 % and 0.52° / 5 % here,
        // where the per-pixel lobe alone gave 2.6° / 100 % and 4.9° / 164 % (640 × 480: the
        // next test).
        assert!(lobe > 0.8, "specular-lobe share {lobe}");
        // The shared lobe near the rendered one (k_s = strength × the mean grey albedo); α is
        // the looser, along the residual's ridge in (k_s, α) (measured 57 and 35 for 60 and 40).
        let shared = shared.expect("a shared lobe");
        let rendered = gloss.strength_of_albedo * luminance([0.30, 0.29, 0.27]);
        assert!(
            (shared.strength / rendered - 1.0).abs() < 0.1
                && (shared.shininess / gloss.shininess).ln().abs() < 0.2,
            "{gloss:?}: {shared:?}, rendered k_s {rendered}"
        );
        assert!(
            auto <= 1.0 && auto < 0.2 * robust,
            "{gloss:?}: auto {auto:.3}° vs robust {robust:.3}°"
        );
        assert!(
            auto_height <= 0.3 && auto_height < 0.3 * robust_height,
            "{gloss:?}: auto height {auto_height:.3} vs robust {robust_height:.3}"
        );
    }
}

#[test]
fn glossy_near_grey_abrasive_heights_stay_within_30_percent_of_the_relief_at_640_by_480() {
    // On the full field a radial bias of the slopes bows the heights more than at 320 × 240
    // (it grows toward the edges): with pixels leaving the shared lobe for their own at the
    // 95 % F level, 13 % and 35 %; measured 3 % and 6 % now, at 0.39° and 0.43°.
    for gloss in glossy::GLOSSES {
        let measured = glossy::evaluate(
            glossy::Material::Abrasive,
            gloss,
            (640, 480),
            &[Solver::named("auto").unwrap()],
        )
        .unwrap();
        let auto = &measured[0];
        let height = auto.height_rmse_mm / auto.true_rms_mm;
        eprintln!(
            "{gloss:?}: {:.3}°, height RMSE / RMS {height:.3}",
            auto.mean_angular_error_deg
        );
        assert!(height <= 0.15, "{gloss:?}: height {height:.3}");
        assert!(
            auto.mean_angular_error_deg <= 0.6,
            "{gloss:?}: {:.3}°",
            auto.mean_angular_error_deg
        );
    }
}

#[test]
fn dichromatic_and_auto_leave_a_matte_grey_capture_as_robust_and_least_squares_leave_it_exact() {
    // No highlight, no colour: the sample twill re-coloured grey, solved by every solver — the
    // dichromatic path must not invent anything, the lobe must not be believed.
    let spec = CaptureSpec {
        width: 160,
        height: 120,
        albedo_rgb: Some([0.4, 0.4, 0.4]),
        ..CaptureSpec::default()
    };
    let dir = tempfile::tempdir().unwrap();
    sim::write_capture(&spec, dir.path(), false).unwrap();
    let capture = Capture::open(dir.path()).unwrap();
    let truth = read_tiff_rgb_grid(&dir.path().join("ground_truth/normals.tiff")).unwrap();
    for solver in Solver::all() {
        let options = ReconstructOptions {
            solver,
            ..Default::default()
        };
        let result = reconstruct(&capture, &options, &mut NoProgress).unwrap();
        let error = mean_angular_error_deg(result.texture.normals(), &truth, 2);
        let lobes = result
            .diagnostics
            .model
            .as_slice()
            .iter()
            .filter(|&&m| m == PixelModel::SpecularLobe as u8 || m == PixelModel::Dichromatic as u8)
            .count() as f64
            / result.diagnostics.model.as_slice().len() as f64;
        eprintln!(
            "{}: {error:.3}°, lobe or colour share {lobes:.3}",
            solver.as_str()
        );
        assert!(error < 0.8, "{}: {error:.3}°", solver.as_str());
        assert!(lobes < 0.05, "{}: {lobes}", solver.as_str());
    }
}

#[test]
fn auto_believes_few_lobes_on_a_matte_coloured_capture_and_is_no_worse_than_dichromatic() {
    // The sample twill in brown, no highlight: auto's joint fit of the illuminant axis must
    // not find lobes in the noise, and where it does the normal must not suffer.
    let spec = CaptureSpec {
        width: 160,
        height: 120,
        albedo_rgb: Some([0.30, 0.15, 0.07]),
        ..CaptureSpec::default()
    };
    let dir = tempfile::tempdir().unwrap();
    sim::write_capture(&spec, dir.path(), false).unwrap();
    let capture = Capture::open(dir.path()).unwrap();
    let truth = read_tiff_rgb_grid(&dir.path().join("ground_truth/normals.tiff")).unwrap();
    let [dichromatic, auto] = [
        Solver::named("dichromatic").unwrap(),
        Solver::named("auto").unwrap(),
    ]
    .map(|solver| {
        let options = ReconstructOptions {
            solver,
            ..Default::default()
        };
        let result = reconstruct(&capture, &options, &mut NoProgress).unwrap();
        let models = result.diagnostics.model.as_slice();
        let lobes = models
            .iter()
            .filter(|&&m| m == PixelModel::DichromaticLobe as u8)
            .count() as f64
            / models.len() as f64;
        let error = mean_angular_error_deg(result.texture.normals(), &truth, 2);
        eprintln!("{}: {error:.3}°, lobe share {lobes:.3}", solver.as_str());
        (error, lobes)
    });
    assert!(auto.1 < 0.03, "dichromatic-lobe share {}", auto.1);
    assert!(
        auto.0 <= dichromatic.0 + 0.01,
        "auto {auto:?} vs {dichromatic:?}"
    );
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn diligent_ball_and_cat_auto_reach_shi_et_al_2014_plus_0_3_degrees_and_the_ring_subset_no_worse() {
    // Shi et al. 2014 (bivariate BRDF), 96 lights: 1.74° ball, 6.12° cat (DiLiGenT paper).
    for (object, shi) in [("ball", 1.74), ("cat", 6.12)] {
        let measurements = evaluate(&load_diligent(&diligent(object)).unwrap(), 8, 1).unwrap();
        let auto = error_of(&measurements, 96, Solver::named("auto").unwrap());
        assert!(
            auto <= shi + 0.3,
            "{object}: auto {auto:.3}° vs Shi et al. {shi}°"
        );
        // The 8-light ring subset: no worse than the robust solver (measured 2.07 vs 2.13°,
        // 6.91 vs 7.55°).
        let (ring_auto, ring_robust) = (
            error_of(&measurements, 8, Solver::named("auto").unwrap()),
            error_of(&measurements, 8, Solver::named("robust").unwrap()),
        );
        assert!(
            ring_auto <= ring_robust,
            "{object}, 8 lights: auto {ring_auto:.3}° vs robust {ring_robust:.3}°"
        );
    }
}

/// The glossy ring capture (8 LEDs, 8-bit sRGB, noise σ 0.003, cast shadows, highlights
/// of `strength` at `shininess`) of `surface`, solved by `solver` and integrated by Poisson,
/// confidence-weighted Poisson and bilateral integration: each one's height RMSE after plane
/// removal against the render's relief, and the relief's RMS (mm).
fn glossy_heights(
    surface: Surface,
    strength: f32,
    shininess: f32,
    solver: Solver,
) -> ([f64; 3], f64) {
    let spec = CaptureSpec {
        surface,
        surface_seed: 3,
        width: 320,
        height: 240,
        lights: ring(),
        render: RenderOptions {
            cast_shadows: true,
            specular: Some(Specular {
                strength,
                shininess,
            }),
            noise_sigma: 0.003,
            ..CaptureSpec::default().render
        },
        encoding: Encoding::Srgb,
        bit_depth: BitDepth::Eight,
        ..CaptureSpec::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let capture_dir = dir.path().join("capture");
    sim::write_capture(&spec, &capture_dir, false).unwrap();
    let capture = Capture::open(&capture_dir).unwrap();
    let true_height = HeightField::square(
        read_tiff_grid(&capture_dir.join("ground_truth/height.tiff")).unwrap(),
        spec.pixel_size_mm,
    );
    let mut relief = 0.0;
    let errors = [
        Integration::Poisson,
        Integration::WeightedPoisson,
        Integration::Bilateral,
    ]
    .map(|integration| {
        let options = ReconstructOptions {
            solver,
            integration,
            ..Default::default()
        };
        let result = reconstruct(&capture, &options, &mut NoProgress).unwrap();
        let (rmse, truth_rms) =
            height_error_after_plane(result.texture.height_field(), &true_height);
        relief = truth_rms;
        rmse
    });
    eprintln!(
        "{surface:?} specular {strength} shininess {shininess}, {solver:?}: height RMSE after plane (mm) \
         poisson {:.5}, weighted {:.5}, bilateral {:.5}; relief RMS {relief:.5}",
        errors[0], errors[1], errors[2]
    );
    (errors, relief)
}

#[test]
fn glossy_ring_captures_bow_under_robust_and_auto_removes_the_bow_under_every_integrator() {
    // Under one ring of LEDs, broad highlights bias the robust normals smoothly, and the
    // integration turns that bias into a bow of several times the relief: the solver has to
    // remove it (`--solver auto`), not the integration. Measured in the same run against the
    // robust solve's bow: with auto's normals each integrator must leave at most a tenth of it,
    // and none may undo what the solve gained (at most 1.5× Poisson's error).
    for surface in [Surface::Sandpaper, Surface::Jacquard] {
        for (strength, shininess) in [(0.3, 60.0), (0.4, 40.0)] {
            let ([robust, ..], relief) = glossy_heights(
                surface,
                strength,
                shininess,
                Solver::named("robust").unwrap(),
            );
            let ([poisson, weighted, bilateral], _) =
                glossy_heights(surface, strength, shininess, Solver::named("auto").unwrap());
            for (name, error) in [
                ("poisson", poisson),
                ("weighted", weighted),
                ("bilateral", bilateral),
            ] {
                assert!(
                    error <= 0.1 * robust && error <= 1.5 * poisson.max(0.05 * relief),
                    "{surface:?} {strength} at {shininess}: auto, {name} {error:.5} mm vs \
                     robust's bow {robust:.5} mm (auto poisson {poisson:.5}, relief {relief:.5})"
                );
            }
        }
    }
}
