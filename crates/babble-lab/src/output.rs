//! Run folders and the file writers every experiment uses: atomic writes, the resolved
//! `config.toml`, `metrics.jsonl`, arrays as `.npz` (open with `numpy.load`), tables as CSV and
//! summaries as JSON.
//!
//! Every writer here writes to a temporary file in the target's folder and then renames it, so
//! a killed run never leaves a half-written file that a later `--resume` would trust.
//!
//! ```no_run
//! use babble_lab::output::{RunDir, NpzArray, write_npz};
//! let run = RunDir::create("results/demo").unwrap();
//! let angles = vec![0.0; 30 * 7];
//! write_npz(&run.path().join("episode.npz"), &[NpzArray::f64("q", &[30, 7], &angles)]).unwrap();
//! ```

use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use npyz::WriterBuilder;
use serde::Serialize;

use crate::error::{Error, Result};

/// A run's output folder.
#[derive(Debug, Clone)]
pub struct RunDir {
    path: PathBuf,
}

impl RunDir {
    /// Creates `path` (and parents) if needed and returns it as a run folder.
    pub fn create(path: impl Into<PathBuf>) -> Result<Self> {
        let path = path.into();
        fs::create_dir_all(&path).map_err(|e| Error::io(&path, e))?;
        Ok(Self { path })
    }

    /// The default folder of a command: `results/<command>-<UTC timestamp>`.
    pub fn default_path(command: &str) -> PathBuf {
        PathBuf::from("results").join(format!("{command}-{}", utc_timestamp(SystemTime::now())))
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `self.path().join(name)`.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }

    /// Claims the folder for this process until the returned lock is dropped ([`RunLock`]).
    pub fn lock(&self) -> Result<RunLock> {
        RunLock::acquire(&self.path)
    }

    /// Writes the resolved config as `config.toml`.
    pub fn write_config<T: Serialize>(&self, config: &T) -> Result<PathBuf> {
        let path = self.join("config.toml");
        write_atomic(&path, crate::config::to_toml(config).as_bytes())?;
        Ok(path)
    }

    /// Opens (appending) this run's `metrics.jsonl`.
    pub fn metrics(&self) -> Result<MetricsLog> {
        MetricsLog::open(&self.join("metrics.jsonl"))
    }
}

/// Name of the lock file in a run folder.
pub(crate) const LOCK_FILE: &str = ".lock";

/// An exclusive claim on a run folder, held while one process writes into it: the file
/// `OUT/.lock` holding the holder's process id, created atomically (written under a temporary
/// name, then hard-linked into place, which fails if the lock exists) and removed on drop.
///
/// A lock whose process is no longer alive (a killed run) is taken over. Liveness is read from
/// `/proc/<pid>`; where there is no `/proc`, every holder counts as alive and a stale lock must
/// be deleted by hand (the error names it). Two processes taking over the same stale lock at
/// the same instant can both succeed; a live lock is never taken.
#[derive(Debug)]
pub struct RunLock {
    path: PathBuf,
}

impl RunLock {
    /// Claims `dir` (which must exist) for this process, or refuses with a configuration
    /// error naming the process that holds it.
    pub fn acquire(dir: &Path) -> Result<Self> {
        let path = dir.join(LOCK_FILE);
        let me = std::process::id();
        let tmp = dir.join(format!(".lock.tmp{me}"));
        fs::write(&tmp, format!("{me}\n")).map_err(|e| Error::io(&tmp, e))?;
        let result = Self::link(&tmp, &path, me);
        let _ = fs::remove_file(&tmp);
        result
    }

