//! The output transaction on real temporary directories: ownership and
//! path rules, the lock, a report-only commit, and fault injection — a
//! failure (an error, or the process "killed": no further operation) at
//! every single file operation of a commit, after which the outputs are
//! the old set or the new set, never a mix, and no temporary entry is
//! left once the next claim has run.

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::io;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use super::disk::{Disk, Ops};
use super::*;

/// Every file under `dir` (relative path → bytes); `None` if `dir` does not
/// exist.
fn snapshot(dir: &Path) -> Option<BTreeMap<PathBuf, Vec<u8>>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).expect("read_dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path.strip_prefix(root).expect("prefix").to_path_buf();
                out.insert(rel, std::fs::read(&path).expect("read"));
            }
        }
    }
    if !dir.exists() {
        return None;
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    Some(out)
}

/// Hidden entries a transaction leaves beside `dirs`.
fn leftovers(dirs: &[&Path]) -> Vec<String> {
    let mut found = Vec::new();
    for dir in dirs {
        let Some(parent) = dir.parent() else { continue };
        let Ok(entries) = std::fs::read_dir(parent) else {
            continue;
        };
        for entry in entries.filter_map(Result::ok) {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.contains(".muplc-") {
                found.push(name);
            }
        }
    }
    found.sort();
    found.dedup();
    found
}

fn set(dir: &Path, run: &str, files: &[(&str, &str)]) -> FileSet {
    FileSet::new(
        dir,
        run,
        files
            .iter()
            .map(|(p, c)| (PathBuf::from(p), c.as_bytes().to_vec()))
            .collect(),
    )
}

fn claim(dirs: &[&Path]) -> Result<Claim, OutputError> {
    Claim::new(dirs, &Protected::default())
}

/// Two directories in a fresh temporary root, like plc-out/x and
/// muplc-out/x.
struct Scene {
    root: tempfile::TempDir,
}

impl Scene {
    /// In memory (tmpfs) where there is one: the hundreds of injected runs
    /// are metadata operations, slow on a busy disk and not what is tested.
    fn new() -> Self {
        let shm = Path::new("/dev/shm");
        let root = if shm.is_dir() {
            tempfile::tempdir_in(shm)
        } else {
            tempfile::tempdir()
        };
        Scene {
            root: root.expect("temporary directory"),
        }
    }
    fn plc(&self) -> PathBuf {
        self.root.path().join("plc-out/x")
    }
    fn report(&self) -> PathBuf {
        self.root.path().join("muplc-out/x")
    }
    fn old_sets(&self) -> Vec<FileSet> {
        vec![
            set(
                &self.plc(),
                "old",
                &[("c.st", "old st"), ("c.xml", "old xml")],
            ),
            set(
                &self.report(),
                "old",
                &[("report.json", "{old}"), ("figures/a.svg", "<old/>")],
            ),
        ]
    }
    fn new_sets(&self) -> Vec<FileSet> {
        vec![
            set(
                &self.plc(),
                "new",
                &[("c.st", "new st"), ("c.xml", "new xml"), ("c.json", "{}")],
            ),
            set(
                &self.report(),
                "new",
                &[
                    ("report.json", "{new}"),
                    ("figures/b.svg", "<new/>"),
                    ("traces/t.csv", "t,u\n"),
                ],
            ),
        ]
    }
    fn dirs(&self) -> [PathBuf; 2] {
        [self.plc(), self.report()]
    }
}

#[test]
fn a_commit_writes_every_set_with_its_manifest_and_replaces_the_old_one() {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    claim(&[&plc, &report])
        .unwrap()
        .commit(&scene.old_sets())
        .unwrap();
    claim(&[&plc, &report])
        .unwrap()
        .commit(&scene.new_sets())
        .unwrap();
    let files = snapshot(&plc).unwrap();
    assert_eq!(files[Path::new("c.st")], b"new st");
    assert!(files.contains_key(Path::new(MANIFEST)));
    let (manifest, _) = Manifest::read(&plc).unwrap().unwrap();
    assert_eq!(manifest.run, "new");
    let listed: Vec<&str> = manifest.files.iter().map(|f| f.path.as_str()).collect();
    assert_eq!(listed, ["c.json", "c.st", "c.xml"]);
    assert_eq!(manifest.files[1].sha256, manifest::sha256_hex(b"new st"));
    // The old report's figure is gone: the directory was replaced whole.
    let report_files = snapshot(&report).unwrap();
    assert!(!report_files.contains_key(Path::new("figures/a.svg")));
    assert_eq!(report_files[Path::new("traces/t.csv")], b"t,u\n");
    assert!(leftovers(&[&plc, &report]).is_empty());
}

