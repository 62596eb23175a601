//! Staging, the commit record, the swaps, and the recovery of a
//! transaction that a killed run left half done (see the module
//! documentation of [`super`] for the protocol).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use super::manifest::{self, MANIFEST, Manifest, manifest_path, set_identity};
use super::{Claim, FileSet, OutputError, parent, sibling};

/// A transaction id unique to this process and moment: pid, clock and a
/// counter (hex, no `.`, so that suffixes parse back).
pub(crate) fn new_id() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!(
        "{:x}-{:x}-{:x}",
        std::process::id(),
        nanos,
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// Whether `text` has the form of a [`new_id`] (three lowercase hex
/// numbers joined by `-`).
pub(crate) fn is_id(text: &str) -> bool {
    let parts: Vec<&str> = text.split('-').collect();
    parts.len() == 3
        && parts.iter().all(|p| {
            !p.is_empty()
                && p.bytes()
                    .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
        })
}

/// One member of a committed transaction, as its commit record lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Member {
    target: String,
    stage: String,
    /// SHA-256 of the new set's manifest: the set's identity.
    set: String,
}

/// The commit record, one copy beside every member's target. The
/// transaction is committed once every copy exists; copies are removed
/// only after every swap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Record {
    transaction: String,
    members: Vec<Member>,
}

fn record_path(target: &Path, id: &str) -> PathBuf {
    sibling(target, &format!("{id}.commit"))
}

fn old_path(target: &Path, id: &str) -> PathBuf {
    sibling(target, &format!("{id}.old"))
}

/// How a staged set was put in place, so that it can be undone.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Installed {
    /// Swapped with the old directory, which is now at the stage path.
    Exchanged,
    /// Old directory renamed to `.old`, stage renamed to the target.
    Renamed,
    /// There was no old directory.
    Created,
}

/// What the hidden sibling `.NAME.muplc-SUFFIX` is.
#[derive(Debug, Clone, PartialEq)]
enum Leftover {
    Stage(String),
    Old(String),
    Record(String),
    Partial,
}

fn classify(suffix: &str) -> Option<Leftover> {
    if suffix == "lock" {
        return None;
    }
    Some(if let Some(id) = suffix.strip_suffix(".commit") {
        Leftover::Record(id.to_string())
    } else if let Some(id) = suffix.strip_suffix(".old") {
        Leftover::Old(id.to_string())
    } else if suffix.ends_with(".part") || suffix.contains('.') {
        Leftover::Partial
    } else {
        Leftover::Stage(suffix.to_string())
    })
}

/// The hidden siblings of `target` that a transaction made.
fn leftovers(target: &Path) -> Vec<(PathBuf, Leftover)> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = format!(".{name}.muplc-");
    let Ok(entries) = std::fs::read_dir(parent(target)) else {
        return Vec::new();
    };
    let mut found: Vec<(PathBuf, Leftover)> = entries
        .filter_map(Result::ok)
        .filter_map(|entry| {
            let file_name = entry.file_name();
            let suffix = file_name.to_str()?.strip_prefix(&prefix)?.to_string();
            Some((entry.path(), classify(&suffix)?))
        })
        .collect();
    found.sort_by(|a, b| a.0.cmp(&b.0));
    found
}

/// The temporaries that killed single-file writes of `target` left: the
/// regular files among its staging leftovers whose suffix is a
/// transaction id ([`super::write_file`]).
pub(crate) fn stale_file_temporaries(target: &Path) -> Vec<PathBuf> {
    leftovers(target)
        .into_iter()
        .filter(|(path, kind)| {
            matches!(kind, Leftover::Stage(id) if is_id(id))
                && std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file())
        })
        .map(|(path, _)| path)
        .collect()
}

fn exists(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok()
}

