//! The material library against rendered families of known construction: twill, sandpaper,
//! FDM layers and jacquard (`microtexture::sim`), each at three feature scales
//! ([`AnalyticSurface::scaled`]: yarn pitch, grit, layer pitch) and several seeds, scanned through
//! a rendered capture and the reconstruction like a user's scans. Retrieval is judged by the
//! families and scales the scans were rendered from; the library file by what two processes
//! writing at once leave in it, and by truncated and foreign files.

use std::path::{Path, PathBuf};
use std::process::Command;

use microtexture::analysis::{analyze, AnalysisOptions};
use microtexture::export::{write_texture, ExportOptions, MeshFormats, Outputs};
use microtexture::library::{DistanceWeights, Entry, Library, Scan, SearchIndex};
use microtexture::pipeline::{reconstruct, ReconstructOptions};
use microtexture::sim::{sample_surface, write_capture, CaptureSpec, Surface};
use microtexture::{Capture, Error, NoProgress, Texture, Timings};

/// The feature scales of each family (×0.7 … ×1.4 of the drawn pitch or grit).
const SCALES: [f64; 3] = [0.7, 1.0, 1.4];
const SEEDS: [u64; 3] = [1, 2, 3];

/// A scan of `surface` at `scale`: rendered under the shipped ring (8-bit sRGB, noise) at
/// 320 × 240 and reconstructed.
fn scan(surface: Surface, scale: f64, seed: u64, scratch: &Path) -> Texture {
    scan_turned(surface, scale, seed, 0.0, scratch)
}

/// [`scan`] of the sample turned on the stage by `turned_deg` (the geometry rendered turned,
/// normals and lighting with it).
fn scan_turned(
    surface: Surface,
    scale: f64,
    seed: u64,
    turned_deg: f64,
    scratch: &Path,
) -> Texture {
    let spec = CaptureSpec {
        surface,
        surface_seed: seed,
        feature_scale: scale,
        width: 320,
        height: 240,
        turned_deg,
        ..CaptureSpec::default()
    };
    let folder = scratch.join(format!("{}-{scale}-{seed}-{turned_deg}", surface.as_str()));
    write_capture(&spec, &folder, false).unwrap();
    let capture = Capture::open(&folder).unwrap();
    reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress)
        .unwrap()
        .texture
}

fn scan_record(texture: &Texture, folder: PathBuf) -> Scan {
    let analysis = analyze(texture, &AnalysisOptions::default()).unwrap();
    Scan::from_analysis(texture, &analysis, folder, serde_json::json!({})).unwrap()
}

/// `(surface, scale index)` of each scan, and the scans.
fn scanned_families(scratch: &Path) -> Vec<((Surface, usize), Scan)> {
    let mut scans = Vec::new();
    for surface in Surface::TEXTURES {
        for (bin, &scale) in SCALES.iter().enumerate() {
            for seed in SEEDS {
                let texture = scan(surface, scale, seed, scratch);
                let name = format!("{}-{scale}-{seed}", surface.as_str());
                scans.push(((surface, bin), scan_record(&texture, scratch.join(name))));
            }
        }
    }
    scans
}

fn index_of(scans: &[((Surface, usize), Scan)]) -> SearchIndex {
    let library_file = tempfile::tempdir().unwrap();
    let path = library_file.path().join("index.mtlib");
    let mut library = Library::create(&path).unwrap();
    for (i, (_, scan)) in scans.iter().enumerate() {
        let entry = Entry {
            name: Some(format!("scan {i}")),
            material: "rendered".into(),
            ..Entry::default()
        };
        library.insert(scan, &entry).unwrap();
    }
    library.index().unwrap()
}

#[test]
fn leave_one_out_retrieval_finds_the_family_and_the_scale_of_rendered_scans() {
    let scratch = tempfile::tempdir().unwrap();
    let scans = scanned_families(scratch.path());
    let index = index_of(&scans);
    let label = |id: i64| scans[id as usize - 1].0;
    let (mut family, mut family_and_scale) = (0, 0);
    let mut misses = Vec::new();
    for (i, (truth, scan)) in scans.iter().enumerate() {
        let id = i as i64 + 1;
        let found = index.search(&scan.descriptor, 1, &DistanceWeights::default(), Some(id));
        let best = label(found[0].id);
        family += (best.0 == truth.0) as usize;
        family_and_scale += (best == *truth) as usize;
        if best != *truth {
            misses.push(format!(
                "{} ×{} → {} ×{} ({:.3}; {})",
                truth.0.as_str(),
                SCALES[truth.1],
                best.0.as_str(),
                SCALES[best.1],
                found[0].distance,
                found[0].reasons.join(", ")
            ));
        }
    }
    let n = scans.len() as f64;
    let (family_rate, scale_rate) = (family as f64 / n, family_and_scale as f64 / n);
    println!(
        "leave-one-out over {n} scans: top-1 family {:.1} %, family and scale {:.1} %\n{}",
        100.0 * family_rate,
        100.0 * scale_rate,
        misses.join("\n")
    );
    assert!(family_rate >= 0.95, "family {family_rate}: {misses:#?}");
    assert!(
        scale_rate >= 0.80,
        "family and scale {scale_rate}: {misses:#?}"
    );
}

