//! The study's SQLite file: the configuration, every planned experiment, every raw log and every
//! fitted sample. The schema is versioned by `PRAGMA user_version` and migrated forward on open;
//! each ingest is one transaction, so a log and its sample are stored together or not at all.
//!
//! A file is only ever opened as a store once it is recognised as one: its SQLite header carries
//! [`APPLICATION_ID`] (or, for the version-1 and version-2 stores made before it was set, no
//! application id and exactly their tables, read without locking or writing anything). Any other
//! file, an empty one included, is refused untouched. Commands that only read open the file
//! read-only; stores use a rollback journal (`synchronous = FULL`), so that a reader creates no
//! `-wal`/`-shm` files beside them.

use std::io::Read;
use std::path::{Path, PathBuf};

use std::collections::BTreeMap;

use rusqlite::{
    params, Connection, OpenFlags, OptionalExtension, Transaction, TransactionBehavior,
};
use shareguard::experiment::{ExperimentPlan, FrequencyResponseSample};
use shareguard::limits::{checked_sample_count, MAX_ITERATIONS};

/// Schema migrations: entry k takes the store from version k to k + 1.
const MIGRATIONS: &[&str] = &[
    "
    CREATE TABLE study (key TEXT PRIMARY KEY, value TEXT NOT NULL);
    CREATE TABLE plans (
        id TEXT PRIMARY KEY,
        axis TEXT NOT NULL,
        iteration INTEGER NOT NULL,
        robot TEXT NOT NULL,
        plan TEXT NOT NULL,
        UNIQUE (axis, iteration, robot)
    );
    CREATE TABLE logs (
        id INTEGER PRIMARY KEY,
        plan_id TEXT NOT NULL REFERENCES plans (id),
        hash TEXT NOT NULL,
        content BLOB NOT NULL,
        UNIQUE (plan_id, hash)
    );
    CREATE TABLE samples (
        plan_id TEXT PRIMARY KEY REFERENCES plans (id),
        log_id INTEGER NOT NULL REFERENCES logs (id),
        sample TEXT NOT NULL
    );
",
    "
    CREATE TABLE imports (
        id INTEGER PRIMARY KEY,
        origin TEXT NOT NULL,
        robot TEXT NOT NULL,
        axis TEXT NOT NULL,
        iteration INTEGER NOT NULL,
        plan TEXT NOT NULL,
        sample TEXT NOT NULL,
        content BLOB NOT NULL,
        UNIQUE (robot, axis, iteration)
    );
",
    "
    CREATE TABLE flights (
        id TEXT PRIMARY KEY,
        flight INTEGER NOT NULL,
        robot TEXT NOT NULL,
        plan TEXT NOT NULL,
        UNIQUE (flight, robot)
    );
    CREATE TABLE flight_logs (
        id INTEGER PRIMARY KEY,
        flight_id TEXT NOT NULL REFERENCES flights (id),
        hash TEXT NOT NULL,
        content BLOB NOT NULL,
        UNIQUE (flight_id, hash)
    );
    CREATE TABLE flight_samples (
        flight_id TEXT PRIMARY KEY REFERENCES flights (id),
        log_id INTEGER NOT NULL REFERENCES flight_logs (id),
        samples TEXT NOT NULL
    );
",
    "
    ALTER TABLE samples ADD COLUMN report TEXT;
    ALTER TABLE flight_samples ADD COLUMN report TEXT;
",
];

/// Where one kind of experiment keeps its logs and fitted samples: single sinusoids (`plans`)
/// or the multi-frequency design's flights (`flights`).
struct Records {
    logs: &'static str,
    samples: &'static str,
    /// The column naming the experiment in both.
    key: &'static str,
    /// The column of the fitted sample(s).
    fitted: &'static str,
}

const SINUSOID_RECORDS: Records = Records {
    logs: "logs",
    samples: "samples",
    key: "plan_id",
    fitted: "sample",
};

const FLIGHT_RECORDS: Records = Records {
    logs: "flight_logs",
    samples: "flight_samples",
    key: "flight_id",
    fitted: "samples",
};

/// `PRAGMA application_id` of a shareguard study: "SGst".
pub const APPLICATION_ID: i32 = 0x5347_7374;

/// How long a command waits for another one holding the store's lock.
const BUSY_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(5);

/// The tables (and their columns, in order) of schema version `version`.
fn schema(version: usize) -> Vec<(&'static str, &'static [&'static str])> {
    let reported = version >= 4;
    let samples: &'static [&'static str] = if reported {
        &["plan_id", "log_id", "sample", "report"]
    } else {
        &["plan_id", "log_id", "sample"]
    };
    let mut tables: Vec<(&'static str, &'static [&'static str])> = vec![
        ("logs", &["id", "plan_id", "hash", "content"]),
        ("plans", &["id", "axis", "iteration", "robot", "plan"]),
        ("samples", samples),
        ("study", &["key", "value"]),
    ];
    if version >= 3 {
        tables.push(("flights", &["id", "flight", "robot", "plan"]));
        tables.push(("flight_logs", &["id", "flight_id", "hash", "content"]));
        tables.push((
            "flight_samples",
            if reported {
                &["flight_id", "log_id", "samples", "report"]
            } else {
                &["flight_id", "log_id", "samples"]
            },
        ));
    }
    if version >= 2 {
        tables.push((
            "imports",
            &[
                "id",
                "origin",
                "robot",
                "axis",
                "iteration",
                "plan",
                "sample",
                "content",
            ],
        ));
    }
    tables.sort();
    tables
}

/// What went wrong with the store; every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {message}")]
    Usage { path: String, message: String },
    /// The file is not a shareguard study; it was not modified.
    #[error("{path}: not a shareguard study ({reason}); give a file made by `shareguard study new` (this one is left untouched)")]
    NotAStudy { path: String, reason: String },
    /// The file could not be read or written (a failure of the machine, not of the input).
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error("{path}: SQLite: {source}")]
    Sqlite {
        path: String,
        source: rusqlite::Error,
    },
    #[error("{path}: stored record `{record}` is unreadable: {message}")]
    Corrupt {
        path: String,
        record: String,
        message: String,
    },
}