/// The set's files, checked: plain relative paths, no duplicates, no
/// manifest among them, no file where another needs a directory.
fn checked_files(set: &FileSet) -> Result<BTreeMap<String, &[u8]>, OutputError> {
    let bad = |message: String| OutputError::BadSet {
        dir: set.dir.clone(),
        message,
    };
    let mut files = BTreeMap::new();
    for (path, bytes) in &set.files {
        let name = manifest_path(path)
            .ok_or_else(|| bad(format!("{} is not a plain relative path", path.display())))?;
        if name == MANIFEST {
            return Err(bad(format!("{MANIFEST} is written by the transaction")));
        }
        if files.insert(name.clone(), bytes.as_slice()).is_some() {
            return Err(bad(format!("{name} is listed twice")));
        }
    }
    for name in files.keys() {
        let mut prefix = name.as_str();
        while let Some((up, _)) = prefix.rsplit_once('/') {
            if files.contains_key(up) {
                return Err(bad(format!("{up} is a file and a directory")));
            }
            prefix = up;
        }
    }
    Ok(files)
}

/// `error` noting what is left behind.
fn with_leftovers(error: OutputError, left: Vec<PathBuf>) -> OutputError {
    match error {
        OutputError::Io {
            path,
            operation,
            message,
            leftovers,
        } => OutputError::Io {
            path,
            operation,
            message,
            leftovers: leftovers.into_iter().chain(left).collect(),
        },
        other => other,
    }
}

/// A set staged for its target.
struct Staged {
    target: PathBuf,
    stage: PathBuf,
    identity: String,
    installed: Option<Installed>,
}

impl Claim {
    /// Writes `sets` as one transaction: afterwards every target holds its
    /// new set, or (on an error) every target is as it was. Each set's
    /// `dir` must be one of the claimed directories, as given to
    /// [`Claim::new`]; claimed directories without a set are left as they
    /// are. Returns the directories written.
    pub fn commit(self, sets: &[FileSet]) -> Result<Vec<PathBuf>, OutputError> {
        let mut plan = Vec::new();
        for set in sets {
            let target = self
                .resolved(&set.dir)
                .ok_or_else(|| OutputError::BadSet {
                    dir: set.dir.clone(),
                    message: "is not a directory this run claimed".to_string(),
                })?
                .to_path_buf();
            if plan.iter().any(|(t, _, _): &(PathBuf, _, _)| *t == target) {
                return Err(OutputError::BadSet {
                    dir: set.dir.clone(),
                    message: "has two sets".to_string(),
                });
            }
            plan.push((target, set, checked_files(set)?));
        }
        // Files may have appeared since the claim: check again, under the lock.
        for (target, set, _) in &plan {
            manifest::check_owned(target, &set.dir)?;
        }
        let id = new_id();
        let mut staged: Vec<Staged> = Vec::new();
        for (target, set, files) in &plan {
            let stage = sibling(target, &id);
            staged.push(Staged {
                target: target.clone(),
                stage: stage.clone(),
                identity: String::new(),
                installed: None,
            });
            match self.stage(target, &stage, &set.run, files) {
                Ok(identity) => {
                    if let Some(last) = staged.last_mut() {
                        last.identity = identity;
                    }
                }
                Err(e) => return Err(self.abort(&staged, &id, e)),
            }
        }
        if staged.len() > 1
            && let Err(e) = self.write_records(&staged, &id)
        {
            return Err(self.abort(&staged, &id, e));
        }
        for k in 0..staged.len() {
            match self.install(&staged[k].target, &staged[k].stage, &id) {
                Ok(how) => staged[k].installed = Some(how),
                Err(e) => return Err(self.abort(&staged, &id, e)),
            }
        }
        // Committed: what remains is tidying up, which a next run would
        // also do, so its failures do not fail this one.
        for s in &staged {
            let _ = self.ops.remove_file(&record_path(&s.target, &id));
        }
        for s in &staged {
            self.remove_retired(s, &id);
        }
        for dir in staged
            .iter()
            .map(|s| parent(&s.target))
            .collect::<BTreeSet<_>>()
        {
            let _ = self.ops.sync_dir(dir);
        }
        Ok(plan.into_iter().map(|(t, _, _)| t).collect())
    }

