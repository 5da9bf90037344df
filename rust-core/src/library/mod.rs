//! A material library: a catalogue of scans in one SQLite file ([`schema`]), each record a
//! scan's metadata, analysis, [`descriptor`] and thumbnail ([`record`]), searched by similarity
//! with reasons ([`search`]) and exported for spreadsheets ([`table`]).
//!
//! Research anchors: materials classified from micro-geometry rather than from images, whose
//! filter responses move with the light (Kampouris et al., ECCV 2016, on photometric-stereo
//! height and gradient fields); perceived tactile similarity following statistical roughness
//! and the PSD rather than the exact topography (Sahli et al. 2020) — hence descriptors of
//! parameters and spectra, compared rotation-invariantly, with colour apart.
//!
//! **Adding** a texture folder analyses it (the default analysis: plane form, no S/L filter)
//! outside any transaction, then inserts the record in one `BEGIN IMMEDIATE` transaction.
//! A scan is identified by its content hash ([`record`] module doc): adding one that is in the
//! library already is refused naming the record — unless the record's folder no longer holds
//! it (the folder was moved or renamed), in which case the record is **relinked** to the new
//! folder ([`Added::relinked`]). So `library add` on a moved folder finds it again.

pub mod compare;
pub mod descriptor;
pub mod record;
pub mod schema;
pub mod search;
pub mod table;
pub mod trend;

use std::path::{Path, PathBuf};

use rusqlite::{params, Connection, OptionalExtension, TransactionBehavior};

use crate::analysis::{analyze, AnalysisOptions};
use crate::error::{Error, Result};
use crate::texture::Texture;
pub use compare::{Comparison, ParameterChange, Side};
use descriptor::Descriptor;
pub use record::{Entry, Record, Scan, ScanInfo};
use schema::sqlite_error;
pub use search::{DistanceWeights, IndexEntry, Match, SearchIndex};
pub use trend::Trend;

/// An open library (one connection; open one per thread or process).
#[derive(Debug)]
pub struct Library {
    connection: Connection,
    path: PathBuf,
}

/// What [`Library::add`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Added {
    /// The record's id.
    pub id: i64,
    /// The record's name.
    pub name: String,
    /// The scan was in the library already, and its record now points to the new folder.
    pub relinked: bool,
}

/// One line of [`Library::list`].
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The record's id.
    pub id: i64,
    /// Its name.
    pub name: String,
    /// Its material.
    pub material: String,
    /// Its tags, sorted.
    pub tags: Vec<String>,
    /// The physical sample and the scan's date.
    pub sample: Option<(String, String)>,
    /// Its texture folder.
    pub folder: PathBuf,
}

const RECORD_COLUMNS: &str = "id, name, material, notes, sample, date, added_utc, folder, \
     content_hash, width, height, pixel_size_mm, capture_json, analysis_json";

impl Library {
    /// Creates a new, empty library file at `path` (never replacing a file).
    pub fn create(path: &Path) -> Result<Library> {
        Ok(Library {
            connection: schema::create(path)?,
            path: path.to_owned(),
        })
    }

    /// Opens the library at `path`, checked and migrated ([`schema`] module doc).
    pub fn open(path: &Path) -> Result<Library> {
        Ok(Library {
            connection: schema::open(path)?,
            path: path.to_owned(),
        })
    }

    /// Reads and checks every page of the file (`PRAGMA quick_check`; [`schema`] module doc):
    /// what [`Library::open`] leaves out to stay fast on large libraries.
    pub fn verify(&self) -> Result<()> {
        schema::verify(&self.connection, &self.path)
    }

