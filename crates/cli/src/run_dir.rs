//! The run directory: a run writes into a staging directory beside its target and renames it
//! into place when every file is written, so the target holds one whole run's files or none.
//!
//! Layout for a target `out/NAME`: the staging directory `out/.NAME.partial` holds `run.lock`
//! (the writer's process id), the marker `.ecm-remodel-run`, `scenario.toml` and
//! `checkpoint.json` while the run works, then the outputs. A run that dies leaves the staging
//! directory with its last checkpoint, which `run --resume out/NAME` continues; a fresh run into
//! the same target removes it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use scenarios::Checkpoint;

use crate::files;
use crate::input::input_error;

/// A staging directory this process owns.
pub struct RunDir {
    pub target: PathBuf,
    pub staging: PathBuf,
    /// Ancestors of the target this run created (removed again if the run leaves nothing).
    created: Vec<PathBuf>,
    /// Committed or abandoned; otherwise dropping it (a panic) abandons it.
    finished: bool,
}

/// What a run leaves when it stops: its staging directory and the ancestors of the target it
/// created. A copy can be handed to another thread (the interrupt watcher).
#[derive(Debug, Clone)]
pub struct Unfinished {
    staging: PathBuf,
    created: Vec<PathBuf>,
}

impl Unfinished {
    pub fn has_checkpoint(&self) -> bool {
        self.staging.join(CHECKPOINT).exists()
    }

    /// Leaves nothing of the run: the staging directory, then the ancestors it created.
    pub fn remove(&self) {
        let _ = std::fs::remove_dir_all(&self.staging);
        for p in self.created.iter().rev() {
            let _ = std::fs::remove_dir(p);
        }
    }
}

/// `.NAME.suffix` beside `target` (whose last component is NAME).
fn sibling(target: &Path, suffix: &str) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    target.with_file_name(format!(".{name}.{suffix}"))
}

/// The staging directory of `target`.
pub fn staging_path(target: &Path) -> PathBuf {
    sibling(target, "partial")
}

/// The directory `path` lies in (`.` for a bare name).
fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Why a directory that is not a run's is refused as `--out`.
const NOT_A_RUN: &str = "a run replaces its directory as a whole, so give an empty or new directory, or an earlier run's";

const LOCK: &str = files::RUN_LOCK;
pub const CHECKPOINT: &str = files::CHECKPOINT_JSON;

/// When process `pid` started (`/proc/PID/stat`'s field 22, in clock ticks since boot):
/// with the pid, it names one process, whatever program it runs (the command line, or Python
/// with the package), and a reused pid has another start.
fn start_time(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name, in parentheses, may hold spaces: count fields after its last ')'.
    let after = &stat[stat.rfind(')')? + 1..];
    after.split_whitespace().nth(19)?.parse().ok()
}

/// The process id in `staging/run.lock` if that process is alive: the same pid and start
/// time as the lock records. This process's own lock counts: it is held by a run of its own
/// (the Python package can run two into one target), since a finished or abandoned run
/// removes it.
fn live_writer(staging: &Path) -> Option<u32> {
    let lock = std::fs::read_to_string(staging.join(LOCK)).ok()?;
    let mut fields = lock.split_whitespace();
    let pid: u32 = fields.next()?.parse().ok()?;
    match fields.next().and_then(|s| s.parse::<u64>().ok()) {
        Some(started) => (start_time(pid) == Some(started)).then_some(pid),
        // A lock of an older build, the pid alone: only a live process of this binary counts.
        None => {
            let ours = std::env::current_exe().ok()?;
            let theirs = std::fs::read_link(format!("/proc/{pid}/exe")).ok()?;
            (pid != std::process::id() && theirs == ours).then_some(pid)
        }
    }
}

fn refuse_if_busy(staging: &Path, target: &Path) -> anyhow::Result<()> {
    if let Some(pid) = live_writer(staging) {
        return Err(input_error(format!(
            "--out {}: another run (process {pid}) is writing there",
            target.display()
        )));
    }
    Ok(())
}

