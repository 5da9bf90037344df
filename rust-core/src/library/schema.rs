//! The library file: a SQLite database (one file per library) marked as ours by
//! `PRAGMA application_id` ([`APPLICATION_ID`]), its schema versioned by `PRAGMA user_version`
//! with forward migrations ([`MIGRATIONS`]), in WAL mode with a busy timeout so two processes (a
//! Grasshopper session and a CLI batch) can write at once — each write is one `BEGIN IMMEDIATE`
//! transaction, and a writer waits up to [`BUSY_TIMEOUT`] for the other.
//!
//! Opening checks, in order, and refuses with an error naming the file: that it exists and is a
//! regular file; that it starts with SQLite's 16-byte header string (a foreign or empty file is
//! not a library); that it is not shorter than the page count its header states (a truncated
//! copy; checked when no write-ahead log is beside it, since a log may hold pages the main file
//! does not have yet); that its `application_id` is ours (another program's SQLite database);
//! that its schema is not newer than this build reads; and that its tables are there and the
//! last record, its name and content-hash indexes can be read ([`probe`]: a few pages, so
//! opening costs the same at 100 000 records as at 10). A page damaged inside an intact file is
//! found when it is read — an error naming the file, never a panic — or by [`verify`]
//! (`PRAGMA quick_check`, which reads every page: seconds at 100 000 records, hence not on
//! every open).
//!
//! **Read-only libraries** (a file without write permission, a folder where SQLite cannot
//! create its `-shm` index, a read-only share) are opened read-only — immutable when even the
//! `-shm` cannot be created — after the same checks: they can be listed, searched, shown and
//! exported; adding or removing a record fails naming the file as read-only. A library of an
//! older schema must be opened writable once to be migrated.
//!
//! **Creating** never replaces a file. A `-wal` or `-shm` file beside a path that holds no
//! database is left by a deleted library (a process killed while it had it open, then the file
//! removed): SQLite would replay that log into the new file, so [`create`] removes both first.

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{Connection, OpenFlags, TransactionBehavior};

use crate::error::{Error, Result};

/// `PRAGMA application_id` of a microtexture library: "MTLB" in ASCII.
pub const APPLICATION_ID: i32 = 0x4D54_4C42;

/// How long a write waits for another process's write to end before it fails.
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(30);

/// The schema's forward migrations: entry `v` takes `user_version` `v` to `v + 1`. A migration
/// is appended, never edited: libraries written by earlier builds are migrated on open.
pub const MIGRATIONS: &[&str] = &[
    // 1: records with their metadata, analysis, descriptor and thumbnail; tags.
    "CREATE TABLE records (
        id INTEGER PRIMARY KEY,
        name TEXT NOT NULL UNIQUE,
        material TEXT NOT NULL,
        notes TEXT NOT NULL,
        sample TEXT,
        date TEXT,
        added_utc TEXT NOT NULL,
        folder TEXT NOT NULL,
        content_hash TEXT NOT NULL UNIQUE,
        width INTEGER NOT NULL,
        height INTEGER NOT NULL,
        pixel_size_mm REAL NOT NULL,
        capture_json TEXT NOT NULL,
        analysis_json TEXT NOT NULL,
        descriptor BLOB NOT NULL,
        thumbnail_png BLOB NOT NULL
    );
    CREATE TABLE tags (
        record_id INTEGER NOT NULL REFERENCES records(id) ON DELETE CASCADE,
        tag TEXT NOT NULL,
        PRIMARY KEY (record_id, tag)
    );
    CREATE INDEX records_by_sample ON records(sample, date);",
];

/// The schema version this build writes: the number of migrations.
pub fn schema_version() -> i32 {
    MIGRATIONS.len() as i32
}

/// SQLite's header string, the first 16 bytes of every database file.
const SQLITE_HEADER: &[u8; 16] = b"SQLite format 3\0";