    /// Writes the set into the fresh directory `stage`: files first, each
    /// fsynced, the manifest last, then the directories. Returns the set's
    /// identity (SHA-256 of its manifest).
    fn stage(
        &self,
        target: &Path,
        stage: &Path,
        run: &str,
        files: &BTreeMap<String, &[u8]>,
    ) -> Result<String, OutputError> {
        let io = |path: &Path, op, e| OutputError::io(path, op, e);
        self.ops
            .create_dir(stage)
            .map_err(|e| io(stage, "creating the staging directory", e))?;
        let mut dirs = BTreeSet::new();
        for (name, bytes) in files {
            let mut prefix = String::new();
            for part in name
                .split('/')
                .collect::<Vec<_>>()
                .split_last()
                .map_or(&[][..], |s| s.1)
            {
                if !prefix.is_empty() {
                    prefix.push('/');
                }
                prefix.push_str(part);
                if dirs.insert(prefix.clone()) {
                    let dir = stage.join(&prefix);
                    self.ops
                        .create_dir(&dir)
                        .map_err(|e| io(&dir, "creating", e))?;
                }
            }
            let path = stage.join(name);
            self.ops
                .write_new(&path, bytes)
                .map_err(|e| io(&target.join(name), "writing", e))?;
        }
        let manifest = Manifest::of(run, files).to_bytes();
        let path = stage.join(MANIFEST);
        self.ops
            .write_new(&path, &manifest)
            .map_err(|e| io(&target.join(MANIFEST), "writing", e))?;
        for dir in dirs.iter().rev() {
            let dir = stage.join(dir);
            self.ops
                .sync_dir(&dir)
                .map_err(|e| io(&dir, "syncing", e))?;
        }
        // The new directory keeps the old one's permissions (set once it is
        // written: they may not let its owner write).
        if let Ok(meta) = std::fs::metadata(target) {
            let _ = std::fs::set_permissions(stage, meta.permissions());
        }
        self.ops
            .sync_dir(stage)
            .map_err(|e| io(stage, "syncing", e))?;
        let up = parent(target);
        self.ops.sync_dir(up).map_err(|e| io(up, "syncing", e))?;
        Ok(manifest::sha256_hex(&manifest))
    }

    /// One copy of the commit record beside every member's target.
    fn write_records(&self, staged: &[Staged], id: &str) -> Result<(), OutputError> {
        let record = Record {
            transaction: id.to_string(),
            members: staged
                .iter()
                .map(|s| Member {
                    target: s.target.to_string_lossy().into_owned(),
                    stage: s.stage.to_string_lossy().into_owned(),
                    set: s.identity.clone(),
                })
                .collect(),
        };
        let bytes = serde_json::to_vec_pretty(&record).unwrap_or_default();
        for s in staged {
            let path = record_path(&s.target, id);
            let partial = sibling(&s.target, &format!("{id}.commit.part"));
            let io = |op, e| OutputError::io(&path, op, e);
            self.ops
                .write_new(&partial, &bytes)
                .map_err(|e| io("writing the commit record", e))?;
            self.ops
                .rename(&partial, &path)
                .map_err(|e| io("writing the commit record", e))?;
            let up = parent(&s.target);
            self.ops
                .sync_dir(up)
                .map_err(|e| OutputError::io(up, "syncing", e))?;
        }
        Ok(())
    }

    /// Puts `stage` in place of `target` and makes that durable.
    fn install(&self, target: &Path, stage: &Path, id: &str) -> Result<Installed, OutputError> {
        let io = |op, e| OutputError::io(target, op, e);
        let how = if exists(target) {
            if self
                .ops
                .exchange(stage, target)
                .map_err(|e| io("swapping in the new set", e))?
            {
                Installed::Exchanged
            } else {
                let old = old_path(target, id);
                self.ops
                    .rename(target, &old)
                    .map_err(|e| io("moving the old set aside", e))?;
                if let Err(e) = self.ops.rename(stage, target) {
                    let _ = self.ops.rename(&old, target);
                    return Err(io("renaming the new set into place", e));
                }
                Installed::Renamed
            }
        } else {
            self.ops
                .rename(stage, target)
                .map_err(|e| io("renaming the new set into place", e))?;
            Installed::Created
        };
        let up = parent(target);
        if let Err(e) = self.ops.sync_dir(up) {
            // Not durable, so not done: undo it like a failed swap.
            let _ = self.uninstall(target, stage, id, how);
            return Err(OutputError::io(up, "syncing", e));
        }
        Ok(how)
    }

    /// Undoes [`Claim::install`].
    fn uninstall(
        &self,
        target: &Path,
        stage: &Path,
        id: &str,
        how: Installed,
    ) -> std::io::Result<()> {
        match how {
            Installed::Exchanged => {
                self.ops.exchange(stage, target)?;
            }
            Installed::Renamed => {
                self.ops.rename(target, stage)?;
                self.ops.rename(&old_path(target, id), target)?;
            }
            Installed::Created => self.ops.rename(target, stage)?,
        }
        self.ops.sync_dir(parent(target))
    }

