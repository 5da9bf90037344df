//! `microtexture bench --library`: k-nearest-neighbour search among 100 000 library records
//! (the in-memory matrix of `microtexture::library::search`) against a naive search that decodes
//! every record's descriptor from JSON and computes the distance per record, in the same run;
//! and adding a 640×480 scan (reading, analysis, thumbnail and the SQLite insert).
//!
//! The 100 000 descriptors are those of rendered scans of the four textures at three feature
//! scales, each repeated with its parameters, spectrum, lay and colour jittered (seeded), so the
//! matrix holds realistic values and missing bins.

use std::time::Instant;

use microtexture::export::{write_reconstruction, ExportOptions, MeshFormats, Outputs};
use microtexture::library::descriptor::Descriptor;
use microtexture::library::{DistanceWeights, Entry, IndexEntry, Library, Scan, SearchIndex};
use microtexture::pipeline::{reconstruct, ReconstructOptions};
use microtexture::sim::{write_capture, CaptureSpec, Rng, Surface};
use microtexture::{Capture, NoProgress, Timings};

use crate::ui::CliResult;

/// Records searched.
const RECORDS: usize = 100_000;
/// Matches asked for.
const K: usize = 10;

/// A reconstruction folder of `surface` at `scale` and `size` in `dir`.
fn scanned(
    surface: Surface,
    scale: f64,
    size: (usize, usize),
    dir: &std::path::Path,
) -> Result<std::path::PathBuf, Box<dyn std::error::Error>> {
    let label = format!("{}-{scale}-{}x{}", surface.as_str(), size.0, size.1);
    let capture_dir = dir.join(format!("{label}-capture"));
    let spec = CaptureSpec {
        surface,
        feature_scale: scale,
        width: size.0,
        height: size.1,
        ..CaptureSpec::default()
    };
    write_capture(&spec, &capture_dir, false)?;
    let out = dir.join(label);
    reconstructed(&capture_dir, &out)?;
    Ok(out)
}

/// Reconstructs `capture_dir` with the default options into `out`, every output but meshes.
pub(crate) fn reconstructed(
    capture_dir: &std::path::Path,
    out: &std::path::Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let capture = Capture::open(capture_dir)?;
    let reconstruction = reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress)?;
    let export = ExportOptions {
        outputs: Outputs::ALL.with_meshes_only(MeshFormats::NONE),
        ..ExportOptions::default()
    };
    write_reconstruction(
        out,
        &reconstruction,
        &Timings::default(),
        &export,
        &mut NoProgress,
    )?;
    Ok(())
}

fn jittered(base: &Descriptor, rng: &mut Rng) -> Descriptor {
    let mut d = base.clone();
    for (i, p) in d.parameters.iter_mut().enumerate() {
        *p = if i < 4 {
            *p * (0.15 * rng.normal()).exp()
        } else {
            *p + 0.05 * rng.normal()
        };
    }
    d.psd_log10
        .iter_mut()
        .for_each(|v| *v += 0.1 * rng.normal());
    d.angular.iter_mut().for_each(|v| *v += 0.05 * rng.normal());
    d.colour_lab
        .iter_mut()
        .for_each(|v| *v += 3.0 * rng.normal());
    d
}

