//! The analysis plots read back by an independent PNG decoder (the `image` crate's) and checked
//! against what they must show: sizes, content, the histogram's bars against bin counts made
//! here, the radial PSD of a power-law surface falling monotonically, the PSD image's peaks along
//! a wave's direction.

use std::path::Path;

use image::RgbImage;
use microtexture::analysis::filter::Form;
use microtexture::analysis::{analyze, analyze_height, Analysis, AnalysisOptions};
use microtexture::export::{write_analysis, AnalysisExport};
use microtexture::heightfield::HeightField;
use microtexture::plots::{self, Palette};
use microtexture::sim::{sample_surface, Surface};
use microtexture::Grid;

fn written(analysis: &Analysis, dir: &Path) {
    write_analysis(dir, analysis, &AnalysisExport::default()).unwrap();
}

fn decode(path: &Path) -> RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_rgb8()
}

fn no_form() -> AnalysisOptions {
    AnalysisOptions {
        form: Form::None,
        ..AnalysisOptions::default()
    }
}

#[test]
fn every_plot_decodes_at_its_stated_size_and_shows_something() {
    let dir = tempfile::tempdir().unwrap();
    let twill = sample_surface(Surface::Twill, 320, 240, 0.015, 1).unwrap();
    written(
        &analyze(&twill, &AnalysisOptions::default()).unwrap(),
        dir.path(),
    );
    let expected = [
        (plots::HISTOGRAMS_FILE, plots::HISTOGRAMS_SIZE),
        (plots::ABBOTT_FIRESTONE_FILE, plots::PLOT_SIZE),
        (plots::RADIAL_PSD_FILE, plots::PLOT_SIZE),
        (plots::PSD_FILE, plots::SPECTRUM_IMAGE_SIZE),
        (plots::FFT_MAGNITUDE_FILE, plots::SPECTRUM_IMAGE_SIZE),
        (plots::HAPTIC_CARD_FILE, plots::HAPTIC_CARD_SIZE),
    ];
    for (file, size) in expected {
        let image = decode(&dir.path().join(file));
        assert_eq!(image.dimensions(), size, "{file}");
        let pixels = image.pixels().count();
        let inked = image.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        let mut colours: Vec<[u8; 3]> = image.pixels().map(|p| p.0).collect();
        colours.sort_unstable();
        colours.dedup();
        eprintln!(
            "{file}: {} % inked, {} colours",
            100 * inked / pixels,
            colours.len()
        );
        assert!(
            inked * 50 > pixels,
            "{file}: {inked} of {pixels} pixels drawn"
        );
        // Text is anti-aliased: many greys besides the plot's own colours.
        assert!(colours.len() > 30, "{file}: {} colours", colours.len());
    }
}

/// Rows of `colour` in column `x`.
fn rows_of(image: &RgbImage, x: u32, colour: [u8; 3]) -> impl Iterator<Item = u32> + '_ {
    (0..image.height()).filter(move |&y| image.get_pixel(x, y).0 == colour)
}

#[test]
fn the_height_histogram_bars_are_as_tall_as_the_bin_counts() {
    // z = col + row on 256 × 256 pixels: a triangular distribution over 0..510, 256 bins of
    // two values each, counted here.
    let n = 256;
    let field = HeightField::square(Grid::from_fn(n, n, |c, r| ((c + r) as f32) * 1e-4), 0.01);
    let values: Vec<f64> = field
        .heights_mm
        .as_slice()
        .iter()
        .map(|&v| v as f64)
        .collect();
    let (lo, hi) = (0.0, 510e-4_f32 as f64);
    let mut counts = vec![0f64; 256];
    for v in values {
        counts[(((v - lo) / (hi - lo) * 256.0).floor() as usize).min(255)] += 1.0;
    }
    let most = counts.iter().cloned().fold(0.0, f64::max);
    let dir = tempfile::tempdir().unwrap();
    written(&analyze_height(&field, &no_form()).unwrap(), dir.path());
    let image = decode(&dir.path().join(plots::HISTOGRAMS_FILE));
    // The bars: every column holding the height colour; their common baseline is the lowest
    // such row, the tallest bar's top the highest.
    let columns: Vec<u32> = (0..image.width())
        .filter(|&x| rows_of(&image, x, Palette::HEIGHT).next().is_some())
        .collect();
    let (left, right) = (columns[0], *columns.last().unwrap());
    let base = columns
        .iter()
        .filter_map(|&x| rows_of(&image, x, Palette::HEIGHT).max())
        .max()
        .unwrap();
    let tops: Vec<f64> = (0..256)
        .map(|bin| {
            let x = left as f64 + (bin as f64 + 0.5) / 256.0 * (right - left + 1) as f64;
            rows_of(&image, x as u32, Palette::HEIGHT)
                .min()
                .map_or(0.0, |top| (base - top + 1) as f64)
        })
        .collect();
    let tallest = tops.iter().cloned().fold(0.0, f64::max);
    eprintln!("bars over columns {left}..={right}, baseline row {base}, tallest {tallest} px");
    assert!(tallest > 200.0, "{tallest} px");
    for (bin, (&top, &count)) in tops.iter().zip(&counts).enumerate() {
        assert!(
            (top / tallest - count / most).abs() < 0.02,
            "bin {bin}: bar {top} of {tallest} px, count {count} of {most}"
        );
    }
}