    /// The library file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn error(&self, message: String) -> Error {
        Error::Library {
            path: self.path.clone(),
            message,
        }
    }

    fn sqlite(&self) -> impl Fn(rusqlite::Error) -> Error + '_ {
        |e| sqlite_error(&self.path, e)
    }

    /// Reads and analyses the texture folder `folder` and adds it as `entry` (module doc).
    pub fn add(&mut self, folder: &Path, entry: &Entry) -> Result<Added> {
        let name = record::checked_name(entry, folder)?;
        let scan = Scan::read(folder)?;
        self.insert(
            &scan,
            &Entry {
                name: Some(name),
                ..entry.clone()
            },
        )
    }

    /// Adds a scan read and analysed already ([`Scan::read`], [`Scan::from_analysis`]): the
    /// transaction of [`Library::add`]. `entry.name` defaults to the scan folder's name.
    pub fn insert(&mut self, scan: &Scan, entry: &Entry) -> Result<Added> {
        let info = &scan.info;
        let name = record::checked_name(entry, &info.folder)?;
        let path = self.path.clone();
        let sqlite = |e| sqlite_error(&path, e);
        let transaction = self
            .connection
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(sqlite)?;
        let existing: Option<(i64, String, String)> = transaction
            .query_row(
                "SELECT id, name, folder FROM records WHERE content_hash = ?1",
                [&info.content_hash],
                |row| Ok((row.get(0)?, row.get(1)?, row.get(2)?)),
            )
            .optional()
            .map_err(sqlite)?;
        let folder = info.folder.display().to_string();
        if let Some((id, existing_name, existing_folder)) = existing {
            let still_there = Path::new(&existing_folder).join("height.tiff").is_file();
            if existing_folder == folder || still_there {
                return Err(Error::Library {
                    path,
                    message: format!(
                        "{}: this scan is in the library already, as record `{existing_name}` (folder {existing_folder})",
                        info.folder.display()
                    ),
                });
            }
            transaction
                .execute(
                    "UPDATE records SET folder = ?1 WHERE id = ?2",
                    params![folder, id],
                )
                .map_err(sqlite)?;
            transaction.commit().map_err(sqlite)?;
            return Ok(Added {
                id,
                name: existing_name,
                relinked: true,
            });
        }
        let taken: bool = transaction
            .query_row(
                "SELECT EXISTS(SELECT 1 FROM records WHERE name = ?1)",
                [&name],
                |r| r.get(0),
            )
            .map_err(sqlite)?;
        if taken {
            return Err(Error::Library {
                path,
                message: format!(
                    "a record named `{name}` exists already; choose another name (--name)"
                ),
            });
        }
        let (sample, date) = entry.sample.clone().unzip();
        transaction
            .execute(
                "INSERT INTO records (name, material, notes, sample, date, added_utc, folder, \
                 content_hash, width, height, pixel_size_mm, capture_json, analysis_json, \
                 descriptor, thumbnail_png) VALUES (?1, ?2, ?3, ?4, ?5, datetime('now'), ?6, ?7, \
                 ?8, ?9, ?10, ?11, ?12, ?13, ?14)",
                params![
                    name,
                    entry.material,
                    entry.notes,
                    sample,
                    date,
                    folder,
                    info.content_hash,
                    info.size.0 as i64,
                    info.size.1 as i64,
                    info.pixel_size_mm,
                    info.capture.to_string(),
                    info.analysis.to_string(),
                    scan.descriptor.to_bytes(),
                    scan.thumbnail_png,
                ],
            )
            .map_err(sqlite)?;
        let id = transaction.last_insert_rowid();
        for tag in &entry.tags {
            transaction
                .execute(
                    "INSERT OR IGNORE INTO tags (record_id, tag) VALUES (?1, ?2)",
                    params![id, tag],
                )
                .map_err(sqlite)?;
        }
        transaction.commit().map_err(sqlite)?;
        Ok(Added {
            id,
            name,
            relinked: false,
        })
    }

    /// The id of the record named `name`, or an error naming it.
    fn id_of(&self, name: &str) -> Result<i64> {
        self.connection
            .query_row("SELECT id FROM records WHERE name = ?1", [name], |r| {
                r.get(0)
            })
            .optional()
            .map_err(self.sqlite())?
            .ok_or_else(|| self.error(format!("no record named `{name}` (see `library list`)")))
    }

    fn tags(&self, id: i64) -> Result<Vec<String>> {
        let mut statement = self
            .connection
            .prepare_cached("SELECT tag FROM tags WHERE record_id = ?1 ORDER BY tag")
            .map_err(self.sqlite())?;
        let tags = statement
            .query_map([id], |r| r.get(0))
            .map_err(self.sqlite())?
            .collect::<rusqlite::Result<Vec<String>>>()
            .map_err(self.sqlite())?;
        Ok(tags)
    }

    /// Every record, by name.
    pub fn list(&self) -> Result<Vec<Summary>> {
        let mut statement = self
            .connection
            .prepare("SELECT id, name, material, sample, date, folder FROM records ORDER BY name")
            .map_err(self.sqlite())?;
        let rows = statement
            .query_map([], |r| {
                let sample: Option<String> = r.get(3)?;
                let date: Option<String> = r.get(4)?;
                Ok(Summary {
                    id: r.get(0)?,
                    name: r.get(1)?,
                    material: r.get(2)?,
                    tags: Vec::new(),
                    sample: sample.zip(date),
                    folder: PathBuf::from(r.get::<_, String>(5)?),
                })
            })
            .map_err(self.sqlite())?
            .collect::<rusqlite::Result<Vec<Summary>>>()
            .map_err(self.sqlite())?;
        rows.into_iter()
            .map(|mut summary| {
                summary.tags = self.tags(summary.id)?;
                Ok(summary)
            })
            .collect()
    }

    /// Every record in full, by name.
    pub fn records(&self) -> Result<Vec<Record>> {
        self.query_records("ORDER BY name", [])
    }

    /// The records of the physical sample `sample`, by date (then name).
    pub fn records_of_sample(&self, sample: &str) -> Result<Vec<Record>> {
        self.query_records("WHERE sample = ?1 ORDER BY date, name", [sample])
    }

    /// The samples named in the library, sorted.
    pub fn samples(&self) -> Result<Vec<String>> {
        let mut statement = self
            .connection
            .prepare("SELECT DISTINCT sample FROM records WHERE sample IS NOT NULL ORDER BY sample")
            .map_err(self.sqlite())?;
        let samples = statement
            .query_map([], |r| r.get(0))
            .map_err(self.sqlite())?
            .collect::<rusqlite::Result<Vec<String>>>()
            .map_err(self.sqlite())?;
        Ok(samples)
    }

    fn query_records(
        &self,
        clause: &str,
        parameters: impl rusqlite::Params,
    ) -> Result<Vec<Record>> {
        let mut statement = self
            .connection
            .prepare(&format!("SELECT {RECORD_COLUMNS} FROM records {clause}"))
            .map_err(self.sqlite())?;
        let rows = statement
            .query_map(parameters, |r| self.record_of(r))
            .map_err(self.sqlite())?
            .collect::<rusqlite::Result<Vec<Record>>>()
            .map_err(self.sqlite())?;
        rows.into_iter()
            .map(|mut record| {
                record.tags = self.tags(record.id)?;
                Ok(record)
            })
            .collect()
    }

    fn record_of(&self, r: &rusqlite::Row<'_>) -> rusqlite::Result<Record> {
        let json = |at: usize| -> rusqlite::Result<serde_json::Value> {
            let text: String = r.get(at)?;
            serde_json::from_str(&text).map_err(|e| {
                rusqlite::Error::FromSqlConversionFailure(
                    at,
                    rusqlite::types::Type::Text,
                    Box::new(e),
                )
            })
        };
        let sample: Option<String> = r.get(4)?;
        let date: Option<String> = r.get(5)?;
        Ok(Record {
            id: r.get(0)?,
            name: r.get(1)?,
            material: r.get(2)?,
            tags: Vec::new(),
            notes: r.get(3)?,
            sample: sample.zip(date),
            added_utc: r.get(6)?,
            scan: ScanInfo {
                folder: PathBuf::from(r.get::<_, String>(7)?),
                content_hash: r.get(8)?,
                size: (r.get::<_, i64>(9)? as usize, r.get::<_, i64>(10)? as usize),
                pixel_size_mm: r.get(11)?,
                capture: json(12)?,
                analysis: json(13)?,
            },
        })
    }

    /// The record named `name`.
    pub fn record(&self, name: &str) -> Result<Record> {
        self.record_by_id(self.id_of(name)?)
    }

    /// The record `reference` names: the record of that name, else the record of that id
    /// (`12` or `#12`, as [`Summary::id`]), else an error naming it.
    pub fn resolve(&self, reference: &str) -> Result<Record> {
        if let Ok(record) = self.record(reference) {
            return Ok(record);
        }
        let id = reference
            .strip_prefix('#')
            .unwrap_or(reference)
            .parse::<i64>();
        let exists = |id: i64| -> Result<bool> {
            self.connection
                .query_row(
                    "SELECT EXISTS(SELECT 1 FROM records WHERE id = ?1)",
                    [id],
                    |r| r.get(0),
                )
                .map_err(self.sqlite())
        };
        match id {
            Ok(id) if exists(id)? => self.record_by_id(id),
            _ => Err(self.error(format!(
                "no record named `{reference}` and no record with that id (see `library list`)"
            ))),
        }
    }

    fn record_by_id(&self, id: i64) -> Result<Record> {
        let mut record = self
            .connection
            .query_row(
                &format!("SELECT {RECORD_COLUMNS} FROM records WHERE id = ?1"),
                [id],
                |r| self.record_of(r),
            )
            .map_err(self.sqlite())?;
        record.tags = self.tags(id)?;
        Ok(record)
    }

    /// The thumbnail of the record named `name`, PNG.
    pub fn thumbnail_png(&self, name: &str) -> Result<Vec<u8>> {
        let id = self.id_of(name)?;
        self.connection
            .query_row(
                "SELECT thumbnail_png FROM records WHERE id = ?1",
                [id],
                |r| r.get(0),
            )
            .map_err(self.sqlite())
    }

    /// Removes the record named `name` (and its tags).
    pub fn remove(&mut self, name: &str) -> Result<()> {
        let id = self.id_of(name)?;
        self.connection
            .execute("DELETE FROM records WHERE id = ?1", [id])
            .map_err(self.sqlite())?;
        Ok(())
    }

    /// The number of records.
    pub fn len(&self) -> Result<usize> {
        self.connection
            .query_row("SELECT COUNT(*) FROM records", [], |r| r.get::<_, i64>(0))
            .map(|n| n as usize)
            .map_err(self.sqlite())
    }

    /// Whether the library has no record.
    pub fn is_empty(&self) -> Result<bool> {
        Ok(self.len()? == 0)
    }

    /// The search index of every record, z-scored over them now.
    pub fn index(&self) -> Result<SearchIndex> {
        let mut statement = self
            .connection
            .prepare("SELECT id, name, material, descriptor FROM records")
            .map_err(self.sqlite())?;
        let entries = statement
            .query_map([], |r| {
                let bytes: Vec<u8> = r.get(3)?;
                Ok((r.get::<_, i64>(0)?, r.get(1)?, r.get(2)?, bytes))
            })
            .map_err(self.sqlite())?
            .map(|row| {
                let (id, name, material, bytes): (i64, String, String, Vec<u8>) =
                    row.map_err(self.sqlite())?;
                let descriptor = Descriptor::from_bytes(&bytes).ok_or_else(|| {
                    self.error(format!("record `{name}`: its descriptor is damaged"))
                })?;
                Ok(IndexEntry {
                    id,
                    name,
                    material,
                    descriptor,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(SearchIndex::new(entries))
    }

    /// The `k` records most like the texture folder `folder` (read and analysed now), nearest
    /// first; the scan itself is left out when it is in the library.
    pub fn search_like(
        &self,
        folder: &Path,
        k: usize,
        weights: &DistanceWeights,
    ) -> Result<Vec<Match>> {
        weights.check()?;
        let scan = Scan::read(folder)?;
        self.search_descriptor(&scan.descriptor, &scan.info.content_hash, k, weights)
    }

    /// The `k` records most like `texture` (analysed now, as [`Scan::read`] analyses a folder),
    /// nearest first; the texture itself is left out when it is in the library (by its content
    /// hash: a texture read from a record's folder is that record). For callers that hold the
    /// texture (the C ABI, Grasshopper).
    pub fn search_texture(
        &self,
        texture: &Texture,
        k: usize,
        weights: &DistanceWeights,
    ) -> Result<Vec<Match>> {
        weights.check()?;
        let analysis = analyze(texture, &AnalysisOptions::default())?;
        let descriptor = Descriptor::new(&analysis, texture);
        self.search_descriptor(&descriptor, &record::content_hash(texture), k, weights)
    }

    /// The search of [`Library::search_like`] for a descriptor, leaving out the record whose
    /// content hash is `content_hash`.
    fn search_descriptor(
        &self,
        descriptor: &Descriptor,
        content_hash: &str,
        k: usize,
        weights: &DistanceWeights,
    ) -> Result<Vec<Match>> {
        let itself: Option<i64> = self
            .connection
            .query_row(
                "SELECT id FROM records WHERE content_hash = ?1",
                [content_hash],
                |r| r.get(0),
            )
            .optional()
            .map_err(self.sqlite())?;
        Ok(self.index()?.search(descriptor, k, weights, itself))
    }
}
