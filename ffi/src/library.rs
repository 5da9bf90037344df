//! Material libraries (`microtexture::library`): a catalogue of scans in one SQLite file, opened
//! as an `mt_library`; records added from texture folders, listed or found by name as an
//! `mt_library_records` (metadata, key ISO parameters, the record's JSON, its thumbnail, its
//! texture), searched by similarity into an `mt_library_matches` (distances and reasons), removed,
//! and exported as CSV or JSON.
//!
//! Strings of a records or matches handle are borrowed: NUL-terminated UTF-8 owned by the handle,
//! valid until it is freed.

use std::ffi::{c_char, CString};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

use microtexture_core::formats::source::{open_complete_texture, OpenOptions};
use microtexture_core::library::{table, DistanceWeights, Entry, Library, Match, Record};

use crate::c_enum::{checked_c_enum, CEnum};
use crate::handle::{self, copy_out, Handle, Out};
use crate::status::{boundary, fields, guard, mt_status, Failure, FfiResult};
use crate::texture::mt_texture;

/// An open material library file. Calls on one library are serialised (it holds one SQLite
/// connection); two libraries — in one process or two — may open the same file and write at
/// once. Free with `mt_library_free`.
pub struct mt_library {
    _private: [u8; 0],
}

impl Handle for mt_library {
    type Rust = Mutex<Library>;
}

/// What the caller says about a scan it adds. Strings are NUL-terminated UTF-8.
#[repr(C)]
pub struct mt_library_entry {
    /// The record's name, unique in its library; NULL: the folder's name.
    pub name: *const c_char,
    /// The material, e.g. "denim" (required).
    pub material: *const c_char,
    /// `tag_count` tags (NULL when `tag_count` is 0).
    pub tags: *const *const c_char,
    /// Number of `tags`.
    pub tag_count: usize,
    /// Free notes; NULL: none.
    pub notes: *const c_char,
    /// The physical sample the scan is of (with `date`); NULL: none.
    pub sample: *const c_char,
    /// The day of the scan, `YYYY-MM-DD` (with `sample`); NULL: none.
    pub date: *const c_char,
}

/// What `mt_library_add` did.
#[repr(C)]
pub struct mt_library_added {
    /// The record's id.
    pub id: i64,
    /// 1: the scan was in the library already and its record now points to the new folder (the
    /// folder was moved); 0: a new record.
    pub relinked: u8,
}

/// Records of a library (`mt_library_list`, `mt_library_find`), read when the handle was made,
/// with their thumbnails. Immutable; free with `mt_library_records_free`.
pub struct mt_library_records {
    _private: [u8; 0],
}

impl Handle for mt_library_records {
    type Rust = Vec<RecordText>;
}

/// One record of an `mt_library_records`. Strings and the tag array belong to the records
/// handle. Parameters of the record's default analysis (plane form, no S/L filter) are NaN where
/// undefined.
#[repr(C)]
pub struct mt_library_record {
    /// Its id in the library.
    pub id: i64,
    /// Its unique name.
    pub name: *const c_char,
    /// Its material.
    pub material: *const c_char,
    /// Its tags, sorted.
    pub tags: *const *const c_char,
    /// Number of `tags`.
    pub tag_count: usize,
    /// Free notes ("" for none).
    pub notes: *const c_char,
    /// The physical sample; NULL for none.
    pub sample: *const c_char,
    /// The day of the scan, `YYYY-MM-DD`; NULL without a sample.
    pub date: *const c_char,
    /// When it was added, UTC, `YYYY-MM-DD HH:MM:SS`.
    pub added_utc: *const c_char,
    /// Its texture folder, absolute.
    pub folder: *const c_char,
    /// SHA-256 of its maps, hex.
    pub content_hash: *const c_char,
    /// Map width, pixels.
    pub width: usize,
    /// Map height, pixels.
    pub height: usize,
    /// Pixel size, mm.
    pub pixel_size_mm: f64,
    /// Arithmetic mean height, µm.
    pub sa_um: f64,
    /// Root-mean-square height, µm.
    pub sq_um: f64,
    /// Skewness.
    pub ssk: f64,
    /// Kurtosis.
    pub sku: f64,
    /// Maximum height, µm.
    pub sz_um: f64,
    /// Root-mean-square gradient.
    pub sdq: f64,
    /// Autocorrelation length, mm.
    pub sal_mm: f64,
    /// Texture aspect ratio.
    pub str: f64,
    /// Wavelength of the strongest spectral peak, mm.
    pub dominant_period_mm: f64,
    /// The lay, degrees 0..180.
    pub lay_direction_deg: f64,
    /// Slope of log PSD against log |f|.
    pub psd_slope: f64,
    /// Bytes of its thumbnail PNG (`mt_library_records_copy_thumbnail_png`).
    pub thumbnail_png_bytes: usize,
    /// The record in full as JSON — every parameter, the spectrum's summary, the capture
    /// metadata: what `microtexture library show` prints.
    pub json: *const c_char,
}