impl StoreError {
    /// True for a failure of the machine (disk full, I/O error, a lock held too long, no
    /// permission) rather than of the input: the CLI exits with 1 for these, 2 for the others.
    pub fn is_io(&self) -> bool {
        match self {
            Self::Io { .. } => true,
            Self::Sqlite { source, .. } => !matches!(
                source.sqlite_error_code(),
                Some(
                    rusqlite::ErrorCode::DatabaseCorrupt
                        | rusqlite::ErrorCode::NotADatabase
                        | rusqlite::ErrorCode::ConstraintViolation
                        | rusqlite::ErrorCode::TooBig
                ) | None
            ),
            _ => false,
        }
    }
}

/// A planned experiment as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredPlan {
    pub id: String,
    pub axis: String,
    pub iteration: usize,
    pub robot: String,
    pub plan: ExperimentPlan,
}

/// One robot's samples of a flight: per axis of the study, its lines' fitted responses.
pub type FlightSamples = Vec<Vec<FrequencyResponseSample>>;

/// One robot's share of a flight of the multi-frequency design, as stored: the plan is the
/// study's JSON of it (the store keeps it as it is and hands it back).
#[derive(Clone, Debug, PartialEq)]
pub struct StoredFlight {
    pub id: String,
    pub flight: usize,
    pub robot: String,
    pub plan: String,
}

/// What an ingest did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ingested {
    Stored,
    /// The same log was ingested for this plan before: nothing changed.
    AlreadyStored,
}

/// 8 hex digits from the clock, the process and the path: distinct for any two studies a lab makes.
fn new_study_id(path: &Path) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let seed = format!("{nanos}:{}:{}", std::process::id(), path.display());
    let hash = content_hash(seed.as_bytes());
    hash[..8].to_string()
}

/// FNV-1a, 64 bits, of the log's bytes (with the bytes themselves compared on a match).
fn content_hash(content: &[u8]) -> String {
    let hash = content.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{hash:016x}")
}

/// Maps a SQLite error to one naming the file at `path`.
fn sqlite_at(path: &Path) -> impl Fn(rusqlite::Error) -> StoreError + Copy + '_ {
    move |source| StoreError::Sqlite {
        path: path.display().to_string(),
        source,
    }
}

/// The fields of a SQLite file's 100-byte header that say whose file it is.
struct Header {
    application_id: i32,
    user_version: i32,
}

/// What the header says the file is.
enum Kind {
    /// Made by this or a later shareguard (application id set).
    Current,
    /// Schema version 1 or 2 from before the application id: recognised by its tables.
    Legacy,
}

/// Reads the header of `path` with plain file reads (no SQLite, no lock, nothing written).
fn read_header(path: &Path) -> Result<Header, StoreError> {
    let at = || path.display().to_string();
    let metadata = match std::fs::metadata(path) {
        Ok(metadata) => metadata,
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => {
            return Err(StoreError::Usage {
                path: at(),
                message: "no such study file: create one with `shareguard study new`".into(),
            })
        }
        Err(error) => {
            return Err(StoreError::Io {
                path: at(),
                message: format!("cannot read the study file: {error}"),
            })
        }
    };
    if !metadata.is_file() {
        return Err(StoreError::NotAStudy {
            path: at(),
            reason: "not a regular file".into(),
        });
    }
    let mut bytes = Vec::with_capacity(100);
    std::fs::File::open(path)
        .and_then(|file| file.take(100).read_to_end(&mut bytes))
        .map_err(|error| StoreError::Io {
            path: at(),
            message: format!("cannot read the study file: {error}"),
        })?;
    let not_a_study = |reason: &str| StoreError::NotAStudy {
        path: at(),
        reason: reason.into(),
    };
    if bytes.is_empty() {
        return Err(not_a_study("the file is empty"));
    }
    if bytes.len() < 100 || !bytes.starts_with(b"SQLite format 3\0") {
        return Err(not_a_study("not an SQLite file"));
    }
    let word = |offset: usize| {
        i32::from_be_bytes([
            bytes[offset],
            bytes[offset + 1],
            bytes[offset + 2],
            bytes[offset + 3],
        ])
    };
    Ok(Header {
        user_version: word(60),
        application_id: word(68),
    })
}

/// Whether `header` is a shareguard store's; refuses any other file.
fn classify(path: &Path, header: &Header) -> Result<Kind, StoreError> {
    let not_a_study = |reason: String| StoreError::NotAStudy {
        path: path.display().to_string(),
        reason,
    };
    match (header.application_id, header.user_version) {
        (APPLICATION_ID, version) if version > MIGRATIONS.len() as i32 => Err(StoreError::Usage {
            path: path.display().to_string(),
            message: format!(
                "schema version {version} is newer than this shareguard's {}: upgrade shareguard",
                MIGRATIONS.len()
            ),
        }),
        (APPLICATION_ID, version) if version >= 1 => Ok(Kind::Current),
        (APPLICATION_ID, _) => Err(not_a_study("no schema version".into())),
        (0, version @ 1..=2) => {
            // A store from before the application id: its tables decide, read from the main
            // file as it is (immutable: no lock taken, no journal or WAL file created).
            let connection = Connection::open_with_flags(
                immutable_uri(path),
                OpenFlags::SQLITE_OPEN_READ_ONLY
                    | OpenFlags::SQLITE_OPEN_URI
                    | OpenFlags::SQLITE_OPEN_NO_MUTEX,
            )
            .map_err(sqlite_at(path))?;
            match check_tables(&connection, version as usize) {
                Ok(true) => Ok(Kind::Legacy),
                Ok(false) | Err(_) => Err(not_a_study(
                    "no shareguard application id, and its tables are not a study's".into(),
                )),
            }
        }
        (0, _) => Err(not_a_study(
            "no shareguard application id and no study tables".into(),
        )),
        (other, _) => Err(not_a_study(format!(
            "its application id {other:#010x} is another program's"
        ))),
    }
}