#[test]
fn the_manifest_is_the_same_for_the_same_files() {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    claim(&[&plc])
        .unwrap()
        .commit(&scene.new_sets()[..1])
        .unwrap();
    let first = std::fs::read(plc.join(MANIFEST)).unwrap();
    claim(&[&plc])
        .unwrap()
        .commit(&scene.new_sets()[..1])
        .unwrap();
    assert_eq!(std::fs::read(plc.join(MANIFEST)).unwrap(), first);
    assert!(!report.exists());
}

#[test]
fn a_directory_muplc_did_not_write_is_refused_and_kept() {
    let scene = Scene::new();
    let [plc, _] = scene.dirs();
    std::fs::create_dir_all(&plc).unwrap();
    std::fs::write(plc.join("important.txt"), "keep").unwrap();
    let e = claim(&[&plc]).unwrap_err();
    assert!(e.is_input_error(), "{e}");
    assert!(e.to_string().contains(MANIFEST), "{e}");
    assert_eq!(std::fs::read(plc.join("important.txt")).unwrap(), b"keep");
    // An empty directory is fine.
    std::fs::remove_file(plc.join("important.txt")).unwrap();
    claim(&[&plc])
        .unwrap()
        .commit(&scene.new_sets()[..1])
        .unwrap();
}

#[test]
fn a_file_added_or_edited_in_an_owned_directory_is_refused() {
    let scene = Scene::new();
    let [plc, _] = scene.dirs();
    claim(&[&plc])
        .unwrap()
        .commit(&scene.new_sets()[..1])
        .unwrap();
    std::fs::write(plc.join("notes.txt"), "mine").unwrap();
    let e = claim(&[&plc]).unwrap_err();
    assert!(e.to_string().contains("notes.txt"), "{e}");
    std::fs::remove_file(plc.join("notes.txt")).unwrap();
    std::fs::write(plc.join("c.st"), "hand edited").unwrap();
    let e = claim(&[&plc]).unwrap_err();
    assert!(
        e.to_string().contains("c.st") && e.to_string().contains("changed"),
        "{e}"
    );
    assert_eq!(std::fs::read(plc.join("c.st")).unwrap(), b"hand edited");
    // A file dropped in between the claim and the commit is found too.
    std::fs::write(plc.join("c.st"), "new st").unwrap();
    let c = claim(&[&plc]).unwrap();
    std::fs::write(plc.join("late.txt"), "mine").unwrap();
    let e = c.commit(&scene.new_sets()[..1]).unwrap_err();
    assert!(e.to_string().contains("late.txt"), "{e}");
    assert_eq!(std::fs::read(plc.join("late.txt")).unwrap(), b"mine");
}

#[test]
fn overlapping_files_links_and_protected_paths_are_refused() {
    let scene = Scene::new();
    let root = scene.root.path();
    let a = root.join("out");
    let inner = root.join("out/report");
    let e = claim(&[&a, &a]).unwrap_err();
    assert!(e.to_string().contains("overlaps"), "{e}");
    let e = claim(&[&a, &inner]).unwrap_err();
    assert!(e.to_string().contains("overlaps"), "{e}");
    let file = root.join("file");
    std::fs::write(&file, "x").unwrap();
    let e = claim(&[&file]).unwrap_err();
    assert!(e.to_string().contains("not a directory"), "{e}");
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
    let link = root.join("link");
    std::os::unix::fs::symlink(root.join("elsewhere"), &link).unwrap();
    let e = claim(&[&link]).unwrap_err();
    assert!(e.to_string().contains("symbolic link"), "{e}");
    for system in [
        "/",
        "/tmp",
        "/dev/shm",
        "/dev/null/x",
        "/usr/share/muplc",
        "/etc/muplc",
        "/proc/self",
    ] {
        let e = claim(&[Path::new(system)]).unwrap_err();
        assert!(e.is_input_error(), "{system}: {e}");
    }
    let config = root.join("cfg/c.toml");
    std::fs::create_dir_all(config.parent().unwrap()).unwrap();
    std::fs::write(&config, "").unwrap();
    let protected = Protected {
        inputs: vec![config.clone()],
    };
    let e = Claim::new(&[&root.join("cfg")], &protected).unwrap_err();
    assert!(e.to_string().contains("c.toml"), "{e}");
    // A parent of the config is refused, a sibling is fine.
    assert!(Claim::new(&[root], &protected).is_err());
    assert!(Claim::new(&[&root.join("cfg2")], &protected).is_ok());
    // The working directory and its parents (checked with absolute paths:
    // the test must not change the process's working directory).
    let cwd = std::env::current_dir().unwrap();
    for dir in [cwd.clone(), cwd.parent().unwrap().to_path_buf()] {
        let e = claim(&[&dir]).unwrap_err();
        assert!(e.is_input_error(), "{}: {e}", dir.display());
    }
    let e = claim(&[Path::new(".")]).unwrap_err();
    assert!(e.to_string().contains("working directory"), "{e}");
    // Nothing was created by the refusals.
    assert!(!root.join("out").exists());
}