#[test]
fn a_rotated_scan_or_one_in_another_colour_matches_by_geometry() {
    let scratch = tempfile::tempdir().unwrap();
    let scans = scanned_families(scratch.path());
    let index = index_of(&scans);
    let weights = DistanceWeights::default();
    let mut failures = Vec::new();
    for (surface, scale) in [
        (Surface::Twill, 1.0),
        (Surface::FdmLayers, 1.4),
        (Surface::Jacquard, 0.7),
        (Surface::Sandpaper, 1.0),
    ] {
        let original = scan(surface, scale, SEEDS[0], &scratch.path().join("again"));
        let id = scans
            .iter()
            .position(|(_, s)| {
                s.info.content_hash == scan_record(&original, PathBuf::new()).info.content_hash
            })
            .unwrap() as i64
            + 1;
        // The sample itself turned a quarter on the stage and scanned again: its geometry
        // rendered turned, under the same ring (not the pixels of the scan permuted).
        let turned = scan_turned(
            surface,
            scale,
            SEEDS[0],
            90.0,
            &scratch.path().join("turned"),
        );
        let turned = scan_record(&turned, PathBuf::new());
        let found = index.search(&turned.descriptor, 2, &weights, None);
        let (truth, best) = (scans[id as usize - 1].0, scans[found[0].id as usize - 1].0);
        println!(
            "{} ×{scale} turned by 90°: {} at {:.3} (next {:.3}; its own record {}): {}",
            surface.as_str(),
            found[0].name,
            found[0].distance,
            found[1].distance,
            if found[0].id == id {
                "first"
            } else {
                "not first"
            },
            found[0].reasons.join(", ")
        );
        if best != truth {
            failures.push(format!("{} turned: {:?}", surface.as_str(), found[0]));
        }
        // The same geometry under another albedo: the channels swapped and darkened.
        let recoloured = Texture::new(
            original.height_field().clone(),
            original.normals().clone(),
            original.albedo().map(|&[r, g, b]| [0.6 * b, 0.8 * r, g]),
            original.provenance().clone(),
        )
        .unwrap();
        let recoloured = scan_record(&recoloured, PathBuf::new());
        let found = index.search(&recoloured.descriptor, 1, &weights, None);
        let (truth, best) = (scans[id as usize - 1].0, scans[found[0].id as usize - 1].0);
        println!(
            "{} ×{scale} recoloured: {} at {:.3} (geometry {:.3}, colour {:.3})",
            surface.as_str(),
            found[0].name,
            found[0].distance,
            found[0].geometry_distance,
            found[0].colour_distance
        );
        if best != truth {
            failures.push(format!("{} recoloured: {:?}", surface.as_str(), found[0]));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A small texture folder of `surface`, written as `reconstruct` writes one (without meshes).
fn texture_folder(surface: Surface, seed: u64, folder: &Path) {
    let texture = sample_surface(surface, 96, 72, 0.015, seed).unwrap();
    let options = ExportOptions {
        outputs: Outputs::ALL.with_meshes_only(MeshFormats::NONE),
        ..ExportOptions::default()
    };
    write_texture(
        folder,
        &texture,
        &Timings::default(),
        &options,
        &mut NoProgress,
    )
    .unwrap();
}

fn entry(material: &str) -> Entry {
    Entry {
        material: material.into(),
        ..Entry::default()
    }
}

#[test]
fn the_same_scan_is_refused_naming_its_record_and_a_moved_folder_is_relinked() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("swatches.mtlib");
    let mut library = Library::create(&path).unwrap();
    let folder = dir.path().join("denim");
    texture_folder(Surface::Twill, 1, &folder);
    let added = library.add(&folder, &entry("denim")).unwrap();
    assert_eq!((added.name.as_str(), added.relinked), ("denim", false));

    let again = library
        .add(
            &folder,
            &Entry {
                name: Some("denim again".into()),
                ..entry("denim")
            },
        )
        .unwrap_err()
        .to_string();
    assert!(
        again.contains("record `denim`") && again.contains("swatches.mtlib"),
        "{again}"
    );

    let moved = dir.path().join("archive-denim");
    std::fs::rename(&folder, &moved).unwrap();
    let relinked = library
        .add(
            &moved,
            &Entry {
                name: Some("ignored".into()),
                ..entry("denim")
            },
        )
        .unwrap();
    assert_eq!((relinked.name.as_str(), relinked.relinked), ("denim", true));
    let record = library.record("denim").unwrap();
    assert_eq!(record.scan.folder, std::path::absolute(&moved).unwrap());
    assert_eq!(library.len().unwrap(), 1);

    let other = dir.path().join("sand");
    texture_folder(Surface::Sandpaper, 1, &other);
    let taken = library
        .add(
            &other,
            &Entry {
                name: Some("denim".into()),
                ..entry("sandpaper")
            },
        )
        .unwrap_err()
        .to_string();
    assert!(
        taken.contains("a record named `denim` exists already"),
        "{taken}"
    );
    let missing = library.remove("no such").unwrap_err().to_string();
    assert!(missing.contains("no record named `no such`"), "{missing}");
}

/// A new library at `path` of 20 records of one small sandpaper scan (under 20 hashes).
fn library_of_20(path: &Path) -> Library {
    let mut library = Library::create(path).unwrap();
    let texture = sample_surface(Surface::Sandpaper, 96, 72, 0.015, 4).unwrap();
    let mut scan = scan_record(&texture, PathBuf::from("/scans/sand"));
    for i in 0..20 {
        scan.info.content_hash = format!("hash {i}");
        let entry = Entry {
            name: Some(format!("grain {i}")),
            ..entry("sandpaper")
        };
        library.insert(&scan, &entry).unwrap();
    }
    library
}

#[test]
fn a_truncated_library_file_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cut.mtlib");
    drop(library_of_20(&path));
    let length = std::fs::metadata(&path).unwrap().len();
    for cut in [length / 2, 60] {
        let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        file.set_len(cut).unwrap();
        drop(file);
        let error = Library::open(&path).unwrap_err();
        let message = error.to_string();
        assert!(matches!(error, Error::Format { .. }), "{error:?}");
        assert!(
            message.contains("cut.mtlib") && message.contains("truncated"),
            "{message}"
        );
    }
}

#[test]
fn a_damaged_page_inside_an_intact_file_is_found_by_the_check_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("damaged.mtlib");
    let library = library_of_20(&path);
    library.verify().unwrap();
    drop(library);
    // Garbage over one page in the middle: the file keeps its length and header.
    let mut bytes = std::fs::read(&path).unwrap();
    let middle = bytes.len() / 2 / 4096 * 4096;
    bytes[middle..middle + 4096].fill(0xA5);
    std::fs::write(&path, &bytes).unwrap();
    let message = match Library::open(&path) {
        Ok(library) => library.verify().unwrap_err().to_string(),
        Err(error) => error.to_string(),
    };
    assert!(message.contains("damaged.mtlib"), "{message}");
}