#[test]
fn the_radial_psd_of_a_power_law_surface_falls_monotonically() {
    // A periodic surface of exactly prescribed amplitudes |k|^(−2) (PSD ∝ |f|⁻⁴) and
    // pseudo-random phases: every radial bin below the last is above the next.
    let (n, d) = (128usize, 0.01);
    let mut seed = 12345u64;
    let mut phase = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU
    };
    let mut waves = Vec::new();
    for ky in -(n as i64 / 2) + 1..n as i64 / 2 {
        for kx in 0..n as i64 / 2 {
            if kx == 0 && ky <= 0 {
                continue;
            }
            let k = ((kx * kx + ky * ky) as f64).sqrt();
            waves.push((kx as f64, ky as f64, 1e-3 * k.powf(-2.0), phase()));
        }
    }
    let tau = std::f64::consts::TAU;
    let field = HeightField::square(
        Grid::from_fn(n, n, |c, r| {
            waves
                .iter()
                .map(|&(kx, ky, a, p)| {
                    a * (tau * (kx * c as f64 + ky * r as f64) / n as f64 + p).cos()
                })
                .sum::<f64>() as f32
        }),
        d,
    );
    let analysis = analyze_height(&field, &no_form()).unwrap();
    let slope = analysis.spectrum.summary.psd_slope.unwrap();
    eprintln!("fitted PSD slope {slope} (prescribed −4)");
    assert!((slope + 4.0).abs() < 0.2, "{slope}");
    let dir = tempfile::tempdir().unwrap();
    written(&analysis, dir.path());
    let image = decode(&dir.path().join(plots::RADIAL_PSD_FILE));
    // The line's lowest pixel per column (the legend's samples sit above it, at the top); the
    // fitted line may cover the measured one inside the band.
    let line: Vec<(u32, u32)> = (0..image.width())
        .filter_map(|x| {
            let measured = rows_of(&image, x, Palette::CURVE);
            let fitted = rows_of(&image, x, Palette::FIT);
            measured.chain(fitted).max().map(|y| (x, y))
        })
        .collect();
    assert!(line.len() > 400, "{} columns", line.len());
    let rises: Vec<&[(u32, u32)]> = line.windows(2).filter(|w| w[1].1 + 3 < w[0].1).collect();
    assert!(rises.is_empty(), "the line rises at {rises:?}");
    let (first, last) = (line[0], line[line.len() - 1]);
    assert!(last.1 > first.1 + 300, "{first:?} → {last:?}: barely falls");
}

#[test]
fn the_psd_image_shows_a_waves_two_peaks_along_its_direction() {
    let (w, h, d, lambda, direction_deg) = (300, 200, 0.01, 0.12, 30.0f64);
    let (sin, cos) = direction_deg.to_radians().sin_cos();
    let k = std::f64::consts::TAU / lambda;
    let field = HeightField::square(
        Grid::from_fn(w, h, |c, r| {
            let (x, y) = (c as f64 * d, -(r as f64) * d);
            (0.002 * (k * (x * cos + y * sin)).sin()) as f32
        }),
        d,
    );
    let dir = tempfile::tempdir().unwrap();
    written(&analyze_height(&field, &no_form()).unwrap(), dir.path());
    let image = decode(&dir.path().join(plots::PSD_FILE));
    // The brightest colours of viridis are yellow: high red and green, low blue; left of the
    // colour bar.
    let bar = image.width() - plots::COLOUR_BAR_WIDTH;
    let bright: Vec<(f64, f64)> = image
        .enumerate_pixels()
        .filter(|(x, _, p)| *x < bar && p.0[0] > 200 && p.0[1] > 200 && p.0[2] < 100)
        .map(|(x, y, _)| (x as f64, y as f64))
        .collect();
    assert!(!bright.is_empty(), "no peak drawn");
    let n = bright.len() as f64;
    let centre = bright
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let first = bright[0];
    let side = |p: &(f64, f64)| {
        (p.0 - centre.0) * (first.0 - centre.0) + (p.1 - centre.1) * (first.1 - centre.1) > 0.0
    };
    let mean = |points: Vec<&(f64, f64)>| {
        let n = points.len() as f64;
        points
            .iter()
            .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n))
    };
    let a = mean(bright.iter().filter(|p| side(p)).collect());
    let b = mean(bright.iter().filter(|p| !side(p)).collect());
    // Image rows go down, fy up.
    let angle = (-(a.1 - b.1))
        .atan2(a.0 - b.0)
        .to_degrees()
        .rem_euclid(180.0);
    eprintln!(
        "peaks at {a:?} and {b:?}: {angle}°, {} px apart",
        (a.0 - b.0).hypot(a.1 - b.1)
    );
    assert!((angle - direction_deg).abs() < 3.0, "{angle}°");
    assert!((a.0 - b.0).hypot(a.1 - b.1) > 20.0);
}