    fn link(tmp: &Path, path: &Path, me: u32) -> Result<Self> {
        for _ in 0..3 {
            match fs::hard_link(tmp, path) {
                Ok(()) => return Ok(Self { path: path.to_path_buf() }),
                Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => return Err(Error::io(path, e)),
                Err(_) => {}
            }
            let holder = fs::read_to_string(path).ok().and_then(|t| t.trim().parse::<u32>().ok());
            match holder {
                Some(pid) if pid != me && process_alive(pid) => {
                    return Err(Error::Config(crate::config::ConfigError {
                        origin: path.parent().unwrap_or(path).display().to_string(),
                        line: None,
                        field: None,
                        message: format!(
                            "another babble run (pid {pid}) is writing into this folder; wait for it or \
                             choose another folder (lock file {})",
                            path.display()
                        ),
                    }));
                }
                // Ours, dead, or unreadable: stale. Take it over.
                _ => {
                    let _ = fs::remove_file(path);
                }
            }
        }
        Err(Error::data(path, "cannot take the run folder's lock (it keeps reappearing)"))
    }
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let mine = fs::read_to_string(&self.path)
            .ok()
            .and_then(|t| t.trim().parse::<u32>().ok())
            .is_some_and(|pid| pid == std::process::id());
        if mine {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Whether process `pid` exists on this machine (`/proc/<pid>`); true when `/proc` is missing.
pub(crate) fn process_alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes the temporary files and folders (`.NAME.tmpPID`) that killed processes left
/// directly inside `dir`; those of live processes are kept. Returns how many were removed.
pub(crate) fn remove_stale_temporaries(dir: &Path) -> usize {
    let Ok(entries) = fs::read_dir(dir) else { return 0 };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = temporary_owner(&name) else { continue };
        if pid == std::process::id() || process_alive(pid) {
            continue;
        }
        let path = entry.path();
        let gone = if path.is_dir() { fs::remove_dir_all(&path) } else { fs::remove_file(&path) };
        removed += usize::from(gone.is_ok());
    }
    removed
}

/// The process id of a temporary name `.NAME.tmpPID`, if `name` is one.
fn temporary_owner(name: &str) -> Option<u32> {
    let (head, pid) = name.strip_prefix('.')?.rsplit_once(".tmp")?;
    if head.is_empty() || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// `YYYYmmddTHHMMSSZ` for `time` in UTC (civil-from-days, proleptic Gregorian).
pub(crate) fn utc_timestamp(time: SystemTime) -> String {
    let secs = time.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    format!("{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

/// Howard Hinnant's `civil_from_days`: days since 1970-01-01 to (year, month, day).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// A temporary sibling of `path`, unique to this process.
fn temp_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temporary file, flush, rename).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |file| file.write_all(bytes))
}

/// Runs `write` on a temporary file, then renames it to `path`.
fn write_atomic_with(path: &Path, write: impl FnOnce(&mut File) -> std::io::Result<()>) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    let tmp = temp_sibling(path);
    let result = File::create(&tmp).and_then(|mut f| {
        write(&mut f)?;
        f.sync_all()
    });
    if let Err(e) = result.and_then(|()| fs::rename(&tmp, path)) {
        let _ = fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Writes `value` as pretty JSON.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::data(path, e.to_string()))?;
    write_atomic(path, format!("{text}\n").as_bytes())
}

/// Reads JSON from `path`.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::data(path, format!("invalid JSON: {e}")))
}

/// Writes a CSV table of numbers with a header row.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
    let rows: Vec<Vec<String>> = rows.iter().map(|r| r.iter().map(|v| format!("{v}")).collect()).collect();
    write_csv_text(path, header, &rows)
}