#[test]
fn a_second_claim_of_the_same_output_is_in_use_until_the_first_ends() {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    let first = claim(&[&plc, &report]).unwrap();
    let e = claim(&[&report]).unwrap_err();
    assert!(matches!(e, OutputError::InUse { .. }), "{e}");
    assert!(e.to_string().contains("in use"), "{e}");
    assert!(
        e.to_string().contains(&std::process::id().to_string()),
        "{e}"
    );
    first.commit(&scene.new_sets()).unwrap();
    claim(&[&report]).unwrap();
    // The lock files and the parents created for them are gone.
    assert!(leftovers(&[&plc, &report]).is_empty());
}

#[test]
fn a_claim_dropped_without_commit_leaves_nothing_behind() {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    drop(claim(&[&plc, &report]).unwrap());
    assert!(!scene.root.path().join("plc-out").exists());
    assert!(!scene.root.path().join("muplc-out").exists());
}

/// The caller's decision of the module documentation: a run that fails a
/// check (here a stand-in flag) commits its report and not its PLC set.
#[test]
fn a_report_only_commit_leaves_the_plc_directory_as_it_was() {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    claim(&[&plc, &report])
        .unwrap()
        .commit(&scene.old_sets())
        .unwrap();
    let plc_before = snapshot(&plc);
    let controller_passes_the_check = false;
    let [plc_set, report_set] = <[FileSet; 2]>::try_from(scene.new_sets()).unwrap();
    let mut sets = vec![report_set];
    if controller_passes_the_check {
        sets.push(plc_set);
    }
    let written = claim(&[&plc, &report]).unwrap().commit(&sets).unwrap();
    assert_eq!(written.len(), 1);
    assert_eq!(snapshot(&plc), plc_before);
    assert_eq!(
        snapshot(&report).unwrap()[Path::new("report.json")],
        b"{new}"
    );
}

#[test]
fn bad_sets_are_refused_before_anything_is_written() {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    for files in [
        vec![("../escape", "x")],
        vec![("/abs", "x")],
        vec![(MANIFEST, "x")],
        vec![("a", "x"), ("a/b", "y")],
        vec![("a", "x"), ("./a", "y")],
    ] {
        let e = claim(&[&plc])
            .unwrap()
            .commit(&[set(&plc, "r", &files)])
            .unwrap_err();
        assert!(matches!(e, OutputError::BadSet { .. }), "{files:?}: {e}");
    }
    let e = claim(&[&plc])
        .unwrap()
        .commit(&[set(&report, "r", &[("a", "x")])])
        .unwrap_err();
    assert!(
        e.to_string().contains("did not claim") || e.to_string().contains("claimed"),
        "{e}"
    );
    assert!(!plc.exists() && !report.exists());
}

#[test]
fn write_file_replaces_a_file_whole_and_leaves_no_temporary() {
    let root = tempfile::tempdir().unwrap();
    let path = root.path().join("sub/model.json");
    write_file(&path, b"one").unwrap();
    write_file(&path, b"two").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"two");
    let entries: Vec<_> = std::fs::read_dir(root.path().join("sub"))
        .unwrap()
        .collect();
    assert_eq!(entries.len(), 1);
    assert!(
        write_file(root.path(), b"x").is_err(),
        "a directory is refused"
    );
    // A failure at either step leaves the old file and no temporary.
    for fail_at in 0..2 {
        let ops = Faulty::new(fail_at, Mode::Error, true);
        assert!(write_file_with(&ops, &path, b"three").is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        let entries: Vec<_> = std::fs::read_dir(root.path().join("sub"))
            .unwrap()
            .collect();
        assert_eq!(entries.len(), 1, "fail_at {fail_at}");
    }
}