/// A record's text as C strings, its numbers and thumbnail (the Rust side of one
/// `mt_library_record`).
pub(crate) struct RecordText {
    id: i64,
    name: CString,
    material: CString,
    tags: Vec<CString>,
    tag_pointers: Vec<*const c_char>,
    notes: CString,
    sample: Option<(CString, CString)>,
    added_utc: CString,
    folder: PathBuf,
    folder_text: CString,
    content_hash: CString,
    size: (usize, usize),
    pixel_size_mm: f64,
    parameters: [f64; KEY_PARAMETERS.len()],
    thumbnail_png: Vec<u8>,
    json: CString,
}

/// The `analysis.json` names of `mt_library_record`'s parameters, in its order (the last three
/// from the spectrum's summary).
const KEY_PARAMETERS: [&str; 11] = [
    "Sa_um",
    "Sq_um",
    "Ssk",
    "Sku",
    "Sz_um",
    "Sdq",
    "Sal_mm",
    "Str",
    "dominant_period_mm",
    "lay_direction_deg",
    "psd_slope",
];
const SUMMARY_FROM: usize = 8;

/// `text` as a C string; a NUL inside is an error naming `what`.
fn c_string(text: &str, what: &str) -> FfiResult<CString> {
    CString::new(text).map_err(|_| {
        Failure::new(
            mt_status::Other,
            format!("{what} holds a NUL character, which a C string cannot carry"),
        )
    })
}

impl RecordText {
    fn new(record: Record, thumbnail_png: Vec<u8>) -> FfiResult<RecordText> {
        let what = |field: &str| format!("record `{}`: its {field}", record.name);
        let tags = record
            .tags
            .iter()
            .map(|t| c_string(t, &what("tag")))
            .collect::<FfiResult<Vec<_>>>()?;
        let analysis = &record.scan.analysis;
        let parameters = std::array::from_fn(|i| {
            let group = if i < SUMMARY_FROM {
                &analysis["parameters"]
            } else {
                &analysis["spectrum"]["summary"]
            };
            group[KEY_PARAMETERS[i]].as_f64().unwrap_or(f64::NAN)
        });
        let sample = match &record.sample {
            Some((sample, date)) => Some((
                c_string(sample, &what("sample"))?,
                c_string(date, &what("date"))?,
            )),
            None => None,
        };
        Ok(RecordText {
            id: record.id,
            name: c_string(&record.name, &what("name"))?,
            material: c_string(&record.material, &what("material"))?,
            tag_pointers: tags.iter().map(|t| t.as_ptr()).collect(),
            tags,
            notes: c_string(&record.notes, &what("notes"))?,
            sample,
            added_utc: c_string(&record.added_utc, &what("date added"))?,
            folder_text: c_string(&record.scan.folder.display().to_string(), &what("folder"))?,
            folder: record.scan.folder.clone(),
            content_hash: c_string(&record.scan.content_hash, &what("content hash"))?,
            size: record.scan.size,
            pixel_size_mm: record.scan.pixel_size_mm,
            parameters,
            thumbnail_png,
            json: c_string(&record.to_json().to_string(), &what("JSON"))?,
        })
    }
}

/// The `k` records nearest a query (`mt_library_search_folder`, `mt_library_search_texture`),
/// nearest first. Immutable; free with `mt_library_matches_free`.
pub struct mt_library_matches {
    _private: [u8; 0],
}

impl Handle for mt_library_matches {
    type Rust = Vec<MatchText>;
}

/// One match of an `mt_library_matches`; strings and the reason array belong to the matches
/// handle.
#[repr(C)]
pub struct mt_library_match {
    /// The record's id.
    pub id: i64,
    /// The record's name (`mt_library_find` gives its thumbnail and texture).
    pub name: *const c_char,
    /// Its material.
    pub material: *const c_char,
    /// The distance: √(geometry² + colour²) of `microtexture::library::search`.
    pub distance: f64,
    /// Its geometry part.
    pub geometry_distance: f64,
    /// Its colour part.
    pub colour_distance: f64,
    /// What agrees and differs most, in words with units ("Sq 12 % higher (…)").
    pub reasons: *const *const c_char,
    /// Number of `reasons`.
    pub reason_count: usize,
}