/// Writes a CSV table of already formatted cells (quoted when they contain a comma or quote).
pub(crate) fn write_csv_text(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<()> {
    let line = |cells: &mut dyn Iterator<Item = &str>| {
        let cells: Vec<String> = cells.map(csv_cell).collect();
        cells.join(",") + "\n"
    };
    let mut text = line(&mut header.iter().copied());
    for (i, row) in rows.iter().enumerate() {
        if row.len() != header.len() {
            return Err(Error::data(
                path,
                format!("CSV row {i} has {} cells, header has {}", row.len(), header.len()),
            ));
        }
        text.push_str(&line(&mut row.iter().map(String::as_str)));
    }
    write_atomic(path, text.as_bytes())
}

fn csv_cell(cell: &str) -> String {
    if cell.contains([',', '"', '\n']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell.to_string()
    }
}

/// An append-only JSON-lines log (`metrics.jsonl`): one object per line, flushed each time.
#[derive(Debug)]
pub struct MetricsLog {
    path: PathBuf,
    file: BufWriter<File>,
}

impl MetricsLog {
    /// Opens `path` for appending, creating it if needed.
    pub fn open(path: &Path) -> Result<Self> {
        let file = OpenOptions::new().create(true).append(true).open(path).map_err(|e| Error::io(path, e))?;
        Ok(Self { path: path.to_path_buf(), file: BufWriter::new(file) })
    }

    /// Appends `record` as one line.
    pub fn log<T: Serialize>(&mut self, record: &T) -> Result<()> {
        let line = serde_json::to_string(record).map_err(|e| Error::data(&self.path, e.to_string()))?;
        writeln!(self.file, "{line}").and_then(|()| self.file.flush()).map_err(|e| Error::io(&self.path, e))
    }
}

/// The data of one array in an npz archive.
#[derive(Debug, Clone, Copy)]
pub enum ArrayData<'a> {
    /// 64-bit floats (`<f8`).
    F64(&'a [f64]),
    /// 32-bit floats (`<f4`), e.g. images.
    F32(&'a [f32]),
    /// 64-bit integers (`<i8`), e.g. labels and lengths.
    I64(&'a [i64]),
    /// Unicode strings (`<U{n}`), e.g. channel names.
    Str(&'a [String]),
}

impl ArrayData<'_> {
    fn len(&self) -> usize {
        match self {
            ArrayData::F64(d) => d.len(),
            ArrayData::F32(d) => d.len(),
            ArrayData::I64(d) => d.len(),
            ArrayData::Str(d) => d.len(),
        }
    }
}

/// A named, shaped array to write into an npz archive (C order).
#[derive(Debug, Clone)]
pub struct NpzArray<'a> {
    /// Name under which `numpy.load(...)[name]` finds it.
    pub name: &'a str,
    /// Shape; its product must equal the data length.
    pub shape: Vec<usize>,
    /// The values, row-major.
    pub data: ArrayData<'a>,
}

impl<'a> NpzArray<'a> {
    /// An `f64` array.
    pub fn f64(name: &'a str, shape: &[usize], data: &'a [f64]) -> Self {
        Self { name, shape: shape.to_vec(), data: ArrayData::F64(data) }
    }

    /// An `f32` array.
    pub fn f32(name: &'a str, shape: &[usize], data: &'a [f32]) -> Self {
        Self { name, shape: shape.to_vec(), data: ArrayData::F32(data) }
    }

    /// A string array (numpy `<U{n}`, `n` the longest string in characters).
    pub fn strings(name: &'a str, data: &'a [String]) -> Self {
        Self { name, shape: vec![data.len()], data: ArrayData::Str(data) }
    }

    /// An `i64` array.
    pub fn i64(name: &'a str, shape: &[usize], data: &'a [i64]) -> Self {
        Self { name, shape: shape.to_vec(), data: ArrayData::I64(data) }
    }
}

/// Writes `arrays` to an npz archive at `path` (atomically; uncompressed, as `numpy.savez`).
pub fn write_npz(path: &Path, arrays: &[NpzArray<'_>]) -> Result<()> {
    for a in arrays {
        let n: usize = a.shape.iter().product();
        if n != a.data.len() {
            return Err(Error::data(
                path,
                format!(
                    "array `{}`: shape {:?} holds {n} values, data has {}",
                    a.name,
                    a.shape,
                    a.data.len()
                ),
            ));
        }
    }
    write_atomic_with(path, |file| {
        let mut npz = npyz::npz::NpzWriter::new(BufWriter::new(file));
        for a in arrays {
            write_npz_array(&mut npz, a)?;
        }
        npz.zip_writer().finish()?;
        Ok(())
    })
}

fn write_npz_array<W: std::io::Write + std::io::Seek>(
    npz: &mut npyz::npz::NpzWriter<W>,
    a: &NpzArray<'_>,
) -> std::io::Result<()> {
    let shape: Vec<u64> = a.shape.iter().map(|&s| s as u64).collect();
    let options =
        npyz::zip::write::FileOptions::default().compression_method(npyz::zip::CompressionMethod::Stored);
    match a.data {
        ArrayData::F64(d) => {
            let mut w = npz.array::<f64>(a.name, options)?.default_dtype().shape(&shape).begin_nd()?;
            w.extend(d.iter().copied())?;
            w.finish()
        }
        ArrayData::F32(d) => {
            let mut w = npz.array::<f32>(a.name, options)?.default_dtype().shape(&shape).begin_nd()?;
            w.extend(d.iter().copied())?;
            w.finish()
        }
        ArrayData::I64(d) => {
            let mut w = npz.array::<i64>(a.name, options)?.default_dtype().shape(&shape).begin_nd()?;
            w.extend(d.iter().copied())?;
            w.finish()
        }
        ArrayData::Str(d) => {
            let width = d.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(1);
            let ty: npyz::TypeStr = format!("<U{width}").parse().map_err(std::io::Error::other)?;
            let mut w =
                npz.array::<str>(a.name, options)?.dtype(npyz::DType::Plain(ty)).shape(&shape).begin_nd()?;
            for s in d {
                w.push(s.as_str())?;
            }
            w.finish()
        }
    }
}

/// An array read back from an npz archive, converted to `f64`.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Shape (C order).
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub data: Vec<f64>,
}

/// An npz archive read into memory.
#[derive(Debug, Clone)]
pub struct Npz {
    path: PathBuf,
    arrays: BTreeMap<String, Array>,
    strings: BTreeMap<String, Vec<String>>,
}

impl Npz {
    /// Reads every array of the archive at `path` (float and integer dtypes become `f64`).
    pub fn read(path: &Path) -> Result<Self> {
        let mut archive = npyz::npz::NpzArchive::open(path)
            .map_err(|e| Error::data(path, format!("not an npz archive: {e}")))?;
        let names: Vec<String> = archive.array_names().map(str::to_string).collect();
        let (mut arrays, mut strings) = (BTreeMap::new(), BTreeMap::new());
        for name in names {
            let npy =
                archive.by_name(&name).map_err(|e| Error::data(path, format!("array `{name}`: {e}")))?;
            let npy = npy.ok_or_else(|| Error::data(path, format!("array `{name}` vanished")))?;
            let bad = |r: String| Error::data(path, format!("array `{name}`: {r}"));
            if npy.dtype().descr().trim_matches('\'').starts_with("<U") {
                strings.insert(name.clone(), read_strings(npy).map_err(bad)?);
            } else {
                arrays.insert(name.clone(), read_array(npy).map_err(bad)?);
            }
        }
        Ok(Self { path: path.to_path_buf(), arrays, strings })
    }

    /// The archive's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Names of the arrays.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.arrays.keys().map(String::as_str)
    }

    /// The array `name`, or an error naming the file and the array.
    pub fn get(&self, name: &str) -> Result<&Array> {
        self.arrays.get(name).ok_or_else(|| {
            let have: Vec<&str> = self.names().collect();
            Error::data(&self.path, format!("missing array `{name}` (has: {})", have.join(", ")))
        })
    }

    /// The string array `name` (numpy `<U`), or an error naming the file and the array.
    pub fn get_strings(&self, name: &str) -> Result<&[String]> {
        self.strings
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| Error::data(&self.path, format!("missing string array `{name}`")))
    }

    /// The array `name`, checked to have `rank` dimensions.
    pub fn get_rank(&self, name: &str, rank: usize) -> Result<&Array> {
        let a = self.get(name)?;
        if a.shape.len() != rank {
            return Err(Error::data(
                &self.path,
                format!("array `{name}` should have {rank} dimensions, has shape {:?}", a.shape),
            ));
        }
        Ok(a)
    }
}

