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

/// `YYYYmmddTHHMMSSZ` for `time` in UTC (civil-from-days, proleptic Gregorian).
pub fn utc_timestamp(time: SystemTime) -> String {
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
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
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
pub fn write_csv_text(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<()> {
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
                strings.insert(name.clone(), npy.into_vec::<String>().map_err(|e| bad(e.to_string()))?);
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

fn read_array<R: std::io::Read>(npy: npyz::NpyFile<R>) -> std::result::Result<Array, String> {
    let shape: Vec<usize> = npy.shape().iter().map(|&s| s as usize).collect();
    if npy.order() == npyz::Order::Fortran {
        return Err("Fortran-ordered arrays are not supported; save with C order".into());
    }
    let descr = npy.dtype().descr();
    let data: Vec<f64> = match descr.trim_matches('\'') {
        "<f8" => npy.into_vec::<f64>().map_err(|e| e.to_string())?,
        "<f4" => npy.into_vec::<f32>().map_err(|e| e.to_string())?.into_iter().map(f64::from).collect(),
        "<i8" => npy.into_vec::<i64>().map_err(|e| e.to_string())?.into_iter().map(|v| v as f64).collect(),
        "<i4" => npy.into_vec::<i32>().map_err(|e| e.to_string())?.into_iter().map(f64::from).collect(),
        "|u1" => npy.into_vec::<u8>().map_err(|e| e.to_string())?.into_iter().map(f64::from).collect(),
        "|b1" => npy
            .into_vec::<bool>()
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|b| f64::from(u8::from(b)))
            .collect(),
        other => {
            return Err(format!(
                "unsupported dtype {other} (use float64, float32, int64, int32, uint8 or bool)"
            ));
        }
    };
    Ok(Array { shape, data })
}

#[cfg(test)]
mod tests {
    use super::*;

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