/// A match's text as C strings (the Rust side of one `mt_library_match`).
pub(crate) struct MatchText {
    found: Match,
    name: CString,
    material: CString,
    reasons: Vec<CString>,
    reason_pointers: Vec<*const c_char>,
}

impl MatchText {
    fn new(found: Match) -> FfiResult<MatchText> {
        let what = |field: &str| format!("match `{}`: its {field}", found.name);
        let reasons = found
            .reasons
            .iter()
            .map(|r| c_string(r, &what("reason")))
            .collect::<FfiResult<Vec<_>>>()?;
        Ok(MatchText {
            name: c_string(&found.name, &what("name"))?,
            material: c_string(&found.material, &what("material"))?,
            reason_pointers: reasons.iter().map(|r| r.as_ptr()).collect(),
            reasons,
            found,
        })
    }
}

/// How to search; start from `mt_search_options_default()`.
#[repr(C)]
pub struct mt_search_options {
    /// How many matches (≥ 1).
    pub k: usize,
    /// Weight of the z-scored ISO parameters (finite, ≥ 0).
    pub parameter_weight: f64,
    /// Weight of the radial PSD.
    pub spectrum_weight: f64,
    /// Weight of the lay-aligned angular spectrum.
    pub lay_weight: f64,
    /// Weight of the albedo's colour and contrast (0: geometry only).
    pub colour_weight: f64,
}

/// The file format of `mt_library_export`.
#[repr(u32)]
#[derive(Clone, Copy)]
pub enum mt_library_format {
    /// CSV (RFC 4180, one header line; units in the column names).
    Csv = 0,
    /// JSON (format `microtexture-library-export/1`).
    Json = 1,
}
checked_c_enum!(mt_library_format, [Csv, Json]);

fn locked(library: &Mutex<Library>) -> MutexGuard<'_, Library> {
    // A panic while locked was caught at the boundary; SQLite rolled back what it left.
    library
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Creates a new, empty library file at `path` (NUL-terminated UTF-8; an existing file is never
/// replaced: `MT_STATUS_LIBRARY`). On success `*out_library` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_create(
    path: *const c_char,
    out_library: *mut *mut mt_library,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_library, "out_library")?;
        let path = handle::path(path, "path")?;
        out.write(handle::into_raw(Mutex::new(Library::create(&path)?)));
        Ok(())
    })
}

/// Opens the library file at `path` (NUL-terminated UTF-8), checked and migrated: a foreign,
/// truncated or damaged file is `MT_STATUS_FORMAT`, a missing one `MT_STATUS_IO`, each naming
/// it. On success `*out_library` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_open(
    path: *const c_char,
    out_library: *mut *mut mt_library,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_library, "out_library")?;
        let path = handle::path(path, "path")?;
        out.write(handle::into_raw(Mutex::new(Library::open(&path)?)));
        Ok(())
    })
}

/// A required NUL-terminated UTF-8 string argument.
unsafe fn text(text: *const c_char, name: &str) -> FfiResult<String> {
    // SAFETY: NULL or NUL-terminated, by the caller's contract.
    unsafe { handle::optional_text(text, name) }?.ok_or_else(|| handle::null(name))
}

/// The entry the caller describes; errors name its fields.
unsafe fn to_entry(entry: &mt_library_entry) -> FfiResult<Entry> {
    // SAFETY (each call): the caller's strings are NULL or NUL-terminated.
    let optional = |text: *const c_char, field: &str| unsafe {
        handle::optional_text(text, &format!("entry.{field}"))
    };
    let tags = if entry.tag_count == 0 {
        Vec::new()
    } else if entry.tags.is_null() {
        return Err(handle::null("entry.tags"));
    } else {
        // SAFETY: the caller gives `tag_count` pointers at `tags`.
        let pointers = unsafe { std::slice::from_raw_parts(entry.tags, entry.tag_count) };
        pointers
            .iter()
            .enumerate()
            // SAFETY: as above.
            .map(|(i, &tag)| unsafe { text(tag, &format!("entry.tags[{i}]")) })
            .collect::<FfiResult<Vec<_>>>()?
    };
    let sample = match (
        optional(entry.sample, "sample")?,
        optional(entry.date, "date")?,
    ) {
        (Some(sample), Some(date)) => Some((sample, date)),
        (None, None) => None,
        (Some(_), None) => {
            return Err(Failure::invalid(
                "`entry.sample` is set without `entry.date`: a sample's scan needs its day",
            ))
        }
        (None, Some(_)) => {
            return Err(Failure::invalid(
                "`entry.date` is set without `entry.sample`: the date is of a sample's scan",
            ))
        }
    };
    Ok(Entry {
        name: optional(entry.name, "name")?,
        // SAFETY: as above.
        material: unsafe { text(entry.material, "entry.material") }?,
        tags,
        notes: optional(entry.notes, "notes")?.unwrap_or_default(),
        sample,
    })
}

