//! Similarity search on surfaces it was not designed on: two non-overlapping patches of each
//! of four measured topographies (a Sensofar confocal scan of a bullet land with spikes and
//! non-measured points, a near-flat Wyko interferometer scan, a Sensofar PLU scan and a
//! Digital Surf SUR scan, `../shared/data/instruments/`) and of four rendered families, each
//! patch scanned as a near-field ring capture with a little gloss and reconstructed with the
//! default options (`microtexture_e2e::patches`). The truth is which surface a patch was cut
//! from: the other patch of the same surface must come first, and so must the patch scanned
//! turned by 30° and 90° or at a pixel 10 % finer or coarser.

use std::path::PathBuf;

use microtexture::analysis::{analyze, AnalysisOptions};
use microtexture::library::{DistanceWeights, IndexEntry, Match, Scan, SearchIndex};
use microtexture::sim::Surface;
use microtexture::Texture;
use microtexture_e2e::patches::{scan_family, scan_window, Measured, Window};
use microtexture_e2e::shared_data;

/// A surface of the test and how to scan a window of it.
enum Source {
    /// A measured file, the rows used (`None`: all), the patch size and the two patch centres.
    Measured(Measured, (usize, usize), [[f64; 2]; 2]),
    /// A rendered family, the patch size and the two patches' offsets, mm.
    Rendered(Surface, (usize, usize), [[f64; 2]; 2]),
}

struct SurfaceCase {
    name: String,
    source: Source,
}

impl SurfaceCase {
    /// The scan of patch `patch` turned by `turned_deg` at `pixel_ratio`, with `gloss`.
    fn scan(&self, patch: usize, turned_deg: f64, pixel_ratio: f64, gloss: f32) -> Texture {
        let seed = 7 + patch as u64 + (turned_deg as u64) * 3 + (pixel_ratio * 100.0) as u64;
        match &self.source {
            Source::Measured(measured, size, centres) => {
                let window =
                    Window::fitted(measured, centres[patch], *size, turned_deg, pixel_ratio);
                scan_window(measured, &window, gloss, seed)
            }
            Source::Rendered(surface, size, offsets) => {
                let size = (
                    (size.0 as f64 / pixel_ratio).round() as usize,
                    (size.1 as f64 / pixel_ratio).round() as usize,
                );
                scan_family(
                    *surface,
                    offsets[patch],
                    turned_deg,
                    pixel_ratio,
                    size,
                    gloss,
                    seed,
                )
            }
        }
    }
}

fn cases() -> Vec<SurfaceCase> {
    let dir = shared_data()
        .expect("../shared is needed by this test")
        .join("data/instruments");
    let measured = |file: &str, rows, size: (usize, usize), centres| SurfaceCase {
        name: file.to_string(),
        source: Source::Measured(Measured::read(&dir.join(file), rows), size, centres),
    };
    let mut cases = vec![
        // 918 × 256 at 2.58 µm: two halves of the land.
        measured(
            "sample-land.x3p",
            None,
            (440, 250),
            [[229.5, 127.5], [688.5, 127.5]],
        ),
        // 640 × 480 at 0.197 µm, 8 nm RMS: near flat.
        measured(
            "opd-1.opd",
            None,
            (300, 240),
            [[160.0, 239.5], [480.0, 239.5]],
        ),
        // 768 × 576 at 0.332 µm.
        measured(
            "surfalize-test_1.plu",
            None,
            (360, 270),
            [[191.5, 287.5], [575.5, 287.5]],
        ),
        // 512 × 512 at 0.296 mm, measured only in a band of rows 225–285.
        measured(
            "sur-3.sur",
            Some([232, 280]),
            (250, 48),
            [[127.5, 23.5], [383.5, 23.5]],
        ),
    ];
    for surface in Surface::TEXTURES {
        cases.push(SurfaceCase {
            name: surface.as_str().to_string(),
            source: Source::Rendered(surface, (320, 240), [[0.0, 0.0], [6.0, 4.5]]),
        });
    }
    cases
}

fn scan_record(texture: &Texture) -> Scan {
    let analysis = analyze(texture, &AnalysisOptions::default()).unwrap();
    Scan::from_analysis(texture, &analysis, PathBuf::new(), serde_json::json!({})).unwrap()
}

fn describe(found: &Match) -> String {
    format!(
        "{} at {:.3}: {}",
        found.name,
        found.distance,
        found.reasons.join(", ")
    )
}

#[test]
#[ignore = "needs ../shared (instrument files in data/instruments)"]
fn the_other_patch_of_a_measured_or_rendered_surface_comes_first_also_turned_or_rescaled() {
    let cases = cases();
    // Two patches of each surface, with a gloss of 0.02 and 0.08 of the albedo.
    let mut entries = Vec::new();
    for (s, case) in cases.iter().enumerate() {
        for patch in 0..2 {
            let texture = case.scan(patch, 0.0, 1.0, [0.02, 0.08][patch]);
            entries.push(IndexEntry {
                id: (2 * s + patch) as i64,
                name: format!("{} #{patch}", case.name),
                material: case.name.clone(),
                descriptor: scan_record(&texture).descriptor,
            });
        }
    }
    let index = SearchIndex::new(entries.clone());
    let weights = DistanceWeights::default();
    let mut first = 0;
    let mut lines = Vec::new();
    for entry in &entries {
        let found = index.search(&entry.descriptor, 2, &weights, Some(entry.id));
        let hit = found[0].material == entry.material;
        first += hit as usize;
        lines.push(format!(
            "{} {} (slope noise {:.4}, SNR {:.1}) → {} | next {}",
            if hit { "ok  " } else { "MISS" },
            entry.name,
            entry.descriptor.slope_noise,
            entry.descriptor.slope_snr,
            describe(&found[0]),
            describe(&found[1])
        ));
    }
    let loo = first as f64 / entries.len() as f64;
    // Patch 0 turned and rescaled, gloss 0.05, against the library of both patches.
    let mut variants_first = 0;
    let mut variants = 0;
    for case in &cases {
        for (turned, ratio) in [(30.0, 1.0), (90.0, 1.0), (0.0, 0.9), (0.0, 1.1)] {
            let texture = case.scan(0, turned, ratio, 0.05);
            let query = scan_record(&texture).descriptor;
            let found = index.search(&query, 2, &weights, None);
            let hit = found[0].material == case.name;
            variants += 1;
            variants_first += hit as usize;
            lines.push(format!(
                "{} {} turned {turned}° pixel ×{ratio} ({} × {}) → {} | next {}",
                if hit { "ok  " } else { "MISS" },
                case.name,
                texture.size().0,
                texture.size().1,
                describe(&found[0]),
                describe(&found[1])
            ));
        }
    }
    let variant_rate = variants_first as f64 / variants as f64;
    println!(
        "{}\nleave-one-out: the other patch first for {first} of {} ({:.0} %); turned or \
         rescaled: their surface first for {variants_first} of {variants} ({:.0} %)",
        lines.join("\n"),
        entries.len(),
        100.0 * loo,
        100.0 * variant_rate
    );
    assert!(loo >= 0.9, "leave-one-out {loo}");
    assert!(variant_rate >= 0.9, "turned or rescaled {variant_rate}");
}