/// `file:PATH?immutable=1`, the path percent-encoded.
fn immutable_uri(path: &Path) -> String {
    let mut uri = String::from("file:");
    for &byte in path.as_os_str().as_encoded_bytes() {
        if byte.is_ascii_alphanumeric() || b"/-._~".contains(&byte) {
            uri.push(char::from(byte));
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri.push_str("?immutable=1");
    uri
}

/// True when the file's tables are exactly those of schema `version`.
fn check_tables(connection: &Connection, version: usize) -> rusqlite::Result<bool> {
    let mut statement = connection.prepare(
        "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name",
    )?;
    let names: Vec<String> = statement
        .query_map([], |row| row.get(0))?
        .collect::<rusqlite::Result<_>>()?;
    let expected = schema(version);
    if names.len() != expected.len() || names.iter().zip(&expected).any(|(n, (e, _))| n != e) {
        return Ok(false);
    }
    let mut columns = connection.prepare("SELECT name FROM pragma_table_info(?1) ORDER BY cid")?;
    for (table, expected) in expected {
        let found: Vec<String> = columns
            .query_map(params![table], |row| row.get(0))?
            .collect::<rusqlite::Result<_>>()?;
        if found != expected {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Why a stored plan is not one a study could have made (out of range, or beyond the limits).
fn check_plan(plan: &ExperimentPlan) -> Result<(), String> {
    let positive = [
        plan.omega_rad_s,
        plan.amplitude,
        plan.periods,
        plan.sample_period_s,
    ];
    let valid = positive.iter().all(|v| v.is_finite() && *v > 0.0)
        && plan.settle_s.is_finite()
        && plan.settle_s >= 0.0;
    if !valid {
        return Err("a plan with a value that is not finite or out of range".into());
    }
    checked_sample_count(plan.duration_s(), plan.sample_period_s)
        .map(|_| ())
        .map_err(|e| format!("its experiment is beyond the limits: {e}"))
}

/// The schema version of an open store, its tables checked against it.
fn checked_version(connection: &Connection, path: &Path) -> Result<usize, StoreError> {
    let sqlite = sqlite_at(path);
    let version: i64 = connection
        .query_row("PRAGMA user_version", [], |row| row.get(0))
        .map_err(sqlite)?;
    if version > MIGRATIONS.len() as i64 {
        return Err(StoreError::Usage {
            path: path.display().to_string(),
            message: format!(
                "schema version {version} is newer than this shareguard's {}: upgrade shareguard",
                MIGRATIONS.len()
            ),
        });
    }
    let tables_match =
        version >= 1 && check_tables(connection, version as usize).map_err(sqlite)?;
    if !tables_match {
        return Err(StoreError::NotAStudy {
            path: path.display().to_string(),
            reason: format!("its tables are not those of a study of schema version {version}"),
        });
    }
    Ok(version as usize)
}

/// True for the error of a read-only connection finding a hot journal (a write cut short).
fn needs_rollback(error: &rusqlite::Error) -> bool {
    error
        .sqlite_error()
        .is_some_and(|e| e.extended_code == rusqlite::ffi::SQLITE_READONLY_ROLLBACK)
}

pub struct Store {
    connection: Connection,
    path: PathBuf,
    /// The schema version of the open file.
    version: usize,
}

impl Store {
    /// A new study file holding `config` (the study's TOML) and the design a configuration that
    /// leaves it out flies (`default_design`, [`Store::default_design`]); refuses an existing
    /// file. The store is
    /// built under a temporary name beside `path` and linked into place only if `path` still does
    /// not exist, so that two commands creating the same study cannot both succeed or mix.
    pub fn create(path: &Path, config: &str, default_design: &str) -> Result<Self, StoreError> {
        let exists = || StoreError::Usage {
            path: path.display().to_string(),
            message: "already exists: a study is never overwritten; choose another file".into(),
        };
        if path.symlink_metadata().is_ok() {
            return Err(exists());
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let temporary = path.with_file_name(format!(".{name}.{}.creating", std::process::id()));
        let remove_temporary = || {
            for suffix in ["", "-journal"] {
                let _ = std::fs::remove_file(format!("{}{suffix}", temporary.display()));
            }
        };
        remove_temporary();
        let built = Self::build(path, &temporary, config, default_design).and_then(|()| {
            match std::fs::hard_link(&temporary, path) {
                Ok(()) => Ok(()),
                Err(error) if error.kind() == std::io::ErrorKind::AlreadyExists => Err(exists()),
                // A file system without hard links: reserve the name, then rename over it.
                Err(_) => std::fs::OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(path)
                    .map_err(|error| {
                        if error.kind() == std::io::ErrorKind::AlreadyExists {
                            exists()
                        } else {
                            StoreError::Io {
                                path: path.display().to_string(),
                                message: format!("cannot create the study file: {error}"),
                            }
                        }
                    })
                    .and_then(|_| {
                        std::fs::rename(&temporary, path).map_err(|error| StoreError::Io {
                            path: path.display().to_string(),
                            message: format!("cannot create the study file: {error}"),
                        })
                    }),
            }
        });
        remove_temporary();
        built?;
        if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            // The new name survives a power cut (best effort: not every system syncs folders).
            let _ = std::fs::File::open(folder).and_then(|f| f.sync_all());
        }
        Self::open(path)
    }

    /// The whole schema, the configuration and its default design, in one transaction, into the
    /// new file `temporary`.
    fn build(
        path: &Path,
        temporary: &Path,
        config: &str,
        default_design: &str,
    ) -> Result<(), StoreError> {
        let sqlite = sqlite_at(path);
        let mut connection = Connection::open_with_flags(
            temporary,
            OpenFlags::SQLITE_OPEN_READ_WRITE
                | OpenFlags::SQLITE_OPEN_CREATE
                | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(sqlite)?;
        connection
            .execute_batch("PRAGMA journal_mode = DELETE; PRAGMA synchronous = FULL;")
            .map_err(sqlite)?;
        let transaction = connection
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(sqlite)?;
        for migration in MIGRATIONS {
            transaction.execute_batch(migration).map_err(sqlite)?;
        }
        transaction
            .pragma_update(None, "user_version", MIGRATIONS.len())
            .map_err(sqlite)?;
        transaction
            .pragma_update(None, "application_id", APPLICATION_ID)
            .map_err(sqlite)?;
        transaction
            .execute(
                "INSERT INTO study (key, value) VALUES ('config', ?1), ('id', ?2), \
                 ('default_design', ?3)",
                params![config, new_study_id(path), default_design],
            )
            .map_err(sqlite)?;
        transaction.commit().map_err(sqlite)?;
        connection.close().map_err(|(_, e)| sqlite(e))
    }

    /// An existing study file, migrated to the current schema (for commands that write).
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        let kind = classify(path, &read_header(path)?)?;
        let connection = Self::connect(path, true)?;
        let mut store = Self {
            connection,
            path: path.to_path_buf(),
            version: 0,
        };
        // The first read also rolls back a write that a crash cut short.
        store.version = store.checked_version()?;
        store.migrate()?;
        if matches!(kind, Kind::Legacy) {
            store.adopt()?;
        }
        Ok(store)
    }

    /// An existing study file opened read-only: nothing in it or beside it is changed (for
    /// commands that only read). An older schema is read as it is, not migrated.
    pub fn open_read_only(path: &Path) -> Result<Self, StoreError> {
        let kind = classify(path, &read_header(path)?)?;
        let open = || -> Result<Self, StoreError> {
            let mut store = Self {
                connection: Self::connect(path, false)?,
                path: path.to_path_buf(),
                version: 0,
            };
            store.version = store.checked_version()?;
            Ok(store)
        };
        match open() {
            // A write cut short (a crash during an ingest) left a hot journal that only a writer
            // may roll back: roll it back (restoring the last commit), then read.
            Err(StoreError::Sqlite { source, .. })
                if needs_rollback(&source) && matches!(kind, Kind::Current) =>
            {
                checked_version(&Self::connect(path, true)?, path)?;
                open()
            }
            opened => opened,
        }
    }

    fn connect(path: &Path, writable: bool) -> Result<Connection, StoreError> {
        let sqlite = sqlite_at(path);
        let access = if writable {
            OpenFlags::SQLITE_OPEN_READ_WRITE
        } else {
            OpenFlags::SQLITE_OPEN_READ_ONLY
        };
        // Never SQLITE_OPEN_CREATE: a file removed meanwhile is not made again, empty.
        let connection =
            Connection::open_with_flags(path, access | OpenFlags::SQLITE_OPEN_NO_MUTEX)
                .map_err(sqlite)?;
        connection.busy_timeout(BUSY_TIMEOUT).map_err(sqlite)?;
        // Durable commits: a committed ingest survives a crash or a power cut.
        connection
            .execute_batch("PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON;")
            .map_err(sqlite)?;
        Ok(connection)
    }

    /// The schema version, with the tables checked against it.
    fn checked_version(&self) -> Result<usize, StoreError> {
        checked_version(&self.connection, &self.path)
    }

    fn sqlite(&self, source: rusqlite::Error) -> StoreError {
        sqlite_at(&self.path)(source)
    }

    /// An immediate transaction, and the error mapping for the statements run in it.
    fn begin(
        &mut self,
    ) -> Result<
        (
            Transaction<'_>,
            impl Fn(rusqlite::Error) -> StoreError + Copy + '_,
        ),
        StoreError,
    > {
        let sqlite = sqlite_at(&self.path);
        let transaction = self
            .connection
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(sqlite)?;
        Ok((transaction, sqlite))
    }

    pub(crate) fn corrupt(&self, record: &str, message: impl ToString) -> StoreError {
        StoreError::Corrupt {
            path: self.path.display().to_string(),
            record: crate::text::quote(record),
            message: message.to_string(),
        }
    }

    /// Applies the migrations after the stored version, each in its own transaction.
    fn migrate(&mut self) -> Result<(), StoreError> {
        for (k, migration) in MIGRATIONS.iter().enumerate().skip(self.version) {
            let (transaction, sqlite) = self.begin()?;
            transaction.execute_batch(migration).map_err(sqlite)?;
            transaction
                .pragma_update(None, "user_version", k + 1)
                .map_err(sqlite)?;
            transaction
                .pragma_update(None, "application_id", APPLICATION_ID)
                .map_err(sqlite)?;
            transaction.commit().map_err(sqlite)?;
            self.version = k + 1;
        }
        Ok(())
    }

    /// A store from before the application id, opened to write: marks it as a shareguard study and
    /// moves it from WAL to the rollback journal (so that readers create no files beside it). The
    /// journal switch needs the only connection: when another command has the file open it is left
    /// for a later open.
    fn adopt(&mut self) -> Result<(), StoreError> {
        self.connection
            .pragma_update(None, "application_id", APPLICATION_ID)
            .map_err(|e| self.sqlite(e))?;
        let switched =
            self.connection
                .pragma_update_and_check(None, "journal_mode", "DELETE", |row| {
                    row.get::<_, String>(0)
                });
        match switched {
            Ok(_) => Ok(()),
            Err(error)
                if matches!(
                    error.sqlite_error_code(),
                    Some(rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked)
                ) =>
            {
                Ok(())
            }
            Err(error) => Err(self.sqlite(error)),
        }
    }

    /// The schema version of the file.
    pub fn schema_version(&self) -> Result<usize, StoreError> {
        self.connection
            .query_row("PRAGMA user_version", [], |row| row.get(0))
            .map_err(|e| self.sqlite(e))
    }

    /// The study's id (8 hex digits, drawn at creation), which its plan ids carry so that logs of
    /// two studies never share a name; `None` for a study created before ids.
    pub fn study_id(&self) -> Result<Option<String>, StoreError> {
        self.connection
            .query_row("SELECT value FROM study WHERE key = 'id'", [], |row| {
                row.get(0)
            })
            .optional()
            .map_err(|e| self.sqlite(e))
    }

    /// The design of a configuration that leaves `design` out, as given to `create`; `None` for
    /// a study created before it was recorded (whose default was the paper's).
    pub fn default_design(&self) -> Result<Option<String>, StoreError> {
        self.connection
            .query_row(
                "SELECT value FROM study WHERE key = 'default_design'",
                [],
                |row| row.get(0),
            )
            .optional()
            .map_err(|e| self.sqlite(e))
    }

    /// The study's configuration, as given to `create`.
    pub fn config(&self) -> Result<String, StoreError> {
        self.connection
            .query_row("SELECT value FROM study WHERE key = 'config'", [], |row| {
                row.get(0)
            })
            .optional()
            .map_err(|e| self.sqlite(e))?
            .ok_or_else(|| self.corrupt("config", "the study holds no configuration"))
    }

    /// Stores a plan under its id, or checks that the stored one is the same.
    pub fn ensure_plan(&self, plan: &StoredPlan) -> Result<(), StoreError> {
        self.ensure_plans(std::slice::from_ref(plan))
    }

    /// Stores every plan under its id, or checks that the stored one is the same, in one
    /// transaction: all are stored or none.
    pub fn ensure_plans(&self, plans: &[StoredPlan]) -> Result<(), StoreError> {
        self.ensure_records(
            plans,
            |plan| &plan.id,
            |transaction, plan| {
                let text =
                    serde_json::to_string(&plan.plan).map_err(|e| self.corrupt(&plan.id, e))?;
                transaction.execute(
                    "INSERT OR IGNORE INTO plans (id, axis, iteration, robot, plan) VALUES (?1, ?2, ?3, ?4, ?5)",
                    params![plan.id, plan.axis, plan.iteration as i64, plan.robot, text],
                ).map_err(|e| self.sqlite(e))?;
                Ok(())
            },
            |plan| self.plan(&plan.id),
            "a different experiment is stored under this plan id (was the study's configuration edited?)",
        )
    }

    /// Inserts every record that is new and checks that each stored one equals its record, in
    /// one transaction: all are stored or none (`differs` the message for a record that is not).
    fn ensure_records<T: PartialEq>(
        &self,
        records: &[T],
        id: impl Fn(&T) -> &str,
        insert: impl Fn(&rusqlite::Transaction<'_>, &T) -> Result<(), StoreError>,
        stored: impl Fn(&T) -> Result<Option<T>, StoreError>,
        differs: &str,
    ) -> Result<(), StoreError> {
        let sqlite = sqlite_at(&self.path);
        let transaction = self.connection.unchecked_transaction().map_err(sqlite)?;
        for record in records {
            insert(&transaction, record)?;
            if stored(record)?.as_ref() != Some(record) {
                return Err(self.corrupt(id(record), differs));
            }
        }
        transaction.commit().map_err(sqlite)
    }

    /// The plan stored under `id`, if any; `Corrupt` when the stored record is not a plan that
    /// could have been made (an unreadable or out-of-range record is never used).
    pub fn plan(&self, id: &str) -> Result<Option<StoredPlan>, StoreError> {
        let row = self
            .connection
            .query_row(
                "SELECT axis, iteration, robot, plan FROM plans WHERE id = ?1",
                params![id],
                |row| {
                    Ok((
                        row.get::<_, String>(0)?,
                        row.get::<_, i64>(1)?,
                        row.get::<_, String>(2)?,
                        row.get::<_, String>(3)?,
                    ))
                },
            )
            .optional()
            .map_err(|e| self.sqlite(e))?;
        row.map(|(axis, iteration, robot, text)| {
            let plan: ExperimentPlan =
                serde_json::from_str(&text).map_err(|e| self.corrupt(id, e))?;
            check_plan(&plan).map_err(|message| self.corrupt(id, message))?;
            let iteration = usize::try_from(iteration)
                .ok()
                .filter(|k| *k <= MAX_ITERATIONS)
                .ok_or_else(|| self.corrupt(id, format!("iteration {iteration}")))?;
            Ok(StoredPlan {
                id: id.into(),
                axis,
                iteration,
                robot,
                plan,
            })
        })
        .transpose()
    }

    /// Stores the raw log and its fitted sample for plan `plan_id`, in one transaction. The same
    /// log again is a no-op; another log for a plan that has a sample is refused (nothing measured
    /// is ever replaced), and so is a log already stored for another plan (one flight is one
    /// plan's: the same log for two robots would make them look identical).
    /// `report` is how the log was read (JSON, see `flight_log::LogReport`), kept beside the
    /// sample.
    pub fn ingest(
        &mut self,
        plan_id: &str,
        content: &[u8],
        sample: &FrequencyResponseSample,
        report: &str,
    ) -> Result<Ingested, StoreError> {
        let text = serde_json::to_string(sample).map_err(|e| self.corrupt(plan_id, e))?;
        self.ingest_record(&SINUSOID_RECORDS, plan_id, content, &text, report)
    }

    /// [`Store::ingest`] for a flight of the multi-frequency design: its raw log and every axis'
    /// fitted samples (per axis of the study, in its order), under the same rules.
    pub fn ingest_flight(
        &mut self,
        flight_id: &str,
        content: &[u8],
        samples: &[Vec<FrequencyResponseSample>],
        report: &str,
    ) -> Result<Ingested, StoreError> {
        let text = serde_json::to_string(samples).map_err(|e| self.corrupt(flight_id, e))?;
        self.ingest_record(&FLIGHT_RECORDS, flight_id, content, &text, report)
    }

    fn ingest_record(
        &mut self,
        records: &Records,
        plan_id: &str,
        content: &[u8],
        text: &str,
        report: &str,
    ) -> Result<Ingested, StoreError> {
        let hash = content_hash(content);
        let path = self.path.display().to_string();
        let quoted = crate::text::quote(plan_id);
        let Records {
            logs,
            samples,
            key,
            fitted,
        } = records;
        let (transaction, sqlite) = self.begin()?;
        let existing: Option<(String, Vec<u8>)> = transaction
            .query_row(
                &format!(
                    "SELECT {logs}.hash, {logs}.content FROM {samples} JOIN {logs} ON {logs}.id = {samples}.log_id
                     WHERE {samples}.{key} = ?1"
                ),
                params![plan_id],
                |row| Ok((row.get(0)?, row.get(1)?)),
            )
            .optional()
            .map_err(sqlite)?;
        if let Some((stored_hash, stored_content)) = existing {
            return if stored_hash == hash && stored_content == content {
                Ok(Ingested::AlreadyStored)
            } else {
                Err(StoreError::Usage {
                    path,
                    message: format!(
                        "plan `{quoted}` already has a sample from another log; \
                         its measurement is kept (run `study next` for a new plan)"
                    ),
                })
            };
        }
        let elsewhere: Option<String> = {
            let mut statement = transaction
                .prepare(&format!(
                    "SELECT {key}, content FROM {logs} WHERE hash = ?1 AND {key} != ?2"
                ))
                .map_err(sqlite)?;
            let mut rows = statement.query(params![hash, plan_id]).map_err(sqlite)?;
            let mut found = None;
            while let Some(row) = rows.next().map_err(sqlite)? {
                let stored: Vec<u8> = row.get(1).map_err(sqlite)?;
                if stored == content {
                    found = Some(row.get(0).map_err(sqlite)?);
                    break;
                }
            }
            found
        };
        if let Some(other) = elsewhere {
            return Err(StoreError::Usage {
                path,
                message: format!(
                    "this log is already stored for plan `{}`: a flight serves one plan only; fly plan `{quoted}` and ingest its own log",
                    crate::text::quote(&other)
                ),
            });
        }
        transaction
            .execute(
                &format!("INSERT INTO {logs} ({key}, hash, content) VALUES (?1, ?2, ?3)"),
                params![plan_id, hash, content],
            )
            .map_err(sqlite)?;
        let log_id = transaction.last_insert_rowid();
        transaction
            .execute(
                &format!("INSERT INTO {samples} ({key}, log_id, {fitted}, report) VALUES (?1, ?2, ?3, ?4)"),
                params![plan_id, log_id, text, report],
            )
            .map_err(sqlite)?;
        transaction.commit().map_err(sqlite)?;
        Ok(Ingested::Stored)
    }

    /// Stores every robot's share of one flight (id, flight number, robot, plan as JSON) under its
    /// id, or checks that the stored one is the same, in one transaction.
    pub fn ensure_flights(&self, flights: &[StoredFlight]) -> Result<(), StoreError> {
        self.ensure_records(
            flights,
            |flight| &flight.id,
            |transaction, flight| {
                transaction.execute(
                    "INSERT OR IGNORE INTO flights (id, flight, robot, plan) VALUES (?1, ?2, ?3, ?4)",
                    params![flight.id, flight.flight as i64, flight.robot, flight.plan],
                ).map_err(|e| self.sqlite(e))?;
                Ok(())
            },
            |flight| self.flight(&flight.id),
            "a different flight is stored under this id (was the study's configuration edited?)",
        )
    }

    /// The flight stored under `id`, if any.
    pub fn flight(&self, id: &str) -> Result<Option<StoredFlight>, StoreError> {
        if self.version < 3 {
            return Ok(None);
        }
        let row = self
            .connection
            .query_row(
                "SELECT flight, robot, plan FROM flights WHERE id = ?1",
                params![id],
                |row| {
                    Ok((
                        row.get::<_, i64>(0)?,
                        row.get::<_, String>(1)?,
                        row.get::<_, String>(2)?,
                    ))
                },
            )
            .optional()
            .map_err(|e| self.sqlite(e))?;
        row.map(|(flight, robot, plan)| {
            let flight = usize::try_from(flight)
                .ok()
                .filter(|k| *k <= MAX_ITERATIONS)
                .ok_or_else(|| self.corrupt(id, format!("flight {flight}")))?;
            Ok(StoredFlight {
                id: id.into(),
                flight,
                robot,
                plan,
            })
        })
        .transpose()
    }

    /// Every stored flight's samples: (flight id, per axis the samples), in id order.
    pub fn flight_samples(&self) -> Result<Vec<(String, FlightSamples)>, StoreError> {
        if self.version < 3 {
            return Ok(Vec::new());
        }
        let rows = self.text_pairs(
            "SELECT flight_id, samples FROM flight_samples ORDER BY flight_id",
            [],
        )?;
        rows.into_iter()
            .map(|(id, text)| {
                let axes: Vec<Vec<serde_json::Value>> =
                    serde_json::from_str(&text).map_err(|e| self.corrupt(&id, e))?;
                let samples = axes
                    .iter()
                    .map(|axis| {
                        axis.iter()
                            .map(|value| self.read_sample(&id, &value.to_string()))
                            .collect::<Result<Vec<_>, _>>()
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok((id, samples))
            })
            .collect()
    }

    /// A stored sample, checked to be one a fit could have given.
    fn read_sample(&self, record: &str, text: &str) -> Result<FrequencyResponseSample, StoreError> {
        let sample: FrequencyResponseSample =
            serde_json::from_str(text).map_err(|e| self.corrupt(record, e))?;
        let valid = sample.omega_rad_s.is_finite()
            && sample.omega_rad_s > 0.0
            && sample.response.iter().all(|v| v.is_finite())
            && sample.standard_error.is_finite()
            && sample.standard_error >= 0.0
            && sample.harmonic_ratio.is_finite()
            && sample.harmonic_ratio >= 0.0;
        if valid {
            Ok(sample)
        } else {
            Err(self.corrupt(
                record,
                "a sample with a value that is not finite or out of range",
            ))
        }
    }

    /// Every stored sample with its plan, in plan order (axis, iteration, robot).
    pub fn samples(&self) -> Result<Vec<(StoredPlan, FrequencyResponseSample)>, StoreError> {
        let rows = self.text_pairs(
            "SELECT plans.id, samples.sample FROM samples JOIN plans ON plans.id = samples.plan_id
             ORDER BY plans.axis, plans.iteration, plans.robot",
            [],
        )?;
        rows.into_iter()
            .map(|(id, text)| {
                let plan = self
                    .plan(&id)?
                    .ok_or_else(|| self.corrupt(&id, "sample without a plan"))?;
                let sample = self.read_sample(&id, &text)?;
                Ok((plan, sample))
            })
            .collect()
    }

    /// Every sample of `robot` with its plan and raw log, in plan order.
    pub fn robot_samples(
        &self,
        robot: &str,
    ) -> Result<Vec<(StoredPlan, FrequencyResponseSample, Vec<u8>)>, StoreError> {
        let mut statement = self
            .connection
            .prepare(
                "SELECT plans.id, samples.sample, logs.content FROM samples
                 JOIN plans ON plans.id = samples.plan_id JOIN logs ON logs.id = samples.log_id
                 WHERE plans.robot = ?1 ORDER BY plans.axis, plans.iteration",
            )
            .map_err(|e| self.sqlite(e))?;
        let rows: Vec<(String, String, Vec<u8>)> = statement
            .query_map(params![robot], |row| {
                Ok((row.get(0)?, row.get(1)?, row.get(2)?))
            })
            .map_err(|e| self.sqlite(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.sqlite(e))?;
        rows.into_iter()
            .map(|(id, text, content)| {
                let plan = self
                    .plan(&id)?
                    .ok_or_else(|| self.corrupt(&id, "sample without a plan"))?;
                let sample = self.read_sample(&id, &text)?;
                Ok((plan, sample, content))
            })
            .collect()
    }

    /// Stores another study's samples (with their plans and raw logs) as imported, in one
    /// transaction; samples already imported for the same robot, axis and iteration are kept.
    /// Returns how many were new.
    pub fn import(
        &mut self,
        origin: &str,
        samples: &[(StoredPlan, FrequencyResponseSample, Vec<u8>)],
    ) -> Result<usize, StoreError> {
        let mut texts = Vec::with_capacity(samples.len());
        for (plan, sample, _) in samples {
            let plan_text =
                serde_json::to_string(&plan.plan).map_err(|e| self.corrupt(&plan.id, e))?;
            let sample_text =
                serde_json::to_string(sample).map_err(|e| self.corrupt(&plan.id, e))?;
            texts.push((plan_text, sample_text));
        }
        let (transaction, sqlite) = self.begin()?;
        let mut added = 0;
        for ((plan, _, content), (plan_text, sample_text)) in samples.iter().zip(&texts) {
            added += transaction
                .execute(
                    "INSERT OR IGNORE INTO imports (origin, robot, axis, iteration, plan, sample, content)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                    params![
                        origin,
                        plan.robot,
                        plan.axis,
                        plan.iteration as i64,
                        plan_text,
                        sample_text,
                        content
                    ],
                )
                .map_err(sqlite)?;
        }
        transaction.commit().map_err(sqlite)?;
        Ok(added)
    }

    /// Imported samples of `axis`: (robot, sample), ordered by robot and the origin's iteration.
    /// A version-1 store (opened read-only, so not migrated) has none.
    /// The rows of a query of two text columns.
    fn text_pairs(
        &self,
        sql: &str,
        parameters: impl rusqlite::Params,
    ) -> Result<Vec<(String, String)>, StoreError> {
        let mut statement = self.connection.prepare(sql).map_err(|e| self.sqlite(e))?;
        let rows = statement
            .query_map(parameters, |row| Ok((row.get(0)?, row.get(1)?)))
            .map_err(|e| self.sqlite(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.sqlite(e));
        rows
    }

    /// The seconds each stored log spans (`LogReport::seconds_logged`), by plan or flight id, for
    /// the logs ingested since reports are kept (schema 4).
    pub fn logged_seconds(&self) -> Result<BTreeMap<String, f64>, StoreError> {
        let mut seconds = BTreeMap::new();
        if self.version < 4 {
            return Ok(seconds);
        }
        for (table, key) in [("samples", "plan_id"), ("flight_samples", "flight_id")] {
            let rows = self.text_pairs(
                &format!("SELECT {key}, report FROM {table} WHERE report IS NOT NULL"),
                [],
            )?;
            for (id, text) in rows {
                let report: crate::flight_log::LogReport =
                    serde_json::from_str(&text).map_err(|e| self.corrupt(&id, e))?;
                if !(report.seconds_logged.is_finite() && report.seconds_logged >= 0.0) {
                    return Err(self.corrupt(&id, "a log report with a negative duration"));
                }
                seconds.insert(id, report.seconds_logged);
            }
        }
        Ok(seconds)
    }

    /// The number of imported samples on every axis.
    pub fn imported_count(&self) -> Result<usize, StoreError> {
        if self.version < 2 {
            return Ok(0);
        }
        self.connection
            .query_row("SELECT COUNT(*) FROM imports", [], |row| {
                row.get::<_, i64>(0)
            })
            .map(|n| n as usize)
            .map_err(|e| self.sqlite(e))
    }

    pub fn imported(
        &self,
        axis: &str,
    ) -> Result<Vec<(String, FrequencyResponseSample)>, StoreError> {
        if self.version < 2 {
            return Ok(Vec::new());
        }
        let rows = self.text_pairs(
            "SELECT robot, sample FROM imports WHERE axis = ?1 ORDER BY robot, iteration",
            params![axis],
        )?;
        rows.into_iter()
            .map(|(robot, text)| Ok((robot, self.read_sample("imports", &text)?)))
            .collect()
    }

    /// SQLite's own `PRAGMA integrity_check`.
    pub fn integrity_check(&self) -> Result<(), StoreError> {
        let result: String = self
            .connection
            .query_row("PRAGMA integrity_check", [], |row| row.get(0))
            .map_err(|e| self.sqlite(e))?;
        if result == "ok" {
            Ok(())
        } else {
            Err(self.corrupt("integrity_check", result))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard::experiment::DurationPolicy;

    fn temporary(name: &str) -> crate::temporary_store::TemporaryStore {
        crate::temporary_store::TemporaryStore::new(name)
    }

    fn sample(omega: f64) -> FrequencyResponseSample {
        FrequencyResponseSample {
            omega_rad_s: omega,
            response: [0.5, -0.25],
            standard_error: 1e-3,
            harmonic_ratio: 0.001,
            fitted_samples: 600,
            local: None,
        }
    }

    #[test]
    fn an_older_store_is_migrated_on_open_and_a_newer_one_refused() {
        let path = temporary("migrate");
        let connection = Connection::open(&path).unwrap();
        connection.execute_batch(MIGRATIONS[0]).unwrap();
        connection.pragma_update(None, "user_version", 1).unwrap();
        connection
            .execute("INSERT INTO study (key, value) VALUES ('config', 'v1')", [])
            .unwrap();
        drop(connection);
        let store = Store::open(&path).unwrap();
        assert_eq!(store.schema_version().unwrap(), MIGRATIONS.len());
        assert_eq!(store.config().unwrap(), "v1");
        assert!(store.imported("x").unwrap().is_empty());
        store
            .connection
            .pragma_update(None, "user_version", MIGRATIONS.len() + 1)
            .unwrap();
        drop(store);
        let error = Store::open(&path).err().unwrap().to_string();
        assert!(error.contains("newer"), "{error}");
    }

    #[test]
    fn only_shareguard_stores_are_opened_and_others_are_left_untouched() {
        let foreign = temporary("foreign");
        let connection = Connection::open(&foreign).unwrap();
        connection.execute_batch("CREATE TABLE foo (x)").unwrap();
        drop(connection);
        let empty = temporary("empty");
        std::fs::write(&empty, b"").unwrap();
        for path in [&foreign, &empty] {
            let before = std::fs::read(path).unwrap();
            for result in [Store::open(path), Store::open_read_only(path)] {
                assert!(
                    matches!(result, Err(StoreError::NotAStudy { .. })),
                    "{path:?}"
                );
            }
            assert_eq!(std::fs::read(path).unwrap(), before);
            for suffix in ["-wal", "-shm", "-journal"] {
                assert!(!Path::new(&format!("{}{suffix}", path.display())).exists());
            }
        }
        // A store from before the application id (version 2, WAL) is read as it is, and marked
        // and moved to the rollback journal when opened to write.
        let legacy = temporary("legacy");
        drop(Store::create(&legacy, "config = 1", "paper").unwrap());
        let connection = Connection::open(&legacy).unwrap();
        connection
            .execute_batch(
                "DROP TABLE flight_samples; DROP TABLE flight_logs; DROP TABLE flights;
                 ALTER TABLE samples DROP COLUMN report;",
            )
            .unwrap();
        connection.pragma_update(None, "user_version", 2).unwrap();
        connection.pragma_update(None, "application_id", 0).unwrap();
        connection
            .pragma_update(None, "journal_mode", "WAL")
            .unwrap();
        drop(connection);
        assert_eq!(
            Store::open_read_only(&legacy).unwrap().config().unwrap(),
            "config = 1"
        );
        drop(Store::open(&legacy).unwrap());
        let header = std::fs::read(&legacy).unwrap();
        assert_eq!(header[18], 1);
        assert_eq!(
            i32::from_be_bytes(header[68..72].try_into().unwrap()),
            APPLICATION_ID
        );
        // Its tables decide: another schema under version 2 and no application id is refused.
        let connection = Connection::open(&foreign).unwrap();
        connection.pragma_update(None, "user_version", 2).unwrap();
        drop(connection);
        assert!(matches!(
            Store::open(&foreign),
            Err(StoreError::NotAStudy { .. })
        ));
    }

    #[test]
    fn ingest_is_atomic_idempotent_and_never_replaces() {
        let path = temporary("ingest");
        let mut store = Store::create(&path, "config = 1", "paper").unwrap();
        assert!(Store::create(&path, "x", "paper").is_err());
        assert_eq!(store.schema_version().unwrap(), MIGRATIONS.len());
        let plan = StoredPlan {
            id: "x-0-t".into(),
            axis: "x".into(),
            iteration: 0,
            robot: "t".into(),
            plan: DurationPolicy::default().plan(1.5, 0.25),
        };
        store.ensure_plan(&plan).unwrap();
        store.ensure_plan(&plan).unwrap();
        let mut other = plan.clone();
        other.plan.amplitude = 0.2;
        assert!(store.ensure_plan(&other).is_err());
        assert_eq!(
            store.ingest("x-0-t", b"log", &sample(1.5), "{}").unwrap(),
            Ingested::Stored
        );
        assert_eq!(
            store.ingest("x-0-t", b"log", &sample(1.5), "{}").unwrap(),
            Ingested::AlreadyStored
        );
        assert!(store
            .ingest("x-0-t", b"another log", &sample(1.5), "{}")
            .is_err());
        // A sample for a plan that was never made violates the foreign key: nothing is stored.
        assert!(store.ingest("x-9-t", b"log", &sample(1.5), "{}").is_err());
        drop(store);
        let store = Store::open(&path).unwrap();
        assert_eq!(store.config().unwrap(), "config = 1");
        let samples = store.samples().unwrap();
        assert_eq!(samples.len(), 1);
        assert_eq!(samples[0].0, plan);
        assert_eq!(samples[0].1, sample(1.5));
        store.integrity_check().unwrap();
        assert!(Store::open(&temporary("missing")).is_err());
    }
}