/// Where `target` must go: a path that names a directory to create, not `/` or `..`.
fn check_target(target: &Path) -> anyhow::Result<()> {
    if target
        .symlink_metadata()
        .is_ok_and(|m| m.file_type().is_symlink())
    {
        return Err(input_error(format!(
            "--out {}: is a symbolic link: give the directory it points to",
            target.display()
        )));
    }
    if target.file_name().is_none() {
        return Err(input_error(format!(
            "--out {}: give a directory name (not the root or ..)",
            target.display()
        )));
    }
    if target.exists() && !target.is_dir() {
        return Err(input_error(format!(
            "--out {}: exists and is not a directory",
            target.display()
        )));
    }
    if target.is_dir() {
        let empty = std::fs::read_dir(target).is_ok_and(|mut e| e.next().is_none());
        if !empty && !target.join(RUN_MARKER).is_file() {
            return Err(input_error(format!(
                "--out {}: the directory holds files but no {RUN_MARKER}, so it is not a run's: {NOT_A_RUN}",
                target.display()
            )));
        }
        if let Some(other) = foreign_entry(target) {
            return Err(input_error(format!(
                "--out {}: the directory holds {other}, which no run writes: {NOT_A_RUN}",
                target.display()
            )));
        }
    }
    Ok(())
}

use crate::files::{RUN_CYCLES_DIR, RUN_FILES, RUN_MARKER, RUN_STEPS_DIR};

/// Whether `dir` holds only what a run writes under [`RUN_STEPS_DIR`] (or [`RUN_CYCLES_DIR`]).
fn is_run_steps_dir(dir: &Path) -> bool {
    let Ok(steps) = std::fs::read_dir(dir) else {
        return false;
    };
    steps.flatten().all(|step| {
        let name = step.file_name().to_string_lossy().into_owned();
        let numbered = name.len() >= 3 && name.chars().all(|c| c.is_ascii_digit());
        numbered
            && step.file_type().is_ok_and(|t| t.is_dir())
            && std::fs::read_dir(step.path()).is_ok_and(|files| {
                files.flatten().all(|f| {
                    let n = f.file_name().to_string_lossy().into_owned();
                    f.file_type().is_ok_and(|t| t.is_file())
                        && (n == files::FIELDS_H5
                            || n == files::FIELDS_XDMF
                            || n.starts_with(".tmp-"))
                })
            })
    })
}

/// The first entry of `dir` that is neither a run's file nor a run's temporary file.
fn foreign_entry(dir: &Path) -> Option<String> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => return Some(format!("entries that cannot be listed ({e})")),
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let is_file = e.file_type().is_ok_and(|t| t.is_file());
        let run_file = is_file
            && (RUN_FILES.contains(&name.as_str())
                || files::is_probe_file(&name)
                || name.starts_with(".tmp-"));
        let run_steps = (name == RUN_STEPS_DIR || name == RUN_CYCLES_DIR)
            && e.file_type().is_ok_and(|t| t.is_dir())
            && is_run_steps_dir(&e.path());
        if !(run_file || run_steps) {
            return Some(format!("`{name}`"));
        }
    }
    None
}

fn write_lock(staging: &Path) -> std::io::Result<()> {
    let pid = std::process::id();
    let started = start_time(pid).map_or(String::new(), |s| format!(" {s}"));
    std::fs::write(staging.join(LOCK), format!("{pid}{started}\n"))
}