/// An SQLite error on `path`, as the library's error.
pub(crate) fn sqlite_error(path: &Path, error: rusqlite::Error) -> Error {
    let busy = matches!(
        error.sqlite_error_code(),
        Some(rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked)
    );
    let read_only = matches!(
        error.sqlite_error_code(),
        Some(rusqlite::ErrorCode::ReadOnly)
    );
    let message = if busy {
        format!(
            "another process kept the library busy for more than {} s; try again",
            BUSY_TIMEOUT.as_secs()
        )
    } else if read_only {
        "is read-only here (the file or its folder cannot be written): records cannot be added \
         or removed"
            .to_string()
    } else {
        format!("SQLite: {error}")
    };
    Error::Library {
        path: path.to_owned(),
        message,
    }
}

fn format_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Format {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// Creates a new, empty library at `path`; an existing file is never replaced. The file is
/// built under a temporary name beside it and linked into place complete.
pub fn create(path: &Path) -> Result<Connection> {
    let exists = || Error::Library {
        path: path.to_owned(),
        message: "exists already; a library is never replaced (open it, or choose another file)"
            .into(),
    };
    if fs::symlink_metadata(path).is_ok() {
        return Err(exists());
    }
    // A deleted library's log and index (module doc): never to be replayed into the new file.
    for suffix in ["-wal", "-shm"] {
        let stale = PathBuf::from(format!("{}{suffix}", path.display()));
        if fs::symlink_metadata(&stale).is_ok_and(|m| m.is_file()) {
            fs::remove_file(&stale).map_err(|e| Error::io(&stale, e))?;
        }
    }
    let temporary = temporary_name(path);
    let built = (|| {
        let connection = Connection::open(&temporary).map_err(|e| sqlite_error(path, e))?;
        configure(&connection, path)?;
        connection
            .pragma_update(None, "application_id", APPLICATION_ID)
            .map_err(|e| sqlite_error(path, e))?;
        migrate(connection, path, 0)?
            .close()
            .map_err(|(_, e)| sqlite_error(path, e))
    })();
    // The WAL files are gone once the last connection is closed; link then, without replacing.
    let linked = built.and_then(|()| {
        fs::hard_link(&temporary, path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                exists()
            } else {
                Error::io(path, e)
            }
        })
    });
    for suffix in ["", "-wal", "-shm"] {
        let _ = fs::remove_file(format!("{}{suffix}", temporary.display()));
    }
    linked?;
    open(path)
}

fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.creating-{}", std::process::id()))
}

/// Opens the library at `path` after the checks of the module doc, migrating an older schema;
/// read-only when it cannot be written (module doc).
pub fn open(path: &Path) -> Result<Connection> {
    check_file(path)?;
    let connection = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| unreadable(path, e))?;
    let read_only = connection
        .is_readonly(rusqlite::MAIN_DB)
        .map_err(|e| sqlite_error(path, e))?;
    let application_id =
        match connection.pragma_query_value(None, "application_id", |row| row.get::<_, i32>(0)) {
            Ok(id) => id,
            // The folder does not let SQLite create the log's index: read-only.
            Err(e) if is_access_error(&e) => return open_read_only(path),
            Err(e) => return Err(unreadable(path, e)),
        };
    if read_only {
        drop(connection);
        return open_read_only(path);
    }
    check_application_id(path, application_id)?;
    configure(&connection, path)?;
    let version = schema_of(&connection, path)?;
    let connection = migrate(connection, path, version)?;
    probe(&connection, path)?;
    Ok(connection)
}

/// Opens the library at `path` read-only after the checks of the module doc: immutable when
/// SQLite cannot create the log's index beside it.
pub fn open_read_only(path: &Path) -> Result<Connection> {
    check_file(path)?;
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let connection = Connection::open_with_flags(path, flags).map_err(|e| unreadable(path, e))?;
    let (connection, application_id) =
        match connection.pragma_query_value(None, "application_id", |row| row.get::<_, i32>(0)) {
            Ok(id) => (connection, id),
            Err(e) if is_access_error(&e) => {
                let uri = format!("file:{}?immutable=1", uri_path(path));
                let immutable =
                    Connection::open_with_flags(uri, flags | OpenFlags::SQLITE_OPEN_URI)
                        .map_err(|e| unreadable(path, e))?;
                let id = immutable
                    .pragma_query_value(None, "application_id", |row| row.get::<_, i32>(0))
                    .map_err(|e| unreadable(path, e))?;
                (immutable, id)
            }
            Err(e) => return Err(unreadable(path, e)),
        };
    check_application_id(path, application_id)?;
    connection
        .busy_timeout(BUSY_TIMEOUT)
        .map_err(|e| sqlite_error(path, e))?;
    let version = schema_of(&connection, path)?;
    if version < schema_version() {
        return Err(format_error(
            path,
            format!(
                "written by an older microtexture (schema {version}; this one writes {}) and \
                 read-only here: open it once where it can be written, to migrate it",
                schema_version()
            ),
        ));
    }
    probe(&connection, path)?;
    Ok(connection)
}