#[test]
fn a_file_write_removes_what_a_killed_write_of_it_left_and_nothing_else() {
    let root = tempfile::tempdir().unwrap();
    let path = root.path().join("model.json");
    write_file(&path, b"one").unwrap();
    // What a write killed between its temporary and the rename leaves, and
    // files that only look alike.
    let killed = sibling(&path, &transaction::new_id());
    std::fs::write(&killed, b"half").unwrap();
    let kept = [
        root.path().join(".model.json.muplc-notes"),
        root.path().join(".other.json.muplc-1-2-3"),
        root.path().join(".model.json.muplc-1-2-3-4"),
        root.path().join(".model.json.muplc-1-X-3"),
    ];
    for k in &kept {
        std::fs::write(k, b"user").unwrap();
    }
    let staging_dir = root.path().join(".model.json.muplc-a-b-c");
    std::fs::create_dir(&staging_dir).unwrap();
    write_file(&path, b"two").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"two");
    assert!(!killed.exists(), "the killed write's temporary is removed");
    for k in &kept {
        assert_eq!(std::fs::read(k).unwrap(), b"user", "{}", k.display());
    }
    assert!(staging_dir.is_dir(), "a directory is never removed here");
    assert!(
        !sibling(&path, "lock").exists(),
        "the lock is gone after the write"
    );
}

#[test]
fn a_file_being_written_by_another_run_is_in_use() {
    let root = tempfile::tempdir().unwrap();
    let path = root.path().join("controller.json");
    let held = Lock::acquire(&path).unwrap();
    let e = write_file(&path, b"x").unwrap_err();
    assert!(matches!(e, OutputError::InUse { .. }), "{e}");
    assert!(e.is_input_error());
    assert!(!path.exists());
    drop(held);
    write_file(&path, b"x").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"x");
}

#[test]
fn a_bare_file_name_is_written_in_the_working_directory() {
    // The lock of a bare name goes beside it; other tests do not change
    // the working directory, so a unique name is enough.
    let name = format!("muplc-bare-{}.json", transaction::new_id());
    write_file(Path::new(&name), b"ok").unwrap();
    assert_eq!(std::fs::read(&name).unwrap(), b"ok");
    std::fs::remove_file(&name).unwrap();
}

#[test]
fn transaction_ids_parse_back() {
    assert!(transaction::is_id(&transaction::new_id()));
    for bad in ["", "1-2", "1-2-3-4", "1--3", "1-G-3", "lock", "1-2-3 "] {
        assert!(!transaction::is_id(bad), "{bad:?}");
    }
}

// ----- fault injection ---------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// The one operation fails; the transaction goes on (to clean up).
    Error,
    /// The process dies there: that and every later operation fail.
    Crash,
}

/// [`Disk`] with operation number `fail_at` (0-based) made to fail. Its
/// fsyncs only count (durability cannot be observed in-process, and real
/// fsyncs would make the hundreds of runs slow); `exchange = false` plays a
/// file system without RENAME_EXCHANGE.
#[derive(Clone)]
struct Faulty {
    fail_at: usize,
    mode: Mode,
    exchange: bool,
    count: Rc<Cell<usize>>,
    log: Rc<RefCell<Vec<String>>>,
}

impl Faulty {
    fn new(fail_at: usize, mode: Mode, exchange: bool) -> Self {
        Faulty {
            fail_at,
            mode,
            exchange,
            count: Rc::new(Cell::new(0)),
            log: Rc::new(RefCell::new(Vec::new())),
        }
    }

    fn tick(&self, what: &str, path: &Path) -> io::Result<()> {
        let k = self.count.get();
        self.count.set(k + 1);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        self.log.borrow_mut().push(format!("{what} {name}"));
        let fails = match self.mode {
            Mode::Error => k == self.fail_at,
            Mode::Crash => k >= self.fail_at,
        };
        if fails {
            Err(io::Error::other(format!(
                "injected failure at operation {k}"
            )))
        } else {
            Ok(())
        }
    }
}

