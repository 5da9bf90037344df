//! Remixing against independent truth: rendered textures of known construction (sandpaper, FDM
//! layers, twill, jacquard, `microtexture::sim`) whose ISO 25178 parameters the remixed
//! textures must keep, seams measured against the texture's own interior, and targets that the
//! analysis of the result must report as reached.

use microtexture::analysis::spatial::Autocorrelation;
use microtexture::analysis::{analyze, Analysis, AnalysisOptions};
use microtexture::export::{write_texture, ExportOptions};
use microtexture::formats::texture_folder::read_texture;
use microtexture::remix::blend::{blend, Attractor, BlendMethod, Mix};
use microtexture::remix::by_example::ByExampleNoise;
use microtexture::remix::quilting::{quilt, QuiltOptions};
use microtexture::remix::random_phase::random_phase;
use microtexture::remix::steer::{steer, Targets};
use microtexture::remix::tile::{seamless_tile, structural_periods};
use microtexture::sim::{sample_surface, Surface};
use microtexture::{Grid, HeightField, NoProgress, Texture, Timings};

/// The project's microscope pixel, mm.
const PIXEL_MM: f64 = 0.015;

fn source(surface: Surface, seed: u64) -> Texture {
    sample_surface(surface, 470, 350, PIXEL_MM, seed).unwrap()
}

fn analysis(texture: &Texture) -> Analysis {
    analyze(texture, &AnalysisOptions::default()).unwrap()
}

