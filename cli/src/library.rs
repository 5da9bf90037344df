//! `microtexture library init|add|list|show|search|compare|trend|check|remove|export`: a material
//! library of scans in one SQLite file (`microtexture::library`).

use std::path::PathBuf;

use clap::{Args, Subcommand};
use microtexture::budget::{admit, PROCESS_BYTES};
use microtexture::formats::source::{header, source_files};
use microtexture::library::compare::compare_memory;
use microtexture::library::{
    add_memory, memory_of, search_memory, table, Comparison, DistanceWeights, Entry, Library, Trend,
};
use microtexture::staging::{write_bytes, FileClaim};
use serde_json::json;

use crate::ui::CliResult;

#[derive(Subcommand)]
pub enum LibraryCommand {
    /// Create a new, empty library file.
    Init {
        /// The library file to create (e.g. swatches.mtlib).
        db: PathBuf,
    },
    /// Analyse a texture folder and add it (a moved folder's record is relinked).
    Add {
        /// The library file.
        db: PathBuf,
        /// A reconstruction or remix folder (report.json, height.tiff, normals.tiff, albedo.png).
        folder: PathBuf,
        /// The material, e.g. "denim".
        #[arg(long)]
        material: String,
        /// The record's name, unique in the library (default: the folder's name).
        #[arg(long)]
        name: Option<String>,
        /// A tag (repeatable).
        #[arg(long = "tag")]
        tags: Vec<String>,
        /// Free notes.
        #[arg(long, default_value = "")]
        notes: String,
        /// The physical sample this scan is of (with --date).
        #[arg(long, requires = "date")]
        sample: Option<String>,
        /// The day of the scan, YYYY-MM-DD (with --sample).
        #[arg(long, requires = "sample")]
        date: Option<String>,
    },
    /// List the records.
    List {
        /// The library file.
        db: PathBuf,
        /// One JSON array instead of lines.
        #[arg(long)]
        json: bool,
    },
    /// One record in full: metadata, capture, parameters.
    Show {
        /// The library file.
        db: PathBuf,
        /// The record's name or id (#N).
        name: String,
        /// Write its thumbnail to this PNG file as well.
        #[arg(long)]
        thumbnail: Option<PathBuf>,
        /// Replace an existing thumbnail file.
        #[arg(long, requires = "thumbnail")]
        force: bool,
    },
    /// The records most like a texture folder, with the reasons.
    Search {
        /// The library file.
        db: PathBuf,
        /// The texture folder to match.
        #[arg(long)]
        like: PathBuf,
        /// How many matches.
        #[arg(long, default_value_t = 5)]
        k: usize,
        #[command(flatten)]
        weights: WeightArgs,
        /// JSON (each match's name, material, distance and reasons) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Read and check every page of the library file (opening checks only its structure).
    Check {
        /// The library file.
        db: PathBuf,
    },
    /// Remove a record.
    Remove {
        /// The library file.
        db: PathBuf,
        /// The record's name.
        name: String,
    },
    /// Register two scans of one sample and map their height difference B − A, with every
    /// parameter's change.
    Compare {
        /// The library file.
        db: PathBuf,
        /// The earlier scan: a record's name or id (#N), or a texture folder.
        a: String,
        /// The later scan: a record's name or id (#N), or a texture folder.
        b: String,
        /// Output folder: difference.tiff (mm), difference.png, compare.json.
        #[arg(long)]
        out: PathBuf,
        /// Replace an earlier comparison in --out.
        #[arg(long)]
        force: bool,
    },
    /// A sample's parameters over its dates: trend.csv and trend.png.
    Trend {
        /// The library file.
        db: PathBuf,
        /// The physical sample (as given to `library add --sample`).
        #[arg(long)]
        sample: String,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Replace an earlier trend in --out.
        #[arg(long)]
        force: bool,
    },
    /// Every record's parameters as CSV or JSON, for spreadsheets.
    Export {
        /// The library file.
        db: PathBuf,
        /// Write CSV to this file.
        #[arg(long, conflicts_with = "json", required_unless_present = "json")]
        csv: Option<PathBuf>,
        /// Write JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Replace an existing output file.
        #[arg(long)]
        force: bool,
    },
}

/// The distance's weights (`microtexture::library::search`).
#[derive(Args)]
pub struct WeightArgs {
    /// Weight of the z-scored ISO parameters.
    #[arg(long, default_value_t = DistanceWeights::default().parameters)]
    parameter_weight: f64,
    /// Weight of the radial PSD.
    #[arg(long, default_value_t = DistanceWeights::default().spectrum)]
    spectrum_weight: f64,
    /// Weight of the lay-aligned angular spectrum.
    #[arg(long, default_value_t = DistanceWeights::default().lay)]
    lay_weight: f64,
    /// Weight of the albedo's colour (0: geometry only).
    #[arg(long, default_value_t = DistanceWeights::default().colour)]
    colour_weight: f64,
}

/// The library file and SQLite's files beside it: inputs no output may replace.
fn inputs(db: &std::path::Path) -> Vec<PathBuf> {
    Library::files_of(db).into()
}

pub fn run(command: LibraryCommand) -> CliResult {
    match command {
        LibraryCommand::Init { db } => {
            Library::create(&db)?;
            eprintln!("created the library {}", db.display());
        }
        LibraryCommand::Add {
            db,
            folder,
            material,
            name,
            tags,
            notes,
            sample,
            date,
        } => {
            if let Some(memory) = memory_of(&folder, add_memory)? {
                admit(&memory.plus(PROCESS_BYTES))?;
            }
            let mut library = Library::open(&db)?;
            let entry = Entry {
                name,
                material,
                tags,
                notes,
                sample: sample.zip(date),
            };
            let added = library.add(&folder, &entry)?;
            if added.relinked {
                eprintln!(
                    "`{}` was in the library already; its folder is now {}",
                    added.name,
                    folder.display()
                );
            } else {
                eprintln!("added `{}`", added.name);
            }
        }
        LibraryCommand::List { db, json } => {
            let records = Library::open(&db)?.list()?;
            if json {
                let list: Vec<_> = records
                    .iter()
                    .map(|r| {
                        json!({
                            "id": r.id,
                            "name": r.name,
                            "material": r.material,
                            "tags": r.tags,
                            "sample": r.sample.as_ref().map(|s| &s.0),
                            "date": r.sample.as_ref().map(|s| &s.1),
                            "folder": r.folder.display().to_string(),
                        })
                    })
                    .collect();
                println!("{}", serde_json::to_string_pretty(&list)?);
            } else {
                for r in &records {
                    let tags = if r.tags.is_empty() {
                        String::new()
                    } else {
                        format!("  [{}]", r.tags.join(", "))
                    };
                    println!("{}\t{}{tags}  (#{})", r.name, r.material, r.id);
                }
                eprintln!("{} records", records.len());
            }
        }
        LibraryCommand::Show {
            db,
            name,
            thumbnail,
            force,
        } => {
            // The thumbnail's file is claimed before anything is read.
            let claim = thumbnail
                .map(|path| FileClaim::new(&path, force, inputs(&db)))
                .transpose()?;
            let library = Library::open(&db)?;
            let record = library.resolve(&name)?;
            if let Some(claim) = claim {
                write_bytes(&claim.path(), &library.thumbnail_png(&record.name)?)?;
                claim.commit()?;
            }
            let mut shown = record.to_json();
            shown["notes"] = json!(record.notes);
            println!("{}", serde_json::to_string_pretty(&shown)?);
        }
        LibraryCommand::Search {
            db,
            like,
            k,
            weights,
            json,
        } => {
            if k == 0 {
                return Err("--k: 0 matches asked for; expected 1 or more".into());
            }
            let weights = DistanceWeights {
                parameters: weights.parameter_weight,
                spectrum: weights.spectrum_weight,
                lay: weights.lay_weight,
                colour: weights.colour_weight,
            };
            let library = Library::open(&db)?;
            let records = library.len()?;
            let memory = memory_of(&like, |size, opening| search_memory(size, opening, records))?;
            if let Some(memory) = memory {
                admit(&memory.plus(PROCESS_BYTES))?;
            }
            let matches = library.search_like(&like, k, &weights)?;
            if json {
                let list: Vec<_> = matches
                    .iter()
                    .map(|m| {
                        json!({
                            "name": m.name,
                            "material": m.material,
                            "distance": m.distance,
                            "geometry_distance": m.geometry_distance,
                            "colour_distance": m.colour_distance,
                            "reasons": m.reasons,
                        })
                    })
                    .collect();
                println!("{}", serde_json::to_string_pretty(&list)?);
            } else {
                for (rank, m) in matches.iter().enumerate() {
                    println!(
                        "{}. {} ({})  distance {:.3} (geometry {:.3}, colour {:.3})\n   {}",
                        rank + 1,
                        m.name,
                        m.material,
                        m.distance,
                        m.geometry_distance,
                        m.colour_distance,
                        m.reasons.join("; ")
                    );
                }
            }
        }
        LibraryCommand::Check { db } => {
            let library = Library::open(&db)?;
            library.verify()?;
            eprintln!(
                "{}: {} records, every page and every record intact",
                db.display(),
                library.len()?
            );
        }
        LibraryCommand::Remove { db, name } => {
            Library::open(&db)?.remove(&name)?;
            eprintln!("removed `{name}`");
        }
        LibraryCommand::Compare {
            db,
            a,
            b,
            out,
            force,
        } => {
            let library = Library::open(&db)?;
            // Claimed before the work, never over the library or either scan's files.
            let scans = [library.folder_of(&a)?, library.folder_of(&b)?];
            if let (Some(a), Some(b)) = (header(&scans[0])?.size, header(&scans[1])?.size) {
                admit(&compare_memory(a, b).plus(PROCESS_BYTES))?;
            }
            let mut files: Vec<PathBuf> = Library::files_of(&db).into();
            for scan in &scans {
                files.extend(source_files(scan)?);
            }
            let claim = Comparison::claim(&out, force, &files)?;
            let comparison = library.compare(&a, &b)?;
            comparison.write_into(claim)?;
            let d = &comparison.difference;
            let [dx, dy] = d.registration.shift_px;
            let [mx, my] = d.registration.shift_mm();
            let largest = &d.statistics.largest;
            eprintln!(
                "`{}` → `{}`: shifted by ({dx:.3}, {dy:.3}) px = ({mx:.4}, {my:.4}) mm; over \
                 {}×{} px the difference has RMS {:.3} µm, its largest change {:.3} µm at \
                 ({:.3}, {:.3}) mm; wrote {}",
                comparison.a.label,
                comparison.b.label,
                d.overlap.size().0,
                d.overlap.size().1,
                d.statistics.rms_um,
                largest.value_um,
                largest.centroid_mm[0],
                largest.centroid_mm[1],
                out.display()
            );
        }
        LibraryCommand::Trend {
            db,
            sample,
            out,
            force,
        } => {
            let claim = Trend::claim(&out, force, inputs(&db))?;
            let trend = Library::open(&db)?.trend(&sample)?;
            trend.write_into(claim)?;
            eprintln!(
                "sample `{sample}`: {} scans; wrote {}",
                trend.records.len(),
                out.display()
            );
        }
        LibraryCommand::Export {
            db,
            csv,
            json,
            force,
        } => {
            // clap requires exactly one of the two; the file is claimed before the records are
            // read, and never over the library's own files.
            let path = csv.as_ref().or(json.as_ref()).expect("clap requires one");
            let claim = FileClaim::new(path, force, inputs(&db))?;
            let records = Library::open(&db)?.records()?;
            if csv.is_some() {
                write_bytes(&claim.path(), table::csv(&records).as_bytes())?;
            } else {
                microtexture::staging::write_json(&claim.path(), &table::json(&records))?;
            }
            claim.commit()?;
            eprintln!("exported {} records", records.len());
        }
    }
    Ok(())
}
