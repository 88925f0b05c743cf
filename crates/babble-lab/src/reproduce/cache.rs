//! Shared artefacts (babbling datasets, pre-trained models, trained autoencoders) computed
//! once per resolved config and reused by every cell and every rerun.
//!
//! An artefact lives in `OUT/cache/<name>-<key>/`, `key` being a stable 64-bit FNV-1a hash of
//! the artefact's name and its config serialised as JSON. It is computed into a temporary
//! folder and renamed into place when complete, so a killed computation never leaves a folder
//! that looks finished. Cells needing the same artefact wait for the first one to compute it,
//! within one process (a mutex) and across processes (an exclusive lock on the file
//! `.locks/<name>-<key>.lock` of the cache): `run-cell` jobs of a plan, run side by side, never
//! compute one artefact twice nor write one checkpoint folder at once.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::Serialize;

use crate::error::{Error, Result};

/// FNV-1a 64-bit hash of `name` and `config` as JSON, as 16 hex digits.
pub fn cache_key<T: Serialize>(name: &str, config: &T) -> String {
    let json = serde_json::to_string(config).unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes().chain([0u8]).chain(json.bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The cache of one output folder.
#[derive(Debug)]
pub struct ArtefactCache {
    root: PathBuf,
    locks: Mutex<HashMap<String, Arc<Mutex<()>>>>,
    read_only: bool,
}

impl ArtefactCache {
    /// A cache under `root` (created on first use).
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into(), locks: Mutex::new(HashMap::new()), read_only: false }
    }

    /// A cache under `root` that computes nothing: an artefact that is not there is an error
    /// (reducing a run on record must never start a computation).
    pub fn read_only(root: impl Into<PathBuf>) -> Self {
        Self { read_only: true, ..Self::new(root) }
    }

    /// Whether this cache computes nothing ([`ArtefactCache::read_only`]).
    pub fn is_read_only(&self) -> bool {
        self.read_only
    }

    /// The folder of artefact `name` for `config`, computing it with `compute(dir)` unless it
    /// is already there. Returns the folder and whether it came from the cache.
    pub fn get_or_compute<T: Serialize>(
        &self,
        name: &str,
        config: &T,
        compute: impl FnOnce(&Path) -> Result<()>,
    ) -> Result<(PathBuf, bool)> {
        let dir = self.root.join(format!("{name}-{}", cache_key(name, config)));
        let lock = self.lock_for(&dir);
        let _guard = lock.lock().unwrap_or_else(|p| p.into_inner());
        if dir.is_dir() {
            return Ok((dir, true));
        }
        if self.read_only {
            return Err(Error::data(&dir, "artefact not in the cache (a read-only cache computes nothing)"));
        }
        let _file_lock = lock_across_processes(&dir)?;
        if dir.is_dir() {
            // Another process computed it while this one waited.
            return Ok((dir, true));
        }
        let tmp = temporary_folder(&dir);
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
        crate::output::write_json(&tmp.join("artefact-config.json"), config)?;
        compute(&tmp)?;
        match std::fs::rename(&tmp, &dir) {
            Ok(()) => Ok((dir, false)),
            // Another process finished the same artefact first: use theirs.
            Err(_) if dir.is_dir() => {
                let _ = std::fs::remove_dir_all(&tmp);
                Ok((dir, true))
            }
            Err(e) => Err(Error::io(&dir, e)),
        }
    }

    /// A stable folder where the computation of artefact `name` for `config` may keep
    /// checkpoints, so that a killed run resumes it (`babble reproduce --resume`) instead of
    /// starting over: `.<name>-<key>.work` beside the artefact, created on demand. Call
    /// [`ArtefactCache::finish_work`] once the artefact has landed.
    pub fn work_folder<T: Serialize>(&self, name: &str, config: &T) -> Result<PathBuf> {
        if self.read_only {
            return Err(Error::data(&self.root, format!("no work folder for `{name}` in a read-only cache")));
        }
        let work = self.root.join(format!(".{name}-{}.work", cache_key(name, config)));
        std::fs::create_dir_all(&work).map_err(|e| Error::io(&work, e))?;
        Ok(work)
    }

    /// Removes the checkpoints of [`ArtefactCache::work_folder`] (the artefact is complete).
    pub fn finish_work<T: Serialize>(&self, name: &str, config: &T) {
        let _ = std::fs::remove_dir_all(self.root.join(format!(".{name}-{}.work", cache_key(name, config))));
    }

    fn lock_for(&self, dir: &Path) -> Arc<Mutex<()>> {
        let mut locks = self.locks.lock().unwrap_or_else(|p| p.into_inner());
        locks.entry(dir.display().to_string()).or_default().clone()
    }
}

/// Waits for and takes the exclusive lock of artefact folder `dir` across processes: the lock
/// file `<folder name>.lock` in the cache's `.locks/` (apart from the artefacts, which a
/// listing of the cache shows alone; left in place: removing it could let a waiting process
/// and a new one lock different files). Released when the returned file is dropped.
fn lock_across_processes(dir: &Path) -> Result<std::fs::File> {
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let path = dir.with_file_name(".locks").join(format!("{name}.lock"));
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    file.lock().map_err(|e| Error::io(&path, e))?;
    Ok(file)
}