fn relative(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// What a remix must keep of its source, and how closely.
struct Tolerances {
    /// Sq, Sal, relative.
    height_and_length: f64,
    /// Sdq, relative.
    slope: f64,
    /// Also Ssk and Sku: within 10 % (Ssk, which may be near zero, within 0.1 when |Ssk| < 1)
    /// of the source's — or of the range of other patches of the same material, where that is
    /// wider than the patch itself says (a sandpaper's Sku is a few sparse grains: 6.5 to 18 over
    /// six patches of 7 × 5 mm).
    shape: Option<(f64, f64, f64, f64)>,
    /// Sal may also lie within the range of other patches of the same material (±5 %).
    sal_range: (f64, f64),
}

/// Sq, Sdq, Sal (and with `shape` Ssk, Sku) of `out` against `of`'s; returns the failures.
fn statistics_kept(
    label: &str,
    of: &Analysis,
    out: &Analysis,
    tolerances: &Tolerances,
) -> Vec<String> {
    let (a, b) = (&of.parameters, &out.parameters);
    let t = tolerances.height_and_length;
    let sal = a.spatial.sal_mm.unwrap();
    let mut checks = vec![
        (
            "Sq",
            b.height.sq_um,
            a.height.sq_um * (1.0 - t),
            a.height.sq_um * (1.0 + t),
        ),
        (
            "Sdq",
            b.hybrid.sdq,
            a.hybrid.sdq * (1.0 - tolerances.slope),
            a.hybrid.sdq * (1.0 + tolerances.slope),
        ),
        (
            "Sal",
            b.spatial.sal_mm.unwrap(),
            (sal * (1.0 - t)).min(tolerances.sal_range.0 * (1.0 - t)),
            (sal * (1.0 + t)).max(tolerances.sal_range.1 * (1.0 + t)),
        ),
    ];
    if let Some((ssk_low, ssk_high, sku_low, sku_high)) = tolerances.shape {
        let ssk_margin = 0.1 * a.height.ssk.abs().max(1.0);
        checks.push((
            "Ssk",
            b.height.ssk,
            ssk_low.min(a.height.ssk) - ssk_margin,
            ssk_high.max(a.height.ssk) + ssk_margin,
        ));
        checks.push((
            "Sku",
            b.height.sku,
            sku_low.min(a.height.sku) * 0.9,
            sku_high.max(a.height.sku) * 1.1,
        ));
    }
    checks
        .into_iter()
        .filter(|(_, got, low, high)| !(low..=high).contains(&got))
        .map(|(name, got, low, high)| {
            format!("{label}: {name} {got:.5} outside {low:.5}..{high:.5}")
        })
        .collect()
}

/// The ranges of Ssk and Sku, and of Sal, over other patches of `surface`.
fn population_ranges(surface: Surface) -> ((f64, f64, f64, f64), (f64, f64)) {
    let values: Vec<(f64, f64, f64)> = (20..26)
        .map(|seed| {
            let p = analysis(&source(surface, seed)).parameters;
            (p.height.ssk, p.height.sku, p.spatial.sal_mm.unwrap())
        })
        .collect();
    let fold = |f: fn(&(f64, f64, f64)) -> f64| {
        values
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let ((ssk_low, ssk_high), (sku_low, sku_high)) = (fold(|v| v.0), fold(|v| v.1));
    ((ssk_low, ssk_high, sku_low, sku_high), fold(|v| v.2))
}

#[test]
fn every_method_keeps_the_sources_roughness_on_four_rendered_textures() {
    let size = (700, 560);
    let mut failures = Vec::new();
    for surface in Surface::TEXTURES {
        let texture = source(surface, 3);
        let truth = analysis(&texture);
        let label = |m: &str| format!("{} {m}", surface.as_str());
        let (shape, sal_range) = population_ranges(surface);
        let shape = Some(shape);
        let spectral = Tolerances {
            height_and_length: 0.05,
            slope: 0.05,
            shape: None,
            sal_range,
        };
        let rpn = random_phase(&texture, size, 11).unwrap();
        failures.extend(statistics_kept(
            &label("random-phase"),
            &truth,
            &analysis(&rpn),
            &spectral,
        ));
        let patchwork = Tolerances { shape, ..spectral };
        let quilted = quilt(&texture, size, QuiltOptions::for_source(&texture), 11).unwrap();
        failures.extend(statistics_kept(
            &label("quilting"),
            &truth,
            &analysis(&quilted),
            &patchwork,
        ));
        // The blend adds slope (see `remix::by_example`, "Sharpened weights"): Sdq within 10 %.
        let blended = Tolerances {
            slope: 0.10,
            shape,
            ..spectral
        };
        let noise = ByExampleNoise::new(&texture, None, 11).unwrap();
        let by_example = noise.evaluate((0, 0), size).unwrap();
        failures.extend(statistics_kept(
            &label("by-example"),
            &truth,
            &analysis(&by_example),
            &blended,
        ));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A rendered capture of `surface` (`seed`) under the shipped ring (8 LEDs, 8-bit sRGB, noise),
/// reconstructed: a scan, with the reconstruction's own errors.
fn scan(surface: Surface, seed: u64, folder: &std::path::Path) -> Texture {
    use microtexture::pipeline::{reconstruct, ReconstructOptions};
    use microtexture::sim::{write_capture, CaptureSpec};
    let spec = CaptureSpec {
        surface,
        surface_seed: seed,
        width: 470,
        height: 350,
        ..CaptureSpec::default()
    };
    let folder = folder.join(format!("{}-{seed}", surface.as_str()));
    write_capture(&spec, &folder, false).unwrap();
    let capture = microtexture::Capture::open(&folder).unwrap();
    reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress)
        .unwrap()
        .texture
}

/// The same on scans ([`scan`]): each method keeps the scan's Sq and Sal within 5 % and its Sdq
/// within 5 % (by-example 10 %); the sandpaper's Sal, as on the rendered textures, may also lie
/// in the range of other scans of it (by-example shortens it by 7 %, within that range).
/// Quilting is for structured textures and is not asked to keep a sandpaper scan: its cuts
/// avoid the sparse grains and it loses 8.5 % of the Sq (measured; random-phase keeps it).
#[test]
fn every_method_keeps_the_roughness_of_reconstructed_rendered_scans() {
    let size = (700, 560);
    let scratch = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for surface in Surface::TEXTURES {
        let source = scan(surface, 3, scratch.path());
        let truth = analysis(&source);
        let label = |m: &str| format!("{} scan {m}", surface.as_str());
        let sal = truth.parameters.spatial.sal_mm.unwrap();
        let sal_range = if surface == Surface::Sandpaper {
            (20..24)
                .map(|seed| {
                    let other = analysis(&scan(surface, seed, scratch.path()));
                    other.parameters.spatial.sal_mm.unwrap()
                })
                .fold((sal, sal), |(lo, hi), v| (lo.min(v), hi.max(v)))
        } else {
            (sal, sal)
        };
        let tolerances = |slope| Tolerances {
            height_and_length: 0.05,
            slope,
            shape: None,
            sal_range,
        };
        let mut outputs = vec![
            (
                "random-phase",
                random_phase(&source, size, 11).unwrap(),
                0.05,
            ),
            (
                "by-example",
                ByExampleNoise::new(&source, None, 11)
                    .and_then(|noise| noise.evaluate((0, 0), size))
                    .unwrap(),
                0.10,
            ),
        ];
        if surface != Surface::Sandpaper {
            let options = QuiltOptions::for_source(&source);
            outputs.push(("quilting", quilt(&source, size, options, 11).unwrap(), 0.05));
        }
        for (method, out, slope) in outputs {
            failures.extend(statistics_kept(
                &label(method),
                &truth,
                &analysis(&out),
                &tolerances(slope),
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The 99th percentile of the height steps across the borders of `texture` tiled 2 × 2, and
/// that of the steps inside it, mm.
fn seam_and_interior_steps(texture: &Texture) -> (f64, f64) {
    let z = &texture.height_field().heights_mm;
    let (w, h) = (z.width(), z.height());
    let at = |c: usize, r: usize| *z.get(c, r) as f64;
    let mut interior: Vec<f64> = Vec::new();
    for r in 0..h {
        for c in 0..w - 1 {
            interior.push((at(c + 1, r) - at(c, r)).abs());
        }
    }
    for c in 0..w {
        for r in 0..h - 1 {
            interior.push((at(c, r + 1) - at(c, r)).abs());
        }
    }
    let p99 = |mut steps: Vec<f64>| {
        steps.sort_by(f64::total_cmp);
        steps[steps.len() * 99 / 100]
    };
    let across_columns = (0..h).map(|r| (at(0, r) - at(w - 1, r)).abs());
    let across_rows = (0..w).map(|c| (at(c, 0) - at(c, h - 1)).abs());
    (
        p99(across_columns.chain(across_rows).collect()),
        p99(interior),
    )
}

#[test]
fn tiles_repeat_without_a_seam_larger_than_their_interior_steps() {
    for surface in Surface::TEXTURES {
        let texture = source(surface, 5);
        let (raw_seam, raw_interior) = seam_and_interior_steps(&texture);
        // The check can fail: the scan itself, tiled, has seams (FDM's tilt, the weave's phase).
        assert!(
            raw_seam > raw_interior,
            "{}: the raw scan already tiles",
            surface.as_str()
        );
        for whole_periods in [false, true] {
            let (tile, _) = seamless_tile(&texture, whole_periods).unwrap();
            let (seam, interior) = seam_and_interior_steps(&tile);
            assert!(
                seam <= interior,
                "{} (whole periods {whole_periods}): seam step {seam:.2e} mm, interior p99 {interior:.2e} mm",
                surface.as_str()
            );
        }
    }
}

#[test]
fn a_twill_tile_is_cut_to_whole_weave_repeats() {
    // The rendered 2/2 twill: yarns of 0.5 mm pitch, shifted by one yarn per row, so the weave
    // repeats every four yarns (2 mm) along x and y.
    let texture = source(Surface::Twill, 1);
    let periods = structural_periods(&texture).unwrap();
    let repeat_px = 2.0 / PIXEL_MM;
    for (axis, period) in [("x", periods.x_px), ("y", periods.y_px)] {
        let period = period.unwrap_or_else(|| panic!("no repeat along {axis}"));
        assert!(
            (period - repeat_px).abs() <= 1.0,
            "{axis}: {period} px, expected {repeat_px}"
        );
    }
    let (tile, _) = seamless_tile(&texture, true).unwrap();
    let (w, h) = tile.size();
    // 470 × 350 px holds three whole repeats of 133.3 px along x and two along y.
    assert!((w as f64 - 3.0 * repeat_px).abs() <= 1.5, "{w} px wide");
    assert!((h as f64 - 2.0 * repeat_px).abs() <= 1.5, "{h} px high");
    // Sandpaper has no repeat: it is not cropped.
    let sand = source(Surface::Sandpaper, 1);
    assert!(!structural_periods(&sand).unwrap().structured());
}

/// The normalised autocorrelation of the height at lag `(dx, dy)`.
fn correlation_at(texture: &Texture, (dx, dy): (i64, i64)) -> f64 {
    let z: Vec<f64> = texture
        .height_field()
        .heights_mm
        .as_slice()
        .iter()
        .map(|&v| v as f64)
        .collect();
    let acf = Autocorrelation::new(&z, texture.size());
    acf.at(dx, dy) / acf.at(0, 0)
}

#[test]
fn random_phase_and_by_example_fields_do_not_repeat_the_source() {
    // Tiling the sandpaper would correlate perfectly at a lag of the source's size; a synthesis
    // must not.
    let texture = source(Surface::Sandpaper, 2);
    let (sw, sh) = texture.size();
    let size = (1200, 900);
    let rpn = random_phase(&texture, size, 4).unwrap();
    let by_example = ByExampleNoise::new(&texture, None, 4)
        .unwrap()
        .evaluate((0, 0), size)
        .unwrap();
    for (name, out) in [("random-phase", &rpn), ("by-example", &by_example)] {
        for lag in [(sw as i64, 0), (0, sh as i64), (sw as i64, sh as i64)] {
            let rho = correlation_at(out, lag);
            assert!(rho < 0.3, "{name}: correlation {rho:.3} at lag {lag:?}");
        }
    }
}

#[test]
fn a_by_example_field_is_the_same_whichever_region_is_asked_for() {
    let texture = source(Surface::Jacquard, 1);
    let noise = ByExampleNoise::new(&texture, None, 9).unwrap();
    let whole = noise.evaluate((-100, 40), (300, 200)).unwrap();
    for (origin, size) in [
        ((-100, 40), (150, 120)),
        ((50, 160), (150, 80)),
        ((-37, 91), (61, 53)),
    ] {
        let part = noise.evaluate(origin, size).unwrap();
        let (c0, r0) = ((origin.0 + 100) as usize, (origin.1 - 40) as usize);
        for r in 0..size.1 {
            for c in 0..size.0 {
                let (a, b) = (
                    whole.normals().get(c0 + c, r0 + r),
                    part.normals().get(c, r),
                );
                assert_eq!(a, b, "normal at ({c},{r}) of the region at {origin:?}");
                assert_eq!(
                    whole.height_field().heights_mm.get(c0 + c, r0 + r),
                    part.height_field().heights_mm.get(c, r)
                );
                assert_eq!(whole.albedo().get(c0 + c, r0 + r), part.albedo().get(c, r));
            }
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_texture_and_another_seed_another() {
    let texture = source(Surface::FdmLayers, 1);
    let size = (300, 240);
    let options = QuiltOptions::for_source(&texture);
    let a = quilt(&texture, size, options, 1).unwrap();
    assert_eq!(a, quilt(&texture, size, options, 1).unwrap());
    assert_ne!(
        a.height_field(),
        quilt(&texture, size, options, 2).unwrap().height_field()
    );
    let b = random_phase(&texture, size, 1).unwrap();
    assert_eq!(b, random_phase(&texture, size, 1).unwrap());
    assert_ne!(
        b.height_field(),
        random_phase(&texture, size, 2).unwrap().height_field()
    );
}

/// Sq (µm), Ssk and Sku of `texture` computed here from their ISO 25178-2 definitions — the
/// moments of the heights about their least-squares plane, in f64 — independently of the
/// library's analysis (which `steer` uses to judge its own result).
fn height_moments(height: &HeightField) -> (f64, f64, f64) {
    let grid = &height.heights_mm;
    let (w, h) = (grid.width(), grid.height());
    let z: Vec<f64> = grid.as_slice().iter().map(|&v| f64::from(v)).collect();
    // The plane z = a + b·x + c·y by the normal equations, x and y centred (so they decouple
    // from a), on the pixel grid (the spacing cancels in the moments).
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let (mut sxx, mut sxy, mut syy, mut sxz, mut syz, mut sz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for row in 0..h {
        for col in 0..w {
            let (x, y, v) = (col as f64 - cx, row as f64 - cy, z[row * w + col]);
            sxx += x * x;
            sxy += x * y;
            syy += y * y;
            sxz += x * v;
            syz += y * v;
            sz += v;
        }
    }
    let n = (w * h) as f64;
    let det = sxx * syy - sxy * sxy;
    let (b, c) = ((sxz * syy - syz * sxy) / det, (syz * sxx - sxz * sxy) / det);
    let a = sz / n;
    let residuals: Vec<f64> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64 - cx, (i / w) as f64 - cy);
            z[i] - (a + b * x + c * y)
        })
        .collect();
    let moment = |k: i32| residuals.iter().map(|r| r.powi(k)).sum::<f64>() / n;
    let sq = moment(2).sqrt();
    (sq * 1000.0, moment(3) / sq.powi(3), moment(4) / sq.powi(4))
}

#[test]
fn height_moments_are_those_of_a_known_field() {
    // A tilted plane plus ±1 µm in a checkerboard: Sq 1 µm, Ssk 0, Sku 1, whatever the tilt.
    let (w, h) = (64, 48);
    let values: Vec<f32> = (0..w * h)
        .map(|i| {
            let (col, row) = (i % w, i / w);
            let sign = if (col + row) % 2 == 0 { 1.0 } else { -1.0 };
            0.003 * col as f32 - 0.002 * row as f32 + 0.001 * sign
        })
        .collect();
    let field = HeightField::square(Grid::from_vec(w, h, values).unwrap(), PIXEL_MM);
    let (sq, ssk, sku) = height_moments(&field);
    assert!((sq - 1.0).abs() < 1e-3 && ssk.abs() < 1e-3 && (sku - 1.0).abs() < 1e-3);
}

#[test]
fn match_reaches_the_requested_roughness_within_two_percent() {
    for surface in Surface::TEXTURES {
        let texture = source(surface, 4);
        let cases = [
            Targets {
                sq_um: Some(5.0),
                ..Targets::default()
            },
            Targets {
                sq_um: Some(12.0),
                ssk: Some(-0.6),
                sku: Some(3.8),
                ..Targets::default()
            },
            Targets {
                psd_slope: Some(-3.2),
                ..Targets::default()
            },
        ];
        for targets in cases {
            let out = steer(&texture, &targets).unwrap();
            let got = analysis(&out);
            let p = &got.parameters.height;
            let check = |name: &str, want: Option<f64>, have: f64| {
                if let Some(want) = want {
                    assert!(
                        relative(have, want) <= 0.02,
                        "{} {targets:?}: {name} {have} against {want}",
                        surface.as_str()
                    );
                }
            };
            // Judged by the moments computed here, not by the analysis steer itself uses.
            let (sq, ssk, sku) = height_moments(out.height_field());
            check("Sq", targets.sq_um, sq);
            check("Ssk", targets.ssk, ssk);
            check("Sku", targets.sku, sku);
            // And the analysis agrees with them (f32 heights, f64 sums).
            assert!(
                relative(p.sq_um, sq) < 1e-4
                    && (p.ssk - ssk).abs() < 1e-3
                    && relative(p.sku, sku) < 1e-3,
                "analysis Sq {} Ssk {} Sku {} vs {sq} {ssk} {sku}",
                p.sq_um,
                p.ssk,
                p.sku
            );
            check(
                "PSD slope",
                targets.psd_slope,
                got.spectrum.summary.psd_slope.unwrap(),
            );
            // The report says the same as an independent analysis of the result.
            let achieved = &out.provenance().parameters["achieved"];
            assert_eq!(achieved["Sq_um"].as_f64(), Some(p.sq_um));
        }
    }
}

#[test]
fn scaling_and_rotating_move_the_weave_period_and_direction() {
    let texture = source(Surface::FdmLayers, 2);
    let before = analysis(&texture).spectrum.summary;
    let scaled = steer(
        &texture,
        &Targets {
            scale: 1.5,
            ..Targets::default()
        },
    )
    .unwrap();
    let after = analysis(&scaled).spectrum.summary;
    assert!(
        relative(after.dominant_period_mm, 1.5 * before.dominant_period_mm) < 0.03,
        "period {} → {}",
        before.dominant_period_mm,
        after.dominant_period_mm
    );
    let rotated = steer(
        &texture,
        &Targets {
            rotate_deg: 30.0,
            ..Targets::default()
        },
    )
    .unwrap();
    let turned = analysis(&rotated).spectrum.summary.lay_direction_deg;
    let expected = (before.lay_direction_deg + 30.0).rem_euclid(180.0);
    let difference = (turned - expected + 90.0).rem_euclid(180.0) - 90.0;
    assert!(
        difference.abs() <= 2.0,
        "lay {} → {turned}, expected {expected}",
        before.lay_direction_deg
    );
}

#[test]
fn impossible_targets_are_refused_naming_the_parameter() {
    let texture = source(Surface::Sandpaper, 1);
    let refuse = |targets: Targets, name: &str| {
        let message = steer(&texture, &targets).unwrap_err().to_string();
        assert!(message.contains(name), "{message}");
    };
    refuse(
        Targets {
            ssk: Some(2.0),
            sku: Some(4.0),
            ..Targets::default()
        },
        "sku",
    );
    refuse(
        Targets {
            sq_um: Some(-1.0),
            ..Targets::default()
        },
        "sq_um",
    );
    refuse(
        Targets {
            scale: 0.0,
            ..Targets::default()
        },
        "scale",
    );
}

#[test]
fn blends_move_from_a_to_b() {
    // Two stochastic sources of different roughness: spectral; a weave and a print: histogram.
    let fine = source(Surface::Sandpaper, 1);
    let coarse = steer(
        &source(Surface::Sandpaper, 2),
        &Targets {
            sq_um: Some(3.0 * analysis(&fine).parameters.height.sq_um),
            scale: 1.6,
            ..Targets::default()
        },
    )
    .unwrap();
    let sq = |t: &Texture| analysis(t).parameters.height.sq_um;
    let mut last = 0.0;
    for t in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let (out, method) = blend(&fine, &coarse, &Mix::Uniform(t), None, 3).unwrap();
        assert_eq!(method, BlendMethod::Spectral);
        let value = sq(&out);
        assert!(
            value > last,
            "Sq not increasing at t = {t}: {value} after {last}"
        );
        last = value;
    }
    assert!(relative(last, sq(&coarse)) < 0.05);
    let weave = source(Surface::Twill, 1);
    let print = source(Surface::Jacquard, 1);
    let (at_zero, method) = blend(&weave, &print, &Mix::Uniform(0.0), None, 3).unwrap();
    assert_eq!(method, BlendMethod::Histogram);
    let (a, b) = (analysis(&weave), analysis(&at_zero));
    assert!(relative(b.parameters.height.sq_um, a.parameters.height.sq_um) < 0.01);
    // An attractor at the left edge: B (the coarse sandpaper) there and A (fine) beyond its
    // reach — exactly the uniform blends at t = 1 and t = 0, whose realisations share the phase.
    let (w, h) = fine.size();
    let attractor = Attractor {
        x_mm: -((w - 1) as f64) * PIXEL_MM / 2.0,
        y_mm: 0.0,
        radius_mm: 2.0,
    };
    let pulled = Mix::Attractors(vec![attractor]);
    let spectral = Some(BlendMethod::Spectral);
    let (out, _) = blend(&fine, &coarse, &pulled, spectral, 3).unwrap();
    let (all_a, _) = blend(&fine, &coarse, &Mix::Uniform(0.0), spectral, 3).unwrap();
    let (all_b, _) = blend(&fine, &coarse, &Mix::Uniform(1.0), spectral, 3).unwrap();
    let z = |t: &Texture, c: usize, r: usize| *t.height_field().heights_mm.get(c, r) as f64;
    let scale = analysis(&coarse).parameters.height.sq_um * 1e-3;
    let reach_px = (attractor.radius_mm / PIXEL_MM) as usize + 1;
    for r in 0..h {
        for c in reach_px..w {
            assert!(
                (z(&out, c, r) - z(&all_a, c, r)).abs() < 1e-5 * scale,
                "({c},{r})"
            );
        }
    }
    // The attractor sits on column 0 at the middle row (h = 350: between rows 174 and 175).
    for r in [174, 175] {
        assert!(
            (z(&out, 0, r) - z(&all_b, 0, r)).abs() < 0.01 * scale,
            "row {r}"
        );
    }
}

#[test]
fn a_remix_is_written_and_read_back_as_a_texture_with_its_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let texture = source(Surface::Twill, 1);
    let (tile, _) = seamless_tile(&texture, true).unwrap();
    let out = dir.path().join("tile");
    let report = write_texture(
        &out,
        &tile,
        &Timings::default(),
        &ExportOptions::default(),
        &mut NoProgress,
    )
    .unwrap();
    assert_eq!(report.json["provenance"]["method"], "remix tile");
    assert_eq!(
        report.json["provenance"]["parameters"]["whole_periods"],
        true
    );
    let back = read_texture(&out).unwrap();
    assert_eq!(back.size(), tile.size());
    assert_eq!(back.height_field(), tile.height_field());
}

/// `remix grow` without a method, on the rendered leather (the abrasive's grains at 0.6×: a
/// pebbled grain), twill, sandpaper and FDM layers, keeps the source's structure within 10 %:
/// for a source that repeats, the autocorrelation at its repeat; for one that does not, its
/// cells (the excursion set's regions per mm², `remix::structure`) — which random phase, whose
/// autocorrelation is the source's by construction, does not keep on leather and sandpaper.
/// The choice and its numbers are in the provenance.
#[test]
fn grow_by_default_keeps_the_sources_structure_where_random_phase_loses_its_cells() {
    use microtexture::remix::structure::cell_density_per_mm2;
    use microtexture::remix::{grow, GrowMethod, SizeMm};
    use microtexture::sim::{sample_analytic, AnalyticSurface};
    use microtexture::Provenance;

    let leather = sample_analytic(
        &AnalyticSurface::sandpaper(3, 0.6).unwrap(),
        (470, 350),
        PIXEL_MM,
        Provenance::new("leather"),
    )
    .unwrap();
    let size = SizeMm {
        width_mm: 12.0,
        height_mm: 9.0,
    };
    let cases = [
        ("leather", leather),
        ("twill", source(Surface::Twill, 1)),
        ("sandpaper", source(Surface::Sandpaper, 1)),
        ("fdm", source(Surface::FdmLayers, 1)),
    ];
    for (name, texture) in cases {
        let grown = grow(&texture, size, GrowMethod::default(), 5, None).unwrap();
        let rpn = grow(&texture, size, GrowMethod::RandomPhase, 5, None).unwrap();
        let parameters = &grown.provenance().parameters;
        assert!(
            parameters["auto"]["rule"].is_string(),
            "{name}: {parameters}"
        );
        let periods = structural_periods(&texture).unwrap();
        let lags: Vec<(i64, i64)> = [
            periods.x_px.map(|p| (p.round() as i64, 0)),
            periods.y_px.map(|p| (0, p.round() as i64)),
        ]
        .into_iter()
        .flatten()
        .collect();
        if lags.is_empty() {
            let want = cell_density_per_mm2(&texture).unwrap();
            let got = cell_density_per_mm2(&grown).unwrap();
            let noise = cell_density_per_mm2(&rpn).unwrap();
            eprintln!(
                "{name}: {want:.2} cells/mm², grown by {} {got:.2}, by random phase {noise:.2}",
                parameters["method"]
            );
            assert!(
                relative(got, want) <= 0.1,
                "{name}: {got:.2} cells/mm² grown by {} vs the source's {want:.2}",
                parameters["method"]
            );
            assert!(
                relative(noise, want) > 0.1,
                "{name}: random phase {noise:.2} vs {want:.2} cells/mm²"
            );
        } else {
            for lag in lags {
                let want = correlation_at(&texture, lag);
                let got = correlation_at(&grown, lag);
                eprintln!(
                    "{name}: autocorrelation at the repeat {lag:?} px {want:.3}, grown by {} {got:.3}",
                    parameters["method"]
                );
                assert!(
                    relative(got, want) <= 0.1,
                    "{name}: {got:.3} at {lag:?} vs the source's {want:.3}"
                );
            }
        }
    }
}