/// Whether SQLite failed for want of access (permissions, a read-only folder or medium), not
/// because of the file's contents.
fn is_access_error(error: &rusqlite::Error) -> bool {
    matches!(
        error.sqlite_error_code(),
        Some(
            rusqlite::ErrorCode::CannotOpen
                | rusqlite::ErrorCode::ReadOnly
                | rusqlite::ErrorCode::PermissionDenied
        )
    )
}

/// The error of a file SQLite cannot read: an access problem named as one, anything else as a
/// damaged file.
fn unreadable(path: &Path, error: rusqlite::Error) -> Error {
    if is_access_error(&error) {
        return Error::Library {
            path: path.to_owned(),
            message: format!(
                "cannot be opened here (SQLite: {error}); check that the file and its folder can \
                 be read"
            ),
        };
    }
    format_error(
        path,
        format!("not a readable SQLite database ({error}); is it truncated or damaged?"),
    )
}

/// `path` for an SQLite `file:` URI: absolute, with `%`, `?` and `#` escaped.
fn uri_path(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let text = absolute.to_string_lossy();
    // `file:/C:/…` on Windows, `file:/home/…` elsewhere: an absolute path without authority.
    let lead = if text.starts_with('/') { "" } else { "/" };
    lead.chars()
        .chain(text.chars())
        .map(|c| match c {
            '%' => "%25".to_string(),
            '?' => "%3f".to_string(),
            '#' => "%23".to_string(),
            '\\' => "/".to_string(),
            c => c.to_string(),
        })
        .collect::<String>()
}

fn check_application_id(path: &Path, application_id: i32) -> Result<()> {
    if application_id != APPLICATION_ID {
        return Err(format_error(
            path,
            format!(
                "a SQLite database of another program (application_id {application_id:#x}), \
                 not a microtexture library ({APPLICATION_ID:#x}; create one with `library init`)"
            ),
        ));
    }
    Ok(())
}

/// The schema version, refused when newer than this build reads.
fn schema_of(connection: &Connection, path: &Path) -> Result<i32> {
    let version: i32 = connection
        .pragma_query_value(None, "user_version", |row| row.get(0))
        .map_err(|e| unreadable(path, e))?;
    if version > schema_version() {
        return Err(format_error(
            path,
            format!(
                "written by a newer microtexture (schema {version}; this one reads up to {})",
                schema_version()
            ),
        ));
    }
    Ok(version)
}

/// The cheap structural check of an open library: its tables exist and the pages of the last
/// record and of the ends of its two unique indexes (name, content hash) read back — a
/// descent of each b-tree, a few pages.
pub(crate) fn probe(connection: &Connection, path: &Path) -> Result<()> {
    let damaged = |e: rusqlite::Error| {
        format_error(
            path,
            format!("not a readable microtexture library ({e}); is it truncated or damaged?"),
        )
    };
    let tables: i64 = connection
        .query_row(
            "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name IN ('records', 'tags')",
            [],
            |row| row.get(0),
        )
        .map_err(damaged)?;
    if tables != 2 {
        return Err(format_error(
            path,
            "its `records` and `tags` tables are missing: not a complete microtexture library",
        ));
    }
    connection
        .query_row(
            "SELECT (SELECT length(thumbnail_png) FROM records ORDER BY id DESC LIMIT 1), \
             (SELECT max(name) FROM records), (SELECT max(content_hash) FROM records), \
             (SELECT max(record_id) FROM tags)",
            [],
            |_| Ok(()),
        )
        .map_err(damaged)
}

