//! Writing a run's outputs as one transaction: every output directory is
//! replaced whole, by a complete set of files computed beforehand, or not
//! at all; nothing muplc did not write is ever deleted.
//!
//! The module knows files and directories, not control: a caller computes
//! every byte first, [`Claim`]s the output directories before any work
//! (path rules, ownership, a lock), and at the end [`Claim::commit`]s the
//! [`FileSet`]s it decides to write — all of them, or only some (a run
//! whose controller fails a check writes its report and leaves the PLC
//! directory as it was).
//!
//! # The rules
//! - **Ownership.** muplc writes `muplc-manifest.json` last into every
//!   output directory: the run (config hash) and the SHA-256 of every other
//!   file. An existing directory is replaced only if it is empty or holds
//!   exactly the files its manifest lists, unchanged; anything else (no
//!   manifest, a file a user added or edited, a link) is refused.
//! - **Paths.** Refused before any work: a directory that overlaps another
//!   output of the run, an existing file, a link, the working directory or
//!   one of its parents, a directory holding the config or the data the
//!   run reads, `/`, a top-level directory, the home directory, and
//!   anything under the system trees (`/usr`, `/etc`, `/proc`, …).
//! - **One transaction.** Each set is written into a fresh staging
//!   directory beside its target (`.NAME.muplc-ID`), each file fsynced,
//!   the manifest last, the directories fsynced. With more than one set, a
//!   commit record is then written beside every target; from then on the
//!   transaction rolls forward. Each target is swapped with its staging
//!   directory by one `renameat2(RENAME_EXCHANGE)` (two renames where the
//!   file system lacks it), the parent fsynced, and the old sets and the
//!   records are removed. A failure before the swaps removes the staging
//!   directories; a failure between them swaps the done ones back. A run
//!   killed between the swaps is completed by the next run that claims one
//!   of its directories, before that run does anything else; a killed run
//!   leaves hidden `.NAME.muplc-*` entries only until then.
//! - **A lock per output directory** (`.NAME.muplc-lock` beside it, held
//!   for the whole run with `flock`, removed at the end): a second run on
//!   the same outputs stops at once with "in use".
//! - **Single files** ([`write_file`], the `-o` outputs of the stage
//!   subcommands): a hidden temporary beside the file, renamed over it,
//!   under the file's lock; the temporaries a killed write left are
//!   removed by the next write of that file.

mod disk;
pub mod manifest;
mod transaction;

#[cfg(test)]
mod tests;

use std::fs::File;
use std::path::{Component, Path, PathBuf};

use disk::{Disk, Ops};
pub use manifest::{MANIFEST, Manifest};

/// Why outputs could not be claimed or written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The configured output location is not muplc's to write (bad input).
    #[error("{}: {reason}", path.display())]
    Refused { path: PathBuf, reason: String },
    /// Another run holds the output (bad input: run one at a time).
    #[error(
        "{}: in use by another muplc run{}; wait for it to finish",
        path.display(),
        pid.map(|p| format!(" (pid {p})")).unwrap_or_default()
    )]
    InUse { path: PathBuf, pid: Option<u32> },
    /// A file-system operation failed; the previous outputs are intact.
    #[error("{}: {operation}: {message}{}", path.display(), note(.leftovers))]
    Io {
        path: PathBuf,
        operation: &'static str,
        message: String,
        /// Hidden entries that could not be removed (the next run removes
        /// them).
        leftovers: Vec<PathBuf>,
    },
    /// A set the caller built is not a set of files (a bug of the caller).
    #[error("{}: {message}", dir.display())]
    BadSet { dir: PathBuf, message: String },
}

fn note(leftovers: &[PathBuf]) -> String {
    if leftovers.is_empty() {
        String::new()
    } else {
        format!(
            " (the outputs are as before; {} could not be removed, the next run removes it)",
            leftovers
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

impl OutputError {
    /// Whether the error is about the user's choice of output location (exit
    /// code 2), as opposed to a write that failed.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            OutputError::Refused { .. } | OutputError::InUse { .. }
        )
    }

    fn io(path: &Path, operation: &'static str, e: std::io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            operation,
            message: e.to_string(),
            leftovers: Vec::new(),
        }
    }
}

/// The complete contents of one output directory, in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct FileSet {
    /// The directory, as configured (relative to the working directory or
    /// absolute); it must be one the [`Claim`] holds.
    pub dir: PathBuf,
    /// The run the files belong to (the config hash), for the manifest.
    pub run: String,
    /// Relative path → bytes; the manifest is added.
    pub files: Vec<(PathBuf, Vec<u8>)>,
}