#[test]
fn a_foreign_file_is_not_a_library() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.mtlib");
    std::fs::write(&text, "swatches: denim, felt\n".repeat(20)).unwrap();
    let message = Library::open(&text).unwrap_err().to_string();
    assert!(
        message.contains("notes.mtlib") && message.contains("not a SQLite database"),
        "{message}"
    );
    let other = dir.path().join("other.sqlite");
    rusqlite::Connection::open(&other)
        .unwrap()
        .execute_batch("CREATE TABLE t (x); INSERT INTO t VALUES (1);")
        .unwrap();
    let message = Library::open(&other).unwrap_err().to_string();
    assert!(
        message.contains("other.sqlite") && message.contains("another program"),
        "{message}"
    );
    let missing = Library::open(&dir.path().join("none.mtlib")).unwrap_err();
    assert!(matches!(missing, Error::Io { .. }), "{missing:?}");
    let created = dir.path().join("new.mtlib");
    Library::create(&created).unwrap();
    let twice = Library::create(&created).unwrap_err().to_string();
    assert!(twice.contains("new.mtlib: exists already"), "{twice}");
}

/// Records each writer process adds.
const RECORDS_PER_WRITER: usize = 500;

#[test]
fn two_processes_adding_500_records_each_lose_none() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("shared.mtlib");
    drop(Library::create(&path).unwrap());
    let writers: Vec<_> = ["a", "b"]
        .iter()
        .map(|prefix| {
            // tests/src/bin/library_writer.rs
            Command::new(env!("CARGO_BIN_EXE_library-writer"))
                .arg(&path)
                .arg(prefix)
                .arg(RECORDS_PER_WRITER.to_string())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut writer in writers {
        assert!(writer.wait().unwrap().success());
    }
    let library = Library::open(&path).unwrap();
    let records = library.list().unwrap();
    assert_eq!(records.len(), 2 * RECORDS_PER_WRITER);
    for prefix in ["a", "b"] {
        let mine = records.iter().filter(|r| r.tags == [prefix]).count();
        assert_eq!(mine, RECORDS_PER_WRITER, "{prefix}");
    }
    assert_eq!(
        library.index().unwrap().entries().len(),
        2 * RECORDS_PER_WRITER
    );
}