/// The number of values a shape holds, or `None` when the product does not fit in `usize`.
pub(crate) fn shape_len(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |n, &s| n.checked_mul(s))
}

/// The header's shape, refused when its product overflows or exceeds what the file can hold
/// (an npy header may claim any shape; the reader must not trust it for allocations).
fn checked_shape(header: &[u64]) -> std::result::Result<Vec<usize>, String> {
    let shape: Vec<usize> = header
        .iter()
        .map(|&s| usize::try_from(s).map_err(|_| format!("shape {header:?}: dimension {s} is too large")))
        .collect::<std::result::Result<_, _>>()?;
    match shape_len(&shape) {
        Some(n) if u64::try_from(n).is_ok() => Ok(shape),
        _ => Err(format!("shape {header:?} holds more values than fit in memory (the product overflows)")),
    }
}

fn read_array<R: std::io::Read>(npy: npyz::NpyFile<R>) -> std::result::Result<Array, String> {
    let shape = checked_shape(npy.shape())?;
    if npy.order() == npyz::Order::Fortran {
        return Err("Fortran-ordered arrays are not supported; save with C order".into());
    }
    let descr = npy.dtype().descr();
    let data: Vec<f64> = match descr.trim_matches('\'') {
        "<f8" => values(npy, |v: f64| v)?,
        "<f4" => values(npy, |v: f32| f64::from(v))?,
        "<i8" => values(npy, |v: i64| v as f64)?,
        "<i4" => values(npy, |v: i32| f64::from(v))?,
        "|u1" => values(npy, |v: u8| f64::from(v))?,
        "|b1" => values(npy, |b: bool| f64::from(u8::from(b)))?,
        other => {
            return Err(format!(
                "unsupported dtype {other} (use float64, float32, int64, int32, uint8 or bool)"
            ));
        }
    };
    if shape_len(&shape) != Some(data.len()) {
        return Err(format!("shape {shape:?} does not match the {} values stored", data.len()));
    }
    Ok(Array { shape, data })
}

