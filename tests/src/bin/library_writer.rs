//! A second process for `tests/library.rs`: adds `COUNT` records of one rendered twill to the
//! library `DB`, each with its own content hash `PREFIX-i`, name `PREFIX i` and tag `PREFIX`,
//! so that two of these writing at once show whether the library loses a record.
//!
//! Usage: `library-writer DB PREFIX COUNT`.

use std::path::{Path, PathBuf};

use microtexture::analysis::{analyze, AnalysisOptions};
use microtexture::library::{Entry, Library, Scan};
use microtexture::sim::{sample_surface, Surface};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [db, prefix, count] = &args[..] else {
        eprintln!("usage: library-writer DB PREFIX COUNT");
        std::process::exit(2);
    };
    let count: usize = count.parse().expect("COUNT is a number");
    let mut library = Library::open(Path::new(db)).unwrap();
    let texture = sample_surface(Surface::Twill, 64, 48, 0.015, 1).unwrap();
    let analysis = analyze(&texture, &AnalysisOptions::default()).unwrap();
    let mut scan = Scan::from_analysis(
        &texture,
        &analysis,
        PathBuf::from(format!("/scans/{prefix}")),
        serde_json::json!({}),
    )
    .unwrap();
    for i in 0..count {
        scan.info.content_hash = format!("{prefix}-{i}");
        library
            .insert(
                &scan,
                &Entry {
                    name: Some(format!("{prefix} {i}")),
                    tags: vec![prefix.to_string()],
                    material: "twill".into(),
                    ..Entry::default()
                },
            )
            .unwrap();
    }
}
