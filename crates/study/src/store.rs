//! The study's SQLite file: the configuration, every planned experiment, every raw log and every
//! fitted sample. The schema is versioned by `PRAGMA user_version` and migrated forward on open;
//! each ingest is one transaction, so a log and its sample are stored together or not at all.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rusqlite::{params, Connection, OptionalExtension, Transaction, TransactionBehavior};
use shareguard::experiment::{ExperimentPlan, FrequencyResponseSample};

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
];

/// What went wrong with the store; every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {message}")]
    Usage { path: String, message: String },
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

/// A planned experiment as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredPlan {
    pub id: String,
    pub axis: String,
    pub iteration: usize,
    pub robot: String,
    pub plan: ExperimentPlan,
}

/// What an ingest did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ingested {
    Stored,
    /// The same log was ingested for this plan before: nothing changed.
    AlreadyStored,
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

pub struct Store {
    connection: Connection,
    path: PathBuf,
}

impl Store {
    /// A new study file holding `config` (the study's TOML); refuses an existing file.
    pub fn create(path: &Path, config: &str) -> Result<Self, StoreError> {
        if path.exists() {
            return Err(StoreError::Usage {
                path: path.display().to_string(),
                message: "already exists: a study is never overwritten; choose another file".into(),
            });
        }
        let mut store = Self::connect(path)?;
        store.migrate()?;
        store
            .connection
            .execute(
                "INSERT INTO study (key, value) VALUES ('config', ?1)",
                params![config],
            )
            .map_err(|e| store.sqlite(e))?;
        Ok(store)
    }