/// Every value of `npy`, converted by `f`. The vector grows with the data actually read, never
/// with the count the header claims (`into_vec` reserves that count up front, so a header
/// claiming 2^40 values of a 1 kB file would abort on allocation).
fn values<T: npyz::Deserialize, R: std::io::Read>(
    npy: npyz::NpyFile<R>,
    f: impl Fn(T) -> f64,
) -> std::result::Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for v in npy.data::<T>().map_err(|e| e.to_string())? {
        out.push(f(v.map_err(|e| format!("truncated or unreadable data: {e}"))?));
    }
    Ok(out)
}

/// Every string of `npy` (numpy `<U`), read like [`values`].
fn read_strings<R: std::io::Read>(npy: npyz::NpyFile<R>) -> std::result::Result<Vec<String>, String> {
    let _ = checked_shape(npy.shape())?;
    let mut out = Vec::new();
    for v in npy.data::<String>().map_err(|e| e.to_string())? {
        out.push(v.map_err(|e| format!("truncated or unreadable data: {e}"))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_a_folder_is_refused_naming_the_holder_and_a_dead_holder_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let lock = RunLock::acquire(dir.path()).unwrap();
        // A live holder other than us: the parent of this test process (pid 1 may be hidden).
        let parent = fs::read_to_string("/proc/self/stat").ok().and_then(|s| {
            s.rsplit(')').next().and_then(|r| r.split_whitespace().nth(1)?.parse::<u32>().ok())
        });
        drop(lock);
        assert!(!dir.path().join(LOCK_FILE).exists(), "dropping the lock removes its file");
        if let Some(pid) = parent.filter(|&p| process_alive(p)) {
            fs::write(dir.path().join(LOCK_FILE), format!("{pid}\n")).unwrap();
            let err = RunLock::acquire(dir.path()).unwrap_err();
            assert!(matches!(err, Error::Config(_)), "{err}");
            assert!(err.to_string().contains(&format!("pid {pid}")), "{err}");
        }
        // pid_max is at most 2^22 on Linux: this pid cannot be alive.
        fs::write(dir.path().join(LOCK_FILE), "4999999\n").unwrap();
        let _taken = RunLock::acquire(dir.path()).unwrap();
        let held = fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap();
        assert_eq!(held.trim(), std::process::id().to_string());
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed_and_live_ones_kept() {
        let dir = tempfile::tempdir().unwrap();
        let dead = dir.path().join(".fig2.6-pretrain-ab.tmp4999999");
        let live = dir.path().join(format!(".data-cd.tmp{}", std::process::id()));
        let work = dir.path().join(".model-ef.work");
        for d in [&dead, &live, &work] {
            fs::create_dir_all(d.join("inner")).unwrap();
        }
        fs::write(dir.path().join(".x.json.tmp4999998"), "{").unwrap();
        assert_eq!(remove_stale_temporaries(dir.path()), 2);
        assert!(!dead.exists() && live.exists() && work.exists());
        assert!(!dir.path().join(".x.json.tmp4999998").exists());
        assert_eq!(temporary_owner(".a.tmp12"), Some(12));
        assert_eq!(temporary_owner(".a.tmp"), None);
        assert_eq!(temporary_owner("a.tmp12"), None);
    }

    #[test]
    fn timestamp_is_utc_civil_time() {
        // 2026-12-12T18:55:44Z is 1_797_101_744 s after the epoch (date -u -d @1797101744).
        let t = UNIX_EPOCH + std::time::Duration::from_secs(1_797_101_744);
        assert_eq!(utc_timestamp(t), "20261212T185544Z");
        assert_eq!(utc_timestamp(UNIX_EPOCH), "19700101T000000Z");
    }

    #[test]
    fn npz_round_trips_shapes_and_values() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.npz");
        let x: Vec<f64> = (0..6).map(|i| i as f64 * 0.5).collect();
        let y: Vec<i64> = vec![3, 1, 4];
        let z: Vec<f32> = vec![0.25, 0.75];
        let names = vec!["q1".to_string(), "ee_x".to_string()];
        let arrays = [
            NpzArray::f64("x", &[2, 3], &x),
            NpzArray::i64("y", &[3], &y),
            NpzArray::f32("z", &[1, 2], &z),
            NpzArray::strings("names", &names),
        ];
        write_npz(&path, &arrays).unwrap();
        let npz = Npz::read(&path).unwrap();
        assert_eq!(npz.get("x").unwrap(), &Array { shape: vec![2, 3], data: x });
        assert_eq!(npz.get("y").unwrap().data, vec![3.0, 1.0, 4.0]);
        assert_eq!(npz.get_rank("z", 2).unwrap().data, vec![0.25, 0.75]);
        assert_eq!(npz.get_strings("names").unwrap(), &names[..]);
        let err = npz.get("w").unwrap_err().to_string();
        assert!(err.contains("missing array `w`") && err.contains("a.npz"), "{err}");
    }

    #[test]
    fn npz_refuses_shape_that_does_not_match_data() {
        let dir = tempfile::tempdir().unwrap();
        let err = write_npz(&dir.path().join("b.npz"), &[NpzArray::f64("x", &[2, 2], &[1.0])]).unwrap_err();
        assert!(err.to_string().contains("holds 4 values, data has 1"), "{err}");
        assert!(!dir.path().join("b.npz").exists());
    }

    #[test]
    fn csv_quotes_cells_and_checks_row_width() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        write_csv_text(&path, &["tool", "rate"], &[vec!["|-, bar".into(), "0.5".into()]]).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "tool,rate\n\"|-, bar\",0.5\n");
        assert!(write_csv(&path, &["a"], &[vec![1.0, 2.0]]).is_err());
    }

    #[test]
    fn metrics_log_appends_one_json_object_per_line() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::create(dir.path().join("run")).unwrap();
        let mut log = run.metrics().unwrap();
        log.log(&serde_json::json!({"iteration": 1, "loss": 0.5})).unwrap();
        log.log(&serde_json::json!({"iteration": 2, "loss": 0.25})).unwrap();
        let text = fs::read_to_string(run.join("metrics.jsonl")).unwrap();
        assert_eq!(text.lines().count(), 2);
        assert!(text.lines().all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok()));
    }
}