/// `PRAGMA quick_check` of the whole file: every page read and checked (module doc).
pub(crate) fn verify(connection: &Connection, path: &Path) -> Result<()> {
    let check: String = connection
        .query_row("PRAGMA quick_check", [], |row| row.get(0))
        .map_err(|e| sqlite_error(path, e))?;
    if check == "ok" {
        Ok(())
    } else {
        Err(format_error(
            path,
            format!("damaged: SQLite's integrity check reports `{check}`"),
        ))
    }
}

/// The checks made before SQLite reads the file.
fn check_file(path: &Path) -> Result<()> {
    let metadata = fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !metadata.is_file() {
        return Err(format_error(
            path,
            "not a regular file: a library is one SQLite file",
        ));
    }
    let mut header = [0u8; 100];
    let read = fs::File::open(path)
        .and_then(|mut f| {
            let mut total = 0;
            loop {
                match f.read(&mut header[total..])? {
                    0 => return Ok(total),
                    n => total += n,
                }
                if total == header.len() {
                    return Ok(total);
                }
            }
        })
        .map_err(|e| Error::io(path, e))?;
    if read < SQLITE_HEADER.len() || &header[..16] != SQLITE_HEADER {
        return Err(format_error(
            path,
            "not a microtexture library: not a SQLite database (create one with `library init`)",
        ));
    }
    if read < header.len() {
        return Err(format_error(
            path,
            format!("truncated: {read} bytes, shorter than SQLite's 100-byte header"),
        ));
    }
    let be32 = |at: usize| u32::from_be_bytes(header[at..at + 4].try_into().expect("4 bytes"));
    // Page size: 1 stands for 65536 (SQLite file format §1.3.2).
    let page_size = match u16::from_be_bytes([header[16], header[17]]) {
        1 => 65536,
        size => size as u64,
    };
    let (change_counter, pages, valid_for) = (be32(24), be32(28) as u64, be32(92));
    let wal = PathBuf::from(format!("{}-wal", path.display()));
    if valid_for == change_counter && !wal.exists() && metadata.len() < pages * page_size {
        return Err(format_error(
            path,
            format!(
                "truncated: {} bytes, but its header states {pages} pages of {page_size} bytes ({} bytes)",
                metadata.len(),
                pages * page_size
            ),
        ));
    }
    Ok(())
}

/// WAL mode, the busy timeout and foreign keys, on every connection.
fn configure(connection: &Connection, path: &Path) -> Result<()> {
    connection
        .busy_timeout(BUSY_TIMEOUT)
        .map_err(|e| sqlite_error(path, e))?;
    let mode: String = connection
        .pragma_update_and_check(None, "journal_mode", "WAL", |row| row.get(0))
        .map_err(|e| sqlite_error(path, e))?;
    if !mode.eq_ignore_ascii_case("wal") {
        return Err(Error::Library {
            path: path.to_owned(),
            message: format!(
                "could not switch to write-ahead logging (journal mode {mode}); is the file on a \
                 file system without shared memory?"
            ),
        });
    }
    connection
        .execute_batch("PRAGMA foreign_keys = ON; PRAGMA synchronous = NORMAL;")
        .map_err(|e| sqlite_error(path, e))
}

/// Applies the migrations after `from` in one transaction each (so a failed one leaves the
/// library at the version before it).
fn migrate(mut connection: Connection, path: &Path, from: i32) -> Result<Connection> {
    for (version, migration) in MIGRATIONS.iter().enumerate().skip(from as usize) {
        let transaction = connection
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| sqlite_error(path, e))?;
        // Another process may have migrated while this one waited for the lock.
        let current: i32 = transaction
            .pragma_query_value(None, "user_version", |row| row.get(0))
            .map_err(|e| sqlite_error(path, e))?;
        if current > version as i32 {
            continue;
        }
        transaction
            .execute_batch(migration)
            .map_err(|e| sqlite_error(path, e))?;
        transaction
            .pragma_update(None, "user_version", version as i32 + 1)
            .map_err(|e| sqlite_error(path, e))?;
        transaction.commit().map_err(|e| sqlite_error(path, e))?;
    }
    Ok(connection)
}