pub fn library_bench(repeat: usize) -> CliResult {
    let scratch =
        std::env::temp_dir().join(format!("microtexture-bench-library-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    let result = run(repeat, &scratch);
    let _ = std::fs::remove_dir_all(&scratch);
    result
}

fn run(repeat: usize, scratch: &std::path::Path) -> CliResult {
    let mut bases = Vec::new();
    for surface in Surface::TEXTURES {
        for scale in [0.7, 1.0, 1.4] {
            let folder = scanned(surface, scale, (320, 240), scratch)?;
            bases.push(Scan::read(&folder)?.descriptor);
        }
    }
    let mut rng = Rng::new(7);
    let entries: Vec<IndexEntry> = (0..RECORDS)
        .map(|i| IndexEntry {
            id: i as i64,
            name: format!("record {i}"),
            material: Surface::TEXTURES[i % bases.len() / 3].as_str().to_string(),
            descriptor: jittered(&bases[i % bases.len()], &mut rng),
        })
        .collect();
    let json: Vec<String> = entries
        .iter()
        .map(|e| serde_json::to_string(&e.descriptor.to_values()).expect("numbers"))
        .collect();
    let start = Instant::now();
    let index = SearchIndex::new(entries);
    let build_ms = start.elapsed().as_secs_f64() * 1e3;
    let weights = DistanceWeights::default();
    let queries: Vec<Descriptor> = (0..repeat.max(1))
        .map(|q| jittered(&bases[q % bases.len()], &mut rng))
        .collect();
    let (mut fast_ms, mut naive_ms) = (f64::INFINITY, f64::INFINITY);
    for query in &queries {
        let start = Instant::now();
        let found = index.search(query, K, &weights, None);
        fast_ms = fast_ms.min(start.elapsed().as_secs_f64() * 1e3);
        let start = Instant::now();
        let mut naive: Vec<(f64, usize)> = json
            .iter()
            .enumerate()
            .map(|(i, text)| {
                // JSON has no NaN: missing values are null.
                let values: Vec<f64> = serde_json::from_str::<Vec<Option<f64>>>(text)
                    .expect("written above")
                    .into_iter()
                    .map(|v| v.unwrap_or(f64::NAN))
                    .collect();
                let record = Descriptor::from_values(&values).expect("written above");
                (index.distance(query, &record, &weights), i)
            })
            .collect();
        naive.sort_by(|a, b| a.0.total_cmp(&b.0));
        naive_ms = naive_ms.min(start.elapsed().as_secs_f64() * 1e3);
        if naive[0].1 as i64 != found[0].id {
            return Err(format!(
                "the naive search found record {} first, the index {}",
                naive[0].1, found[0].id
            )
            .into());
        }
    }
    println!(
        "library search, {RECORDS} records, k = {K}, best of {}: {fast_ms:.2} ms; \
         naive per-record JSON decoding {naive_ms:.1} ms ({:.0}× slower); index built in {build_ms:.0} ms",
        queries.len(),
        naive_ms / fast_ms
    );

    let folder = scanned(Surface::Twill, 1.0, (640, 480), scratch)?;
    let (mut read_ms, mut insert_ms, mut add_ms) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for round in 0..repeat.max(1) {
        let mut library = Library::create(&scratch.join(format!("add-{round}.mtlib")))?;
        let entry = Entry {
            material: "twill".into(),
            ..Entry::default()
        };
        let start = Instant::now();
        let scan = Scan::read(&folder)?;
        let read = start.elapsed().as_secs_f64() * 1e3;
        library.insert(&scan, &entry)?;
        let total = start.elapsed().as_secs_f64() * 1e3;
        read_ms = read_ms.min(read);
        insert_ms = insert_ms.min(total - read);
        add_ms = add_ms.min(total);
    }
    println!(
        "library add, 640×480 scan, best of {}: {add_ms:.0} ms: read + analysis \
         + descriptor + thumbnail {read_ms:.0} ms, SQLite insert {insert_ms:.1} ms",
        repeat.max(1)
    );
    open_large(repeat, &folder, scratch)
}

/// Opening a library of [`RECORDS`] records of a 640×480 scan's size (its analysis and
/// thumbnail, each under another name and hash), against the full integrity check.
fn open_large(repeat: usize, folder: &std::path::Path, scratch: &std::path::Path) -> CliResult {
    let path = scratch.join("large.mtlib");
    let mut library = Library::create(&path)?;
    let mut scan = Scan::read(folder)?;
    let start = Instant::now();
    for i in 0..RECORDS {
        scan.info.content_hash = format!("bench-{i}");
        let entry = Entry {
            name: Some(format!("record {i}")),
            material: "twill".into(),
            ..Entry::default()
        };
        library.insert(&scan, &entry)?;
    }
    let fill_s = start.elapsed().as_secs_f64();
    drop(library);
    let mib = std::fs::metadata(&path)?.len() as f64 / (1 << 20) as f64;
    let mut open_ms = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        let library = Library::open(&path)?;
        open_ms = open_ms.min(start.elapsed().as_secs_f64() * 1e3);
        drop(library);
    }
    let library = Library::open(&path)?;
    let start = Instant::now();
    library.verify()?;
    let verify_ms = start.elapsed().as_secs_f64() * 1e3;
    println!(
        "library open, {RECORDS} records ({mib:.0} MiB, filled in {fill_s:.0} s), best of {}: \
         {open_ms:.2} ms (header, application id, schema, a probe of the last pages); the full \
         `library check` (quick_check) {verify_ms:.0} ms",
        repeat.max(1)
    );
    Ok(())
}