/// Reads and analyses the texture folder `folder` (NUL-terminated UTF-8; a reconstruction or
/// remix folder) and adds it as `entry` says — what `microtexture library add` does: the same scan
/// twice is refused naming its record (`MT_STATUS_LIBRARY`), unless that record's folder no longer
/// holds it, when the record is relinked to `folder`. Bad entry fields are `MT_STATUS_PARAMETER`
/// naming them. On success `*out_added` receives the record's id.
///
/// An `mt_texture` in memory is added by writing it first (`mt_texture_write`): a record is
/// known by the content hash of its folder's maps, which is what the library reads back.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_add(
    library: *mut mt_library,
    folder: *const c_char,
    entry: *const mt_library_entry,
    out_added: *mut mt_library_added,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_added, "out_added")?;
        let library = handle::borrow(library, "library")?;
        let folder = handle::path(folder, "folder")?;
        let entry = to_entry(handle::input(entry, "entry")?)?;
        let added = locked(library)
            .add(&folder, &entry)
            .map_err(|e| fields(e, "entry", &[("tag", "`entry.tags`")]))?;
        out.write(mt_library_added {
            id: added.id,
            relinked: u8::from(added.relinked),
        });
        Ok(())
    })
}

/// Writes the number of records into `*out_count`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_count(
    library: *const mt_library,
    out_count: *mut usize,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_count, "out_count")?;
        let library = handle::borrow(library, "library")?;
        out.write(locked(library).len()?);
        Ok(())
    })
}

fn records_of(library: &Library, records: Vec<Record>) -> FfiResult<Vec<RecordText>> {
    records
        .into_iter()
        .map(|record| {
            let thumbnail = library.thumbnail_png(&record.name)?;
            RecordText::new(record, thumbnail)
        })
        .collect()
}

/// Every record, by name, with its thumbnail. On success `*out_records` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_list(
    library: *const mt_library,
    out_records: *mut *mut mt_library_records,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_records, "out_records")?;
        let library = locked(handle::borrow(library, "library")?);
        let records = library.records()?;
        out.write(handle::into_raw(records_of(&library, records)?));
        Ok(())
    })
}

/// The record named `name` (NUL-terminated UTF-8) as a records handle of one; an unknown name is
/// `MT_STATUS_LIBRARY` naming it. On success `*out_records` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_find(
    library: *const mt_library,
    name: *const c_char,
    out_records: *mut *mut mt_library_records,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_records, "out_records")?;
        let library = locked(handle::borrow(library, "library")?);
        let record = library.record(&text(name, "name")?)?;
        out.write(handle::into_raw(records_of(&library, vec![record])?));
        Ok(())
    })
}

/// Removes the record named `name` (NUL-terminated UTF-8) and its tags; an unknown name is
/// `MT_STATUS_LIBRARY` naming it. Its texture folder is left alone.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_remove(
    library: *mut mt_library,
    name: *const c_char,
) -> mt_status {
    boundary(|| {
        let library = handle::borrow(library, "library")?;
        locked(library).remove(&text(name, "name")?)?;
        Ok(())
    })
}

/// Writes every record's metadata and ISO parameters to `path` (NUL-terminated UTF-8) as
/// `format` (an `mt_library_format`) — what `microtexture library export` writes; an existing
/// file is replaced only with `replace` 1 (else `MT_STATUS_OUTPUT_EXISTS`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_export(
    library: *const mt_library,
    path: *const c_char,
    format: u32,
    replace: u8,
) -> mt_status {
    boundary(|| {
        let library = handle::borrow(library, "library")?;
        let path = handle::path(path, "path")?;
        let format = mt_library_format::from_raw(format, "format")?;
        let replace = handle::flag(replace, "replace")?;
        let records = locked(library).records()?;
        match format {
            mt_library_format::Csv => table::write_csv(&path, &records, replace)?,
            mt_library_format::Json => table::write_json(&path, &records, replace)?,
        }
        Ok(())
    })
}