impl Ops for Faulty {
    fn create_dir(&self, path: &Path) -> io::Result<()> {
        self.tick("create_dir", path)?;
        Disk.create_dir(path)
    }
    fn write_new(&self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        self.tick("write", path)?;
        use std::io::Write;
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)?
            .write_all(bytes)
    }
    fn sync_dir(&self, path: &Path) -> io::Result<()> {
        self.tick("sync", path)
    }
    fn exchange(&self, a: &Path, b: &Path) -> io::Result<bool> {
        self.tick("exchange", b)?;
        if self.exchange {
            Disk.exchange(a, b)
        } else {
            Ok(false)
        }
    }
    fn rename(&self, from: &Path, to: &Path) -> io::Result<()> {
        self.tick("rename", to)?;
        Disk.rename(from, to)
    }
    fn replace(&self, from: &Path, to: &Path) -> io::Result<()> {
        self.tick("replace", to)?;
        Disk.replace(from, to)
    }
    fn remove_dir_all(&self, path: &Path) -> io::Result<()> {
        self.tick("remove_dir_all", path)?;
        Disk.remove_dir_all(path)
    }
    fn remove_file(&self, path: &Path) -> io::Result<()> {
        self.tick("remove_file", path)?;
        Disk.remove_file(path)
    }
}

type State = Vec<Option<BTreeMap<PathBuf, Vec<u8>>>>;

fn state(scene: &Scene) -> State {
    scene.dirs().iter().map(|d| snapshot(d)).collect()
}

/// A claim whose operations do not fsync (see [`Faulty`]): for the set-up
/// and recovery around the hundreds of injected failures.
fn quick_claim(dirs: &[&Path]) -> Result<Claim, OutputError> {
    Claim::with_ops(
        Box::new(Faulty::new(usize::MAX, Mode::Error, true)),
        dirs,
        &Protected::default(),
    )
}

/// The two directories' contents after a clean commit of the new sets.
fn new_state() -> State {
    let twin = Scene::new();
    let [plc, report] = twin.dirs();
    quick_claim(&[&plc, &report])
        .unwrap()
        .commit(&twin.new_sets())
        .unwrap();
    state(&twin)
}

/// Runs one faulty commit of the new sets over the old ones (or over
/// nothing) and checks what is left, before and after the next claim's
/// recovery. Returns the number of operations the commit attempted.
fn inject(fail_at: usize, mode: Mode, exchange: bool, with_old: bool, new: &State) -> usize {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    if with_old {
        quick_claim(&[&plc, &report])
            .unwrap()
            .commit(&scene.old_sets())
            .unwrap();
    }
    let old = state(&scene);
    let ops = Faulty::new(fail_at, mode, exchange);
    let count = ops.count.clone();
    let what = format!("fail at {fail_at}, {mode:?}, exchange {exchange}, old set {with_old}");
    let result = Claim::with_ops(
        Box::new(ops.clone()),
        &[&plc, &report],
        &Protected::default(),
    )
    .and_then(|c| c.commit(&scene.new_sets()));
    let after = state(&scene);
    // Each directory is its old or its new set, whole. Only a process
    // killed between the two renames that replace a swap where the file
    // system has none leaves a directory missing (its old set waits
    // beside it, and the next claim puts one or the other in place).
    for k in 0..2 {
        let missing = mode == Mode::Crash && !exchange && after[k].is_none();
        assert!(
            after[k] == old[k] || after[k] == new[k] || missing,
            "{what}: {} is neither the old nor the new set: {:?}\nlog: {:?}",
            scene.dirs()[k].display(),
            after[k].as_ref().map(|m| m.keys().collect::<Vec<_>>()),
            ops.log.borrow()
        );
    }
    if mode == Mode::Error {
        // Nothing is half done after an error: all old, or (a failure while
        // tidying up after the swaps) all new.
        match &result {
            Err(e) => assert_eq!(&after, &old, "{what}: {e}"),
            Ok(_) => assert_eq!(&after, new, "{what}"),
        }
        let left = leftovers(&[&plc, &report]);
        let reported = match &result {
            Err(OutputError::Io { leftovers, .. }) => leftovers.len(),
            _ => 0,
        };
        assert!(
            left.is_empty() || reported > 0 || result.is_ok(),
            "{what}: temporary entries left and not reported: {left:?}"
        );
    }
    // The next run's claim completes or rolls back, and tidies up.
    let recovered = quick_claim(&[&plc, &report]).unwrap_or_else(|e| panic!("{what}: {e}"));
    drop(recovered);
    let settled = state(&scene);
    assert!(
        settled == old || &settled == new,
        "{what}: after recovery the outputs mix two runs\nlog: {:?}",
        ops.log.borrow()
    );
    if mode == Mode::Error {
        assert_eq!(settled, after, "{what}: recovery changed a finished state");
    }
    assert!(
        leftovers(&[&plc, &report]).is_empty(),
        "{what}: left {:?}",
        leftovers(&[&plc, &report])
    );
    count.get()
}