    /// An existing study file, migrated to the current schema.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        if !path.is_file() {
            return Err(StoreError::Usage {
                path: path.display().to_string(),
                message: "no such study file: create one with `shareguard study new`".into(),
            });
        }
        let mut store = Self::connect(path)?;
        store.migrate()?;
        Ok(store)
    }

    fn connect(path: &Path) -> Result<Self, StoreError> {
        let sqlite = sqlite_at(path);
        let connection = Connection::open(path).map_err(sqlite)?;
        // Durable commits: a committed ingest survives a crash or a power cut.
        connection
            .execute_batch(
                "PRAGMA journal_mode = WAL; PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON;",
            )
            .map_err(sqlite)?;
        Ok(Self {
            connection,
            path: path.to_path_buf(),
        })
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

    fn corrupt(&self, record: &str, message: impl ToString) -> StoreError {
        StoreError::Corrupt {
            path: self.path.display().to_string(),
            record: record.into(),
            message: message.to_string(),
        }
    }

    /// Applies the migrations after the stored version, each in its own transaction.
    fn migrate(&mut self) -> Result<(), StoreError> {
        let version: usize = self
            .connection
            .query_row("PRAGMA user_version", [], |row| row.get(0))
            .map_err(|e| self.sqlite(e))?;
        if version > MIGRATIONS.len() {
            return Err(StoreError::Usage {
                path: self.path.display().to_string(),
                message: format!(
                    "schema version {version} is newer than this shareguard's {}: upgrade shareguard",
                    MIGRATIONS.len()
                ),
            });
        }
        for (k, migration) in MIGRATIONS.iter().enumerate().skip(version) {
            let (transaction, sqlite) = self.begin()?;
            transaction.execute_batch(migration).map_err(sqlite)?;
            transaction
                .pragma_update(None, "user_version", k + 1)
                .map_err(sqlite)?;
            transaction.commit().map_err(sqlite)?;
        }
        Ok(())
    }

    /// The schema version of the file.
    pub fn schema_version(&self) -> Result<usize, StoreError> {
        self.connection
            .query_row("PRAGMA user_version", [], |row| row.get(0))
            .map_err(|e| self.sqlite(e))
    }

    /// The study's configuration, as given to `create`.
    pub fn config(&self) -> Result<String, StoreError> {
        self.connection
            .query_row("SELECT value FROM study WHERE key = 'config'", [], |row| {
                row.get(0)
            })
            .map_err(|e| self.sqlite(e))
    }

    /// Stores a plan under its id, or checks that the stored one is the same.
    pub fn ensure_plan(&self, plan: &StoredPlan) -> Result<(), StoreError> {
        let text = serde_json::to_string(&plan.plan).map_err(|e| self.corrupt(&plan.id, e))?;
        self.connection
            .execute(
                "INSERT OR IGNORE INTO plans (id, axis, iteration, robot, plan) VALUES (?1, ?2, ?3, ?4, ?5)",
                params![plan.id, plan.axis, plan.iteration as i64, plan.robot, text],
            )
            .map_err(|e| self.sqlite(e))?;
        match self.plan(&plan.id)? {
            Some(stored) if stored == *plan => Ok(()),
            _ => Err(self.corrupt(
                &plan.id,
                "a different experiment is stored under this plan id (was the study's configuration edited?)",
            )),
        }
    }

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
            let plan = serde_json::from_str(&text).map_err(|e| self.corrupt(id, e))?;
            Ok(StoredPlan {
                id: id.into(),
                axis,
                iteration: iteration as usize,
                robot,
                plan,
            })
        })
        .transpose()
    }

    /// Stores the raw log and its fitted sample for plan `plan_id`, in one transaction. The same
    /// log again is a no-op; another log for a plan that has a sample is refused (nothing measured
    /// is ever replaced).
    pub fn ingest(
        &mut self,
        plan_id: &str,
        content: &[u8],
        sample: &FrequencyResponseSample,
    ) -> Result<Ingested, StoreError> {
        let hash = content_hash(content);
        let text = serde_json::to_string(sample).map_err(|e| self.corrupt(plan_id, e))?;
        let path = self.path.display().to_string();
        let (transaction, sqlite) = self.begin()?;
        let existing: Option<(String, Vec<u8>)> = transaction
            .query_row(
                "SELECT logs.hash, logs.content FROM samples JOIN logs ON logs.id = samples.log_id
                 WHERE samples.plan_id = ?1",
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
                        "plan `{plan_id}` already has a sample from another log; \
                         its measurement is kept (run `study next` for a new plan)"
                    ),
                })
            };
        }
        transaction
            .execute(
                "INSERT INTO logs (plan_id, hash, content) VALUES (?1, ?2, ?3)",
                params![plan_id, hash, content],
            )
            .map_err(sqlite)?;
        let log_id = transaction.last_insert_rowid();
        transaction
            .execute(
                "INSERT INTO samples (plan_id, log_id, sample) VALUES (?1, ?2, ?3)",
                params![plan_id, log_id, text],
            )
            .map_err(sqlite)?;
        transaction.commit().map_err(sqlite)?;
        Ok(Ingested::Stored)
    }

    /// Every stored sample with its plan, in plan order (axis, iteration, robot).
    pub fn samples(&self) -> Result<Vec<(StoredPlan, FrequencyResponseSample)>, StoreError> {
        let mut statement = self
            .connection
            .prepare(
                "SELECT plans.id, samples.sample FROM samples JOIN plans ON plans.id = samples.plan_id
                 ORDER BY plans.axis, plans.iteration, plans.robot",
            )
            .map_err(|e| self.sqlite(e))?;
        let rows: Vec<(String, String)> = statement
            .query_map([], |row| Ok((row.get(0)?, row.get(1)?)))
            .map_err(|e| self.sqlite(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.sqlite(e))?;
        rows.into_iter()
            .map(|(id, text)| {
                let plan = self
                    .plan(&id)?
                    .ok_or_else(|| self.corrupt(&id, "sample without a plan"))?;
                let sample = serde_json::from_str(&text).map_err(|e| self.corrupt(&id, e))?;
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
                "SELECT plans.id, logs.content FROM samples
                 JOIN plans ON plans.id = samples.plan_id JOIN logs ON logs.id = samples.log_id
                 WHERE plans.robot = ?1 ORDER BY plans.axis, plans.iteration",
            )
            .map_err(|e| self.sqlite(e))?;
        let rows: Vec<(String, Vec<u8>)> = statement
            .query_map(params![robot], |row| Ok((row.get(0)?, row.get(1)?)))
            .map_err(|e| self.sqlite(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.sqlite(e))?;
        let samples: BTreeMap<String, FrequencyResponseSample> = self
            .samples()?
            .into_iter()
            .map(|(plan, sample)| (plan.id, sample))
            .collect();
        rows.into_iter()
            .map(|(id, content)| {
                let plan = self
                    .plan(&id)?
                    .ok_or_else(|| self.corrupt(&id, "sample without a plan"))?;
                Ok((plan, samples[&id], content))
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
        let (transaction, sqlite) = self.begin()?;
        let mut added = 0;
        for (plan, sample, content) in samples {
            let plan_text = serde_json::to_string(&plan.plan).expect("a plan serialises");
            let sample_text = serde_json::to_string(sample).expect("a sample serialises");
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
    pub fn imported(
        &self,
        axis: &str,
    ) -> Result<Vec<(String, FrequencyResponseSample)>, StoreError> {
        let mut statement = self
            .connection
            .prepare("SELECT robot, sample FROM imports WHERE axis = ?1 ORDER BY robot, iteration")
            .map_err(|e| self.sqlite(e))?;
        let rows: Vec<(String, String)> = statement
            .query_map(params![axis], |row| Ok((row.get(0)?, row.get(1)?)))
            .map_err(|e| self.sqlite(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.sqlite(e))?;
        rows.into_iter()
            .map(|(robot, text)| {
                let sample = serde_json::from_str(&text).map_err(|e| self.corrupt("imports", e))?;
                Ok((robot, sample))
            })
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

    fn temporary(name: &str) -> PathBuf {
        let path =
            std::env::temp_dir().join(format!("shareguard-store-{name}-{}.db", std::process::id()));
        for suffix in ["", "-wal", "-shm"] {
            let _ = std::fs::remove_file(format!("{}{suffix}", path.display()));
        }
        path
    }

    fn sample(omega: f64) -> FrequencyResponseSample {
        FrequencyResponseSample {
            omega_rad_s: omega,
            response: [0.5, -0.25],
            standard_error: 1e-3,
            harmonic_ratio: 0.001,
            fitted_samples: 600,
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
    fn ingest_is_atomic_idempotent_and_never_replaces() {
        let path = temporary("ingest");
        let mut store = Store::create(&path, "config = 1").unwrap();
        assert!(Store::create(&path, "x").is_err());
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
            store.ingest("x-0-t", b"log", &sample(1.5)).unwrap(),
            Ingested::Stored
        );
        assert_eq!(
            store.ingest("x-0-t", b"log", &sample(1.5)).unwrap(),
            Ingested::AlreadyStored
        );
        assert!(store.ingest("x-0-t", b"another log", &sample(1.5)).is_err());
        // A sample for a plan that was never made violates the foreign key: nothing is stored.
        assert!(store.ingest("x-9-t", b"log", &sample(1.5)).is_err());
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