/// Writes the number of records of `records` into `*out_count`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_records_count(
    records: *const mt_library_records,
    out_count: *mut usize,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_count, "out_count")?;
        out.write(handle::borrow(records, "records")?.len());
        Ok(())
    })
}

/// Item `index` of `items` (`what` names them), or an error naming the index and the count.
fn item_at<'a, T>(items: &'a [T], index: usize, what: &str) -> FfiResult<&'a T> {
    items.get(index).ok_or_else(|| {
        Failure::invalid(format!(
            "`index` is {index}, but there are {} {what}",
            items.len()
        ))
    })
}

/// Record `index` of `records`.
unsafe fn record_at<'a>(
    records: *const mt_library_records,
    index: usize,
) -> FfiResult<&'a RecordText> {
    // SAFETY: NULL or a live records handle, by the caller's contract.
    item_at(
        unsafe { handle::borrow(records, "records") }?,
        index,
        "records",
    )
}

/// Writes record `index` (0-based, below the count) of `records` into `*out_record`; its strings
/// are the handle's.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_records_get(
    records: *const mt_library_records,
    index: usize,
    out_record: *mut mt_library_record,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_record, "out_record")?;
        let r = record_at(records, index)?;
        let [sa_um, sq_um, ssk, sku, sz_um, sdq, sal_mm, str, dominant_period_mm, lay_direction_deg, psd_slope] =
            r.parameters;
        out.write(mt_library_record {
            id: r.id,
            name: r.name.as_ptr(),
            material: r.material.as_ptr(),
            tags: if r.tags.is_empty() {
                std::ptr::null()
            } else {
                r.tag_pointers.as_ptr()
            },
            tag_count: r.tags.len(),
            notes: r.notes.as_ptr(),
            sample: r.sample.as_ref().map_or(std::ptr::null(), |s| s.0.as_ptr()),
            date: r.sample.as_ref().map_or(std::ptr::null(), |s| s.1.as_ptr()),
            added_utc: r.added_utc.as_ptr(),
            folder: r.folder_text.as_ptr(),
            content_hash: r.content_hash.as_ptr(),
            width: r.size.0,
            height: r.size.1,
            pixel_size_mm: r.pixel_size_mm,
            sa_um,
            sq_um,
            ssk,
            sku,
            sz_um,
            sdq,
            sal_mm,
            str,
            dominant_period_mm,
            lay_direction_deg,
            psd_slope,
            thumbnail_png_bytes: r.thumbnail_png.len(),
            json: r.json.as_ptr(),
        });
        Ok(())
    })
}

/// Copies the thumbnail of record `index` — a PNG of at most 128 pixels on its longer side, the
/// albedo's block means — into `buffer` (`thumbnail_png_bytes` bytes of its `mt_library_record`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_records_copy_thumbnail_png(
    records: *const mt_library_records,
    index: usize,
    buffer: *mut u8,
    buffer_len: usize,
) -> mt_status {
    boundary(|| {
        let r = record_at(records, index)?;
        copy_out(
            buffer,
            buffer_len,
            &r.thumbnail_png,
            "the thumbnail (thumbnail_png_bytes)",
        )
    })
}

/// Reads the texture of record `index` from its folder (as `mt_texture_open`), e.g. for meshes
/// and maps of a match; a folder moved since is an error naming it. On success `*out_texture`
/// receives a new handle (free it with `mt_texture_free`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_records_open_texture(
    records: *const mt_library_records,
    index: usize,
    out_texture: *mut *mut mt_texture,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_texture, "out_texture")?;
        let r = record_at(records, index)?;
        let (texture, _) = open_complete_texture(&r.folder, &OpenOptions::default())?;
        out.write(handle::into_raw(texture));
        Ok(())
    })
}

/// Releases a records handle (NULL is ignored); its strings go with it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_records_free(records: *mut mt_library_records) {
    guard((), || handle::free(records))
}