#[test]
fn a_failure_at_any_file_operation_leaves_the_old_set_or_the_new_set() {
    let new = new_state();
    for exchange in [true, false] {
        for with_old in [true, false] {
            // A run without failure tells how many operations there are.
            let total = inject(usize::MAX, Mode::Error, exchange, with_old, &new);
            assert!(total > 10, "{total} operations");
            for mode in [Mode::Error, Mode::Crash] {
                for fail_at in 0..=total {
                    inject(fail_at, mode, exchange, with_old, &new);
                }
            }
        }
    }
}

/// A crash between the two swaps leaves one directory new and one old;
/// the next claim of either completes the transaction.
#[test]
fn a_run_killed_between_the_swaps_is_completed_by_the_next_claim_of_either_directory() {
    for which in 0..2 {
        let scene = Scene::new();
        let [plc, report] = scene.dirs();
        claim(&[&plc, &report])
            .unwrap()
            .commit(&scene.old_sets())
            .unwrap();
        // Find the operation just after the first swap.
        let probe = Faulty::new(usize::MAX, Mode::Error, true);
        let twin = Scene::new();
        let tdirs = twin.dirs();
        quick_claim(&[&tdirs[0], &tdirs[1]])
            .unwrap()
            .commit(&twin.old_sets())
            .unwrap();
        Claim::with_ops(
            Box::new(probe.clone()),
            &[&tdirs[0], &tdirs[1]],
            &Protected::default(),
        )
        .unwrap()
        .commit(&twin.new_sets())
        .unwrap();
        let log = probe.log.borrow().clone();
        let first_swap = log
            .iter()
            .position(|l| l.starts_with("exchange"))
            .expect("an exchange");
        // The swap is made durable by the sync after it; die after that.
        let crash = Faulty::new(first_swap + 2, Mode::Crash, true);
        let _ = Claim::with_ops(Box::new(crash), &[&plc, &report], &Protected::default())
            .and_then(|c| c.commit(&scene.new_sets()));
        let mixed = state(&scene);
        let plc_new = mixed[0].as_ref().unwrap()[Path::new("c.st")] == b"new st";
        let report_new = mixed[1].as_ref().unwrap()[Path::new("report.json")] == b"{new}";
        assert!(
            plc_new && !report_new,
            "the crash falls between the two swaps"
        );
        let only = [&plc, &report][which];
        drop(claim(&[only]).unwrap());
        let settled = state(&scene);
        assert_eq!(
            settled[0].as_ref().unwrap()[Path::new("c.st")],
            b"new st",
            "claiming {} alone",
            only.display()
        );
        assert_eq!(
            settled[1].as_ref().unwrap()[Path::new("report.json")],
            b"{new}"
        );
        assert!(leftovers(&[&plc, &report]).is_empty());
    }
}

/// Every file is written (and fsynced) and every directory synced before
/// the first swap; the parent is synced after each swap.
#[test]
fn everything_is_durable_before_the_first_swap() {
    let scene = Scene::new();
    let [plc, report] = scene.dirs();
    claim(&[&plc, &report])
        .unwrap()
        .commit(&scene.old_sets())
        .unwrap();
    let ops = Faulty::new(usize::MAX, Mode::Error, true);
    Claim::with_ops(
        Box::new(ops.clone()),
        &[&plc, &report],
        &Protected::default(),
    )
    .unwrap()
    .commit(&scene.new_sets())
    .unwrap();
    let log = ops.log.borrow();
    let first_swap = log.iter().position(|l| l.starts_with("exchange")).unwrap();
    let before = &log[..first_swap];
    let writes = before.iter().filter(|l| l.starts_with("write")).count();
    // 3 + 3 files, 2 manifests, 2 commit records.
    assert_eq!(writes, 10, "{log:?}");
    for name in ["plc-out", "muplc-out"] {
        assert!(before.contains(&format!("sync {name}")), "{log:?}");
    }
    let last_write = before.iter().rposition(|l| l.starts_with("write")).unwrap();
    assert!(
        before[last_write..].iter().any(|l| l.starts_with("sync")),
        "{log:?}"
    );
    for (k, line) in log.iter().enumerate() {
        if line.starts_with("exchange") {
            assert!(log[k + 1].starts_with("sync"), "{log:?}");
        }
    }
}