    /// Removes what an installed (or abandoned) member leaves beside its
    /// target; returns what could not be removed.
    fn remove_retired(&self, s: &Staged, id: &str) -> Vec<PathBuf> {
        let mut left = Vec::new();
        for path in [s.stage.clone(), old_path(&s.target, id)] {
            if exists(&path) && self.ops.remove_dir_all(&path).is_err() {
                left.push(path);
            }
        }
        left
    }

    /// After `error`: swaps back what was installed, removes the records
    /// and the staging directories, and returns the error with what could
    /// not be removed. If a swap cannot be undone, everything is left in
    /// place: the records then make the next run complete the transaction.
    fn abort(&self, staged: &[Staged], id: &str, error: OutputError) -> OutputError {
        let mut left = Vec::new();
        for s in staged.iter().rev() {
            if let Some(how) = s.installed
                && self.uninstall(&s.target, &s.stage, id, how).is_err()
            {
                return with_leftovers(error, staged.iter().map(|s| s.stage.clone()).collect());
            }
        }
        for s in staged {
            for path in [
                record_path(&s.target, id),
                sibling(&s.target, &format!("{id}.commit.part")),
            ] {
                if exists(&path) && self.ops.remove_file(&path).is_err() {
                    left.push(path);
                }
            }
        }
        for s in staged {
            left.extend(self.remove_retired(s, id));
        }
        with_leftovers(error, left)
    }

    /// Completes or rolls back what a killed run left beside the claimed
    /// targets (locking the other members of its transaction too), then
    /// removes every leftover.
    pub(crate) fn recover(&mut self) -> Result<(), OutputError> {
        // Records name members that this claim may not hold yet.
        let mut records: BTreeMap<String, Record> = BTreeMap::new();
        loop {
            let targets: Vec<PathBuf> = self.locks.iter().map(|l| l.target.clone()).collect();
            let mut more = Vec::new();
            for target in &targets {
                for (path, kind) in leftovers(target) {
                    if let Leftover::Record(id) = kind
                        && !records.contains_key(&id)
                        && let Some(record) = std::fs::read(&path)
                            .ok()
                            .and_then(|b| serde_json::from_slice::<Record>(&b).ok())
                            .filter(|r| r.transaction == id)
                    {
                        more.extend(
                            record
                                .members
                                .iter()
                                .map(|m| PathBuf::from(&m.target))
                                .filter(|t| !targets.contains(t)),
                        );
                        records.insert(id, record);
                    }
                }
            }
            if more.is_empty() {
                break;
            }
            for target in more {
                self.lock(&target)?;
            }
        }
        for (id, record) in &records {
            let committed = record
                .members
                .iter()
                .all(|m| exists(&record_path(Path::new(&m.target), id)));
            if committed {
                for member in &record.members {
                    self.roll_forward(member, id)?;
                }
            }
        }
        for lock in &self.locks {
            for (path, kind) in leftovers(&lock.target) {
                let removed = match kind {
                    // A set moved aside whose replacement never came: put
                    // it back rather than lose it.
                    Leftover::Old(_) if !exists(&lock.target) => {
                        self.ops.rename(&path, &lock.target)
                    }
                    Leftover::Stage(_) | Leftover::Old(_) if path.is_dir() => {
                        self.ops.remove_dir_all(&path)
                    }
                    _ => self.ops.remove_file(&path),
                };
                removed.map_err(|e| OutputError::io(&path, "removing a leftover", e))?;
            }
        }
        Ok(())
    }

    /// Puts a committed member's new set in place if it is not yet.
    fn roll_forward(&self, member: &Member, id: &str) -> Result<(), OutputError> {
        let target = Path::new(&member.target);
        let stage = Path::new(&member.stage);
        if set_identity(target).as_deref() == Some(member.set.as_str()) {
            return Ok(());
        }
        if set_identity(stage).as_deref() != Some(member.set.as_str()) {
            // Neither holds the new set: nothing to complete.
            return Ok(());
        }
        self.install(target, stage, id).map(|_| ())
    }
}