/// The defaults of `microtexture library search`: 5 matches, weights 1, 1, 1 and 0.1 for colour.
#[unsafe(no_mangle)]
pub extern "C" fn mt_search_options_default() -> mt_search_options {
    let weights = DistanceWeights::default();
    mt_search_options {
        k: 5,
        parameter_weight: weights.parameters,
        spectrum_weight: weights.spectrum,
        lay_weight: weights.lay,
        colour_weight: weights.colour,
    }
}

/// The weights and k of `options`, checked; errors name the field.
fn to_search(options: &mt_search_options) -> FfiResult<(usize, DistanceWeights)> {
    if options.k == 0 {
        return Err(Failure::new(
            mt_status::Parameter,
            "`options.k`: 0 matches asked for; expected 1 or more",
        ));
    }
    let weights = DistanceWeights {
        parameters: options.parameter_weight,
        spectrum: options.spectrum_weight,
        lay: options.lay_weight,
        colour: options.colour_weight,
    };
    weights.check().map_err(search_fields)?;
    Ok((options.k, weights))
}

fn search_fields(error: microtexture_core::Error) -> Failure {
    fields(
        error,
        "options",
        &[
            ("weights.parameters", "`options.parameter_weight`"),
            ("weights.spectrum", "`options.spectrum_weight`"),
            ("weights.lay", "`options.lay_weight`"),
            ("weights.colour", "`options.colour_weight`"),
            ("weights", "`options` (its four weights)"),
        ],
    )
}

fn matches_of(found: Vec<Match>) -> FfiResult<*mut mt_library_matches> {
    let matches = found
        .into_iter()
        .map(MatchText::new)
        .collect::<FfiResult<Vec<_>>>()?;
    Ok(handle::into_raw(matches))
}

/// The `options.k` records most like the texture folder `folder` (NUL-terminated UTF-8; read and
/// analysed now), nearest first — what `microtexture library search --like` finds; the folder's
/// own record is left out. On success `*out_matches` receives a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_search_folder(
    library: *const mt_library,
    folder: *const c_char,
    options: *const mt_search_options,
    out_matches: *mut *mut mt_library_matches,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_matches, "out_matches")?;
        let library = handle::borrow(library, "library")?;
        let folder = handle::path(folder, "folder")?;
        let (k, weights) = to_search(handle::input(options, "options")?)?;
        let found = locked(library).search_like(&folder, k, &weights)?;
        out.write(matches_of(found)?);
        Ok(())
    })
}

/// The `options.k` records most like `texture` (analysed now, as a folder is), nearest first; a
/// texture read from a record's folder leaves that record out. On success `*out_matches` receives
/// a new handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_search_texture(
    library: *const mt_library,
    texture: *const mt_texture,
    options: *const mt_search_options,
    out_matches: *mut *mut mt_library_matches,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_matches, "out_matches")?;
        let library = handle::borrow(library, "library")?;
        let texture = handle::borrow(texture, "texture")?;
        let (k, weights) = to_search(handle::input(options, "options")?)?;
        let found = locked(library).search_texture(texture, k, &weights)?;
        out.write(matches_of(found)?);
        Ok(())
    })
}

/// Writes the number of matches into `*out_count` (fewer than k in a smaller library).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_matches_count(
    matches: *const mt_library_matches,
    out_count: *mut usize,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_count, "out_count")?;
        out.write(handle::borrow(matches, "matches")?.len());
        Ok(())
    })
}

/// Writes match `index` (0-based, nearest first) of `matches` into `*out_match`; its strings
/// are the handle's.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_matches_get(
    matches: *const mt_library_matches,
    index: usize,
    out_match: *mut mt_library_match,
) -> mt_status {
    boundary(|| {
        let out = Out::new(out_match, "out_match")?;
        let m = item_at(handle::borrow(matches, "matches")?, index, "matches")?;
        out.write(mt_library_match {
            id: m.found.id,
            name: m.name.as_ptr(),
            material: m.material.as_ptr(),
            distance: m.found.distance,
            geometry_distance: m.found.geometry_distance,
            colour_distance: m.found.colour_distance,
            reasons: if m.reasons.is_empty() {
                std::ptr::null()
            } else {
                m.reason_pointers.as_ptr()
            },
            reason_count: m.reasons.len(),
        });
        Ok(())
    })
}

/// Releases a matches handle (NULL is ignored); its strings go with it.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_matches_free(matches: *mut mt_library_matches) {
    guard((), || handle::free(matches))
}

/// Closes a library (NULL is ignored).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn mt_library_free(library: *mut mt_library) {
    guard((), || handle::free(library))
}