/// Where `dir` is computed before it is renamed into place: a hidden sibling named after the
/// whole folder name and this process. (Not `Path::with_extension`: artefact names contain
/// dots, `fig2.6-pretrain-…`, and every such name would share one temporary folder.)
fn temporary_folder(dir: &Path) -> PathBuf {
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    dir.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn a_read_only_cache_computes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let ro = ArtefactCache::read_only(dir.path());
        let err = ro.get_or_compute("model", &3, |_| panic!("computed")).unwrap_err().to_string();
        assert!(err.contains("read-only"), "{err}");
        ArtefactCache::new(dir.path()).get_or_compute("model", &3, |_| Ok(())).unwrap();
        assert!(ro.get_or_compute("model", &3, |_| panic!("computed")).unwrap().1, "found, not computed");
    }

    #[test]
    fn a_computation_waits_for_another_process_holding_the_artefacts_lock() {
        // A second open file description of the lock file stands for another process (locks
        // of `File::lock` belong to the open file, not the process): while it holds the lock,
        // the computation does not start; once it is released, it runs.
        let dir = tempfile::tempdir().unwrap();
        let cache = ArtefactCache::new(dir.path());
        let folder = dir.path().join(format!("model-{}", cache_key("model", &3)));
        let other = lock_across_processes(&folder).unwrap();
        let started = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            let job = s.spawn(|| {
                cache.get_or_compute("model", &3, |_| {
                    started.store(true, Ordering::SeqCst);
                    Ok(())
                })
            });
            std::thread::sleep(std::time::Duration::from_millis(200));
            assert!(!started.load(Ordering::SeqCst), "computed while another process held the lock");
            drop(other);
            let (_, cached) = job.join().unwrap().unwrap();
            assert!(!cached && started.load(Ordering::SeqCst));
        });
    }

    #[test]
    fn key_depends_on_name_and_config_only() {
        assert_eq!(cache_key("a", &(1, 2)), cache_key("a", &(1, 2)));
        assert_ne!(cache_key("a", &(1, 2)), cache_key("a", &(1, 3)));
        assert_ne!(cache_key("a", &(1, 2)), cache_key("b", &(1, 2)));
    }

    #[test]
    fn a_killed_computation_finds_its_checkpoints_in_the_same_work_folder() {
        let dir = tempfile::tempdir().unwrap();
        let cache = ArtefactCache::new(dir.path());
        // First process: fails (is killed) after writing a checkpoint.
        let failed = cache.get_or_compute("model", &3, |_| {
            let work = cache.work_folder("model", &3)?;
            std::fs::write(work.join("ckpt"), "iteration 1000").map_err(|e| Error::io(&work, e))?;
            Err(Error::data("test", "killed"))
        });
        assert!(failed.is_err());
        // The rerun sees the checkpoint; a different config does not.
        let (_, cached) = cache
            .get_or_compute("model", &3, |out| {
                let work = cache.work_folder("model", &3)?;
                let seen = std::fs::read_to_string(work.join("ckpt")).map_err(|e| Error::io(&work, e))?;
                assert_eq!(seen, "iteration 1000");
                std::fs::write(out.join("m"), seen).map_err(|e| Error::io(out, e))
            })
            .unwrap();
        assert!(!cached);
        assert!(!cache.work_folder("model", &4).unwrap().join("ckpt").exists());
        cache.finish_work("model", &3);
        assert!(!cache.root.join(format!(".model-{}.work", cache_key("model", &3))).exists());
    }

    #[test]
    fn artefact_is_computed_once_then_reused() {
        let dir = tempfile::tempdir().unwrap();
        let cache = ArtefactCache::new(dir.path());
        let calls = AtomicUsize::new(0);
        let make = |d: &Path| {
            calls.fetch_add(1, Ordering::SeqCst);
            std::fs::write(d.join("x.txt"), "1").map_err(|e| Error::io(d, e))
        };
        let (a, cached_a) = cache.get_or_compute("data", &7, make).unwrap();
        let (b, cached_b) = cache.get_or_compute("data", &7, make).unwrap();
        assert_eq!(a, b);
        assert!(!cached_a && cached_b);
        assert_eq!(calls.load(Ordering::SeqCst), 1);
        assert!(a.join("x.txt").exists());
    }

    #[test]
    fn dotted_names_computed_at_once_do_not_share_a_temporary_folder() {
        let dir = tempfile::tempdir().unwrap();
        let cache = ArtefactCache::new(dir.path());
        let barrier = std::sync::Barrier::new(2);
        let make = |tag: &'static str| {
            let barrier = &barrier;
            move |d: &Path| {
                std::fs::write(d.join("tag.txt"), tag).map_err(|e| Error::io(d, e))?;
                // Both computations are in flight before either is renamed into place.
                barrier.wait();
                Ok(())
            }
        };
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(|| cache.get_or_compute("fig2.6-pretrain-ap1", &1, make("ap1")));
            let b = s.spawn(|| cache.get_or_compute("fig2.6-pretrain-ap2", &1, make("ap2")));
            (a.join().unwrap().unwrap().0, b.join().unwrap().unwrap().0)
        });
        assert_ne!(a, b);
        assert_eq!(std::fs::read_to_string(a.join("tag.txt")).unwrap(), "ap1");
        assert_eq!(std::fs::read_to_string(b.join("tag.txt")).unwrap(), "ap2");
    }

    #[test]
    fn failed_computation_leaves_no_finished_folder() {
        let dir = tempfile::tempdir().unwrap();
        let cache = ArtefactCache::new(dir.path());
        let r = cache.get_or_compute("data", &1, |d| Err(Error::data(d, "boom")));
        assert!(r.is_err());
        let (_, cached) = cache.get_or_compute("data", &1, |_| Ok(())).unwrap();
        assert!(!cached);
    }
}