impl FileSet {
    pub fn new(dir: impl Into<PathBuf>, run: &str, files: Vec<(PathBuf, Vec<u8>)>) -> Self {
        FileSet {
            dir: dir.into(),
            run: run.to_string(),
            files,
        }
    }
}

/// What the output directories must keep clear of: the files the run
/// reads. No output directory may be or contain one of them.
#[derive(Debug, Clone, Default)]
pub struct Protected {
    pub inputs: Vec<PathBuf>,
}

/// Output directories claimed for one run: checked against the path rules
/// and for ownership, interrupted transactions on them completed, and
/// locked until the claim is dropped or committed.
pub struct Claim {
    ops: Box<dyn Ops>,
    /// (as configured, resolved absolute path), in claim order.
    targets: Vec<(PathBuf, PathBuf)>,
    locks: Vec<Lock>,
}

impl std::fmt::Debug for Claim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Claim")
            .field("targets", &self.targets)
            .finish_non_exhaustive()
    }
}

impl Claim {
    /// Claims `dirs` (relative to the working directory or absolute) for a
    /// run that reads `protected`: the path rules, the lock, recovery of an
    /// interrupted transaction, then ownership. Call it before any work.
    pub fn new(dirs: &[&Path], protected: &Protected) -> Result<Claim, OutputError> {
        Claim::with_ops(Box::new(Disk), dirs, protected)
    }

    pub(crate) fn with_ops(
        ops: Box<dyn Ops>,
        dirs: &[&Path],
        protected: &Protected,
    ) -> Result<Claim, OutputError> {
        let targets = check_paths(dirs, protected)?;
        let mut claim = Claim {
            ops,
            targets: Vec::new(),
            locks: Vec::new(),
        };
        for (given, resolved) in targets {
            claim.lock(&resolved).map_err(|e| match e {
                OutputError::InUse { pid, .. } => OutputError::InUse {
                    path: given.clone(),
                    pid,
                },
                other => other,
            })?;
            claim.targets.push((given, resolved));
        }
        claim.recover()?;
        for (given, resolved) in &claim.targets {
            manifest::check_owned(resolved, given)?;
        }
        Ok(claim)
    }

    /// The resolved path of a claimed directory given as configured.
    fn resolved(&self, dir: &Path) -> Option<&Path> {
        self.targets
            .iter()
            .find(|(given, _)| given == dir)
            .map(|(_, resolved)| resolved.as_path())
    }

    /// Locks `target` unless this claim already holds it.
    fn lock(&mut self, target: &Path) -> Result<(), OutputError> {
        if self.locks.iter().any(|l| l.target == target) {
            return Ok(());
        }
        self.locks.push(Lock::acquire(target)?);
        Ok(())
    }
}

/// `.NAME.muplc-SUFFIX` beside `target`.
pub(crate) fn sibling(target: &Path, suffix: &str) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.muplc-{suffix}"))
}

/// The parent directory of a resolved target (resolved targets always
/// have one).
pub(crate) fn parent(target: &Path) -> &Path {
    target.parent().unwrap_or(Path::new("/"))
}

/// An exclusive `flock` on `.NAME.muplc-lock` beside the target, whose
/// file holds the owner's pid. The file is removed while the lock is held
/// (and a locker that finds its file replaced tries again), so no lock
/// file outlives a run that ends normally.
struct Lock {
    target: PathBuf,
    path: PathBuf,
    file: Option<File>,
    /// Parent directories the lock had to create (innermost last), removed
    /// again if they are empty at the end.
    created: Vec<PathBuf>,
}