impl RunDir {
    /// Creates a fresh staging directory for `target`, removing the unfinished run of a dead
    /// process there. Every failure is the user's `--out` (exit 2), found before any work.
    pub fn create(target: &Path) -> anyhow::Result<Self> {
        check_target(target)?;
        let staging = staging_path(target);
        refuse_if_busy(&staging, target)?;
        let mut created = Vec::new();
        let mut missing = Vec::new();
        let mut up = target.parent();
        while let Some(p) = up.filter(|p| !p.as_os_str().is_empty() && !p.exists()) {
            missing.push(p.to_path_buf());
            up = p.parent();
        }
        for p in missing.iter().rev() {
            if let Err(e) = std::fs::create_dir(p) {
                remove_created(&created);
                return Err(input_error(format!(
                    "--out {}: cannot create {}: {e}",
                    target.display(),
                    p.display()
                )));
            }
            created.push(p.clone());
        }
        remove_dead_leftovers(target);
        if staging.exists() {
            // Checked again just before: a run that started meanwhile holds its lock already.
            refuse_if_busy(&staging, target)?;
            eprintln!(
                "note: removing the unfinished run in {} (continue one with `run --resume {}` instead)",
                staging.display(),
                target.display()
            );
            match std::fs::remove_dir_all(&staging) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    refuse_if_busy(&staging, target)?;
                    return Err(input_error(format!(
                        "--out {}: cannot remove the unfinished run in {}: {e}",
                        target.display(),
                        staging.display()
                    )));
                }
                _ => {}
            }
        }
        // The staging directory appears with its lock in one rename, so another run never sees
        // it without one; a second run losing the race finds it taken.
        let prepared = sibling(target, &format!("partial-{}", std::process::id()));
        let made = std::fs::create_dir(&prepared)
            .and_then(|()| write_lock(&prepared))
            .and_then(|()| {
                std::fs::write(prepared.join(RUN_MARKER), "ecm-remodel run directory\n")
            });
        if let Err(e) = made {
            let _ = std::fs::remove_dir_all(&prepared);
            remove_created(&created);
            return Err(input_error(format!(
                "--out {}: cannot write there: {e}",
                target.display()
            )));
        }
        if let Err(e) = std::fs::rename(&prepared, &staging) {
            let _ = std::fs::remove_dir_all(&prepared);
            refuse_if_busy(&staging, target)?;
            return Err(input_error(format!(
                "--out {}: cannot create {}: {e}",
                target.display(),
                staging.display()
            )));
        }
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            created,
            finished: false,
        })
    }

    /// Takes over the staging directory of an unfinished run: `dir` is its target or the
    /// staging directory itself. Returns it with its checkpoint.
    pub fn resume(dir: &Path) -> anyhow::Result<(Self, Checkpoint)> {
        let (target, staging) = if dir
            .file_name()
            .is_some_and(|n| n.to_string_lossy().ends_with(".partial"))
        {
            let name = dir.file_name().unwrap().to_string_lossy();
            let bare = name.trim_start_matches('.').trim_end_matches(".partial");
            (dir.with_file_name(bare), dir.to_path_buf())
        } else {
            (dir.to_path_buf(), staging_path(dir))
        };
        let file = staging.join(CHECKPOINT);
        if !file.exists() {
            return Err(input_error(format!(
                "--resume {}: no unfinished run there (no {})",
                dir.display(),
                file.display()
            )));
        }
        refuse_if_busy(&staging, &target)?;
        check_target(&target)?;
        // The finished run is renamed beside the staging directory: that must be possible.
        let parent = parent_dir(&staging);
        crate::output::probe_writable(parent).map_err(|e| {
            input_error(format!(
                "--resume {}: cannot write in {}: {e}",
                dir.display(),
                parent.display()
            ))
        })?;
        remove_temporaries(&staging);
        let text = crate::input::read_limited(&file, crate::input::MAX_CHECKPOINT_BYTES)
            .map_err(|e| input_error(format!("--resume: cannot read {}: {e}", file.display())))?;
        let checkpoint: Checkpoint = serde_json::from_str(&text).map_err(|e| {
            input_error(format!(
                "--resume: {} is not a checkpoint: {e}",
                file.display()
            ))
        })?;
        write_lock(&staging).map_err(|e| {
            input_error(format!(
                "--resume {}: cannot write {}: {e}",
                dir.display(),
                staging.join(LOCK).display()
            ))
        })?;
        Ok((
            Self {
                target,
                staging,
                created: Vec::new(),
                finished: false,
            },
            checkpoint,
        ))
    }

    /// What the run leaves if it stops now.
    pub fn unfinished(&self) -> Unfinished {
        Unfinished {
            staging: self.staging.clone(),
            created: self.created.clone(),
        }
    }

    pub fn file(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    pub fn has_checkpoint(&self) -> bool {
        self.unfinished().has_checkpoint()
    }

    /// Writes the checkpoint atomically (a temporary file synced to disk, then renamed).
    pub fn save_checkpoint(&self, c: &Checkpoint) -> anyhow::Result<()> {
        use std::io::Write;
        let path = self.file(CHECKPOINT);
        crate::output::write_atomically(&path, |tmp| {
            let mut w = std::io::BufWriter::new(std::fs::File::create(tmp)?);
            serde_json::to_writer(&mut w, c)?;
            w.flush()?;
            w.into_inner()
                .map_err(|e| e.into_error())?
                .sync_all()
                .map_err(Into::into)
        })
    }

    /// Moves the finished run into place (an older run at the target is renamed aside, then
    /// removed), then drops its checkpoint and lock. If the rename fails the staging directory,
    /// checkpoint included, stays as it was.
    pub fn commit(mut self) -> anyhow::Result<PathBuf> {
        self.finished = true;
        let old = sibling(&self.target, &format!("old-{}", std::process::id()));
        let had_old = self.target.exists();
        if let Some(other) = had_old.then(|| foreign_entry(&self.target)).flatten() {
            // Something was put there during the run: never delete it; the run stays staged.
            return Err(anyhow::anyhow!(
                "{} now holds {other}, which no run writes: the finished run stays in {}",
                self.target.display(),
                self.staging.display()
            ));
        }
        if had_old {
            std::fs::rename(&self.target, &old).with_context(|| {
                format!(
                    "cannot move the older run {} aside; the finished run stays in {}",
                    self.target.display(),
                    self.staging.display()
                )
            })?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(anyhow::anyhow!(
                "cannot rename {} to {}: {e}; the finished run stays there",
                self.staging.display(),
                self.target.display()
            ));
        }
        let _ = std::fs::remove_file(self.target.join(CHECKPOINT));
        let _ = std::fs::remove_file(self.target.join(LOCK));
        if had_old && std::fs::remove_dir_all(&old).is_err() {
            eprintln!(
                "warning: could not remove the older run, moved to {}",
                old.display()
            );
        }
        Ok(self.target.clone())
    }

    /// Gives up the run: the staging directory goes unless it holds a checkpoint to resume
    /// (then only the lock goes). Returns whether a checkpoint was kept.
    pub fn abandon(mut self) -> bool {
        self.finished = true;
        self.clean_up()
    }

    fn clean_up(&self) -> bool {
        if self.has_checkpoint() {
            let _ = std::fs::remove_file(self.file(LOCK));
            true
        } else {
            self.unfinished().remove();
            false
        }
    }
}

impl Drop for RunDir {
    /// A run that unwinds (a bug) still leaves one run's files or none.
    fn drop(&mut self) {
        if !self.finished {
            self.clean_up();
        }
    }
}

/// Removes `.NAME.old-PID` and `.NAME.partial-PID` directories beside `target` left by runs
/// killed while replacing an older run or preparing their staging directory (their process is
/// gone).
fn remove_dead_leftovers(target: &Path) {
    let prefixes = ["old-", "partial-"].map(|p| {
        sibling(target, p)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let Ok(entries) = std::fs::read_dir(parent_dir(target)) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = prefixes.iter().find_map(|p| file.strip_prefix(p.as_str())) else {
            continue;
        };
        if !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Removes the `.tmp-*` files a killed process left in `dir` (a checkpoint half written).
fn remove_temporaries(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(".tmp-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

fn remove_created(created: &[PathBuf]) {
    for p in created.iter().rev() {
        let _ = std::fs::remove_dir(p);
    }
}