impl Lock {
    fn acquire(target: &Path) -> Result<Lock, OutputError> {
        use std::io::{Read, Seek, Write};
        use std::os::unix::fs::MetadataExt;
        let parent = parent(target);
        let mut created = Vec::new();
        for dir in parent.ancestors().collect::<Vec<_>>().into_iter().rev() {
            if std::fs::symlink_metadata(dir).is_err() {
                std::fs::create_dir(dir).map_err(|e| OutputError::Refused {
                    path: dir.to_path_buf(),
                    reason: format!("cannot be created: {e}"),
                })?;
                created.push(dir.to_path_buf());
            }
        }
        let path = sibling(target, "lock");
        let mut lock = Lock {
            target: target.to_path_buf(),
            path: path.clone(),
            file: None,
            created,
        };
        for _ in 0..8 {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| OutputError::Refused {
                    path: parent.to_path_buf(),
                    reason: format!("cannot hold muplc's lock file: {e}"),
                })?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut text = String::new();
                    let _ = file.read_to_string(&mut text);
                    return Err(OutputError::InUse {
                        path: target.to_path_buf(),
                        pid: text.trim().parse().ok(),
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => {
                    return Err(OutputError::io(&path, "locking", e));
                }
            }
            // The previous holder may have removed the file between our
            // open and our lock: then the lock is on a dead inode.
            let same = match (file.metadata(), std::fs::symlink_metadata(&path)) {
                (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
                _ => false,
            };
            if !same {
                continue;
            }
            let _ = file.set_len(0);
            let _ = file.rewind();
            let _ = write!(file, "{}", std::process::id());
            lock.file = Some(file);
            return Ok(lock);
        }
        Err(OutputError::InUse {
            path: target.to_path_buf(),
            pid: None,
        })
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        if self.file.is_some() {
            let _ = std::fs::remove_file(&self.path);
        }
        self.file = None;
        for dir in self.created.iter().rev() {
            // Only if empty: another run may have put its outputs there.
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// System trees no output may go into.
const SYSTEM_TREES: [&str; 13] = [
    "/bin", "/boot", "/dev", "/etc", "/lib", "/lib32", "/lib64", "/libx32", "/proc", "/run",
    "/sbin", "/sys", "/usr",
];

/// Places under the system trees meant for anyone's files (`/dev/shm` is
/// a tmpfs).
const WRITABLE_EXCEPTIONS: [&str; 1] = ["/dev/shm"];

/// Longest output directory name (the hidden siblings add about 40
/// characters; names are limited to 255 bytes).
const MAX_NAME_BYTES: usize = 200;

/// The path with its existing part resolved (links, `.`, `..`) and the
/// rest normalized; the last component is kept as named (it may be a link,
/// which the ownership check refuses rather than follows).
fn resolve(path: &Path, cwd: &Path) -> PathBuf {
    let absolute = cwd.join(path);
    let last = absolute.components().next_back();
    if !matches!(last, Some(Component::Normal(_))) {
        // `.`, `..` or `/`: an existing directory, named by what it is.
        return absolute.canonicalize().unwrap_or(absolute);
    }
    let name = absolute.file_name().unwrap_or_default().to_os_string();
    let mut resolved = resolve_existing(parent(&absolute));
    resolved.push(name);
    resolved
}

/// `dir` canonicalized as far as it exists, the rest appended lexically.
fn resolve_existing(dir: &Path) -> PathBuf {
    let mut tail = Vec::new();
    let mut base = dir;
    loop {
        if let Ok(canonical) = base.canonicalize() {
            let mut out = canonical;
            for component in tail.iter().rev() {
                match component {
                    Component::ParentDir => {
                        out.pop();
                    }
                    Component::Normal(part) => out.push(part),
                    _ => {}
                }
            }
            return out;
        }
        match (base.components().next_back(), base.parent()) {
            (Some(component), Some(up)) => {
                tail.push(component);
                base = up;
            }
            _ => return dir.to_path_buf(),
        }
    }
}

/// The path rules of the module documentation, for the configured
/// directories; returns (as configured, resolved) for each.
fn check_paths(
    dirs: &[&Path],
    protected: &Protected,
) -> Result<Vec<(PathBuf, PathBuf)>, OutputError> {
    let cwd = std::env::current_dir().map_err(|e| OutputError::Refused {
        path: PathBuf::from("."),
        reason: format!("the working directory cannot be read: {e}"),
    })?;
    let cwd = cwd.canonicalize().unwrap_or(cwd);
    let home = std::env::var_os("HOME")
        .map(PathBuf::from)
        .and_then(|h| h.canonicalize().ok());
    let inputs: Vec<PathBuf> = protected.inputs.iter().map(|p| resolve(p, &cwd)).collect();
    let mut out: Vec<(PathBuf, PathBuf)> = Vec::new();
    for &dir in dirs {
        let refuse = |reason: String| OutputError::Refused {
            path: dir.to_path_buf(),
            reason,
        };
        if dir.as_os_str().is_empty() {
            return Err(refuse("is empty; name an output directory".to_string()));
        }
        let resolved = resolve(dir, &cwd);
        let Some(text) = resolved.to_str() else {
            return Err(refuse("is not valid UTF-8".to_string()));
        };
        let name = resolved
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if resolved.components().count() <= 2 {
            return Err(refuse(format!(
                "is {text}, the root or a top-level directory; choose a directory of its own"
            )));
        }
        if let Some(tree) = SYSTEM_TREES
            .iter()
            .find(|tree| resolved.starts_with(Path::new(tree)))
            && !WRITABLE_EXCEPTIONS
                .iter()
                .any(|w| resolved.starts_with(w) && resolved != Path::new(w))
        {
            return Err(refuse(format!("lies under the system directory {tree}")));
        }
        if home.as_deref() == Some(resolved.as_path()) {
            return Err(refuse("is the home directory".to_string()));
        }
        if cwd.starts_with(&resolved) {
            return Err(refuse(
                "is the working directory or one of its parents; muplc replaces output \
                 directories whole"
                    .to_string(),
            ));
        }
        if let Some(input) = inputs.iter().find(|i| i.starts_with(&resolved)) {
            return Err(refuse(format!(
                "contains {}, which this run reads; muplc replaces output directories whole",
                input.display()
            )));
        }
        if name.len() > MAX_NAME_BYTES || name.contains(".muplc-") {
            return Err(refuse(format!(
                "has a name muplc cannot use (longer than {MAX_NAME_BYTES} bytes, or holding `.muplc-`)"
            )));
        }
        if let Some((other, _)) = out
            .iter()
            .find(|(_, r)| r.starts_with(&resolved) || resolved.starts_with(r))
        {
            return Err(refuse(format!(
                "overlaps the output directory {}; each output needs a directory of its own",
                other.display()
            )));
        }
        match std::fs::symlink_metadata(&resolved) {
            Ok(meta) if meta.file_type().is_symlink() => {
                return Err(refuse(
                    "is a symbolic link; muplc replaces output directories whole and does \
                     not follow links"
                        .to_string(),
                ));
            }
            Ok(meta) if !meta.is_dir() => {
                return Err(refuse(
                    "exists and is not a directory; muplc never replaces a file by a directory"
                        .to_string(),
                ));
            }
            _ => {}
        }
        out.push((dir.to_path_buf(), resolved));
    }
    Ok(out)
}

/// Writes one file as a whole: into a hidden temporary beside it, fsynced,
/// renamed over `path`, the directory fsynced; on failure the temporary is
/// removed and `path` is as before. For the single-file outputs of the
/// stage subcommands (model, controller, CSV files).
///
/// The write holds the lock of `path` (as a run holds its directories'),
/// so two runs writing one file serialize (the second exits with "in
/// use"), and under it removes the temporaries a killed earlier write of
/// the same file left: only regular files named as muplc names them
/// (`.NAME.muplc-` and a transaction id), which no live muplc writer can
/// own while the lock is held. A kill is thus visible only until the next
/// write of that file, as for the directories.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_file_with(&Disk, path, bytes)
}

pub(crate) fn write_file_with(ops: &dyn Ops, path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    if path.is_dir() {
        return Err(OutputError::Refused {
            path: path.to_path_buf(),
            reason: "is a directory; name a file".to_string(),
        });
    }
    if path.file_name().is_none() {
        return Err(OutputError::Refused {
            path: path.to_path_buf(),
            reason: "names no file".to_string(),
        });
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, "creating", e))?;
    // The lock file goes beside the file; its path is made absolute
    // because the lock walks the parents (a bare name's parent is "").
    let absolute = std::path::absolute(path).map_err(|e| OutputError::io(path, "resolving", e))?;
    let _lock = Lock::acquire(&absolute)?;
    for stale in transaction::stale_file_temporaries(&absolute) {
        // A temporary that cannot be removed is left; the write goes on.
        let _ = ops.remove_file(&stale);
    }
    let temporary = sibling(path, &transaction::new_id());
    if let Err(e) = ops.write_new(&temporary, bytes) {
        let _ = ops.remove_file(&temporary);
        return Err(OutputError::io(path, "writing", e));
    }
    if let Err(e) = ops.replace(&temporary, path) {
        let _ = ops.remove_file(&temporary);
        return Err(OutputError::io(path, "renaming into place", e));
    }
    ops.sync_dir(dir)
        .map_err(|e| OutputError::io(dir, "syncing", e))
}
