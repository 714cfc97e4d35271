//! Per-run metrics, computed the same way by every engine (the Python/Dask engine implements
//! [`Accumulator`] line for line), and `metrics.csv`.
//!
//! Over the communication points `t_k = k h` with `t_k ≥ metrics_from`: RMS and maximum of
//! |error| for the along-track, cross-track and vertical errors (the controller's outputs),
//! the mean signed vertical error, RMS and maximum of the 3D error `√(a² + c² + v²)`, and the
//! fraction of points where either fin command is at its range limit (within 1e-12 rad).
//! Sums are plain sequential sums in `k` order, so the engines agree to rounding.
//!
//! A run *failed* when the co-simulation stopped with an error (`error`), when a metric is not
//! finite (`non_finite`), or when the 3D error exceeded the study's `lost_path` (`lost_path`).

use std::path::Path;

/// Streaming accumulator of one run's metrics.
#[derive(Debug, Clone)]
pub struct Accumulator {
    from: f64,
    max_fin: f64,
    n: usize,
    last_time: f64,
    sq: [f64; 4],
    max: [f64; 4],
    vertical_sum: f64,
    saturated: usize,
}

/// One run's metrics (the columns of `metrics.csv` after `run, case, law, engine`).
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    /// Points that entered the metrics.
    pub samples: usize,
    /// Last communication point recorded (s).
    pub end_time: f64,
    pub along_rms: f64,
    pub along_max: f64,
    pub cross_rms: f64,
    pub cross_max: f64,
    pub vertical_rms: f64,
    pub vertical_max: f64,
    /// Mean signed vertical error (> 0: below the path).
    pub vertical_mean: f64,
    pub rms_3d: f64,
    pub max_3d: f64,
    /// Fraction of points with a fin at its range limit.
    pub fin_saturation: f64,
    pub failed: bool,
    /// `""`, `error`, `non_finite` or `lost_path`.
    pub failure_kind: String,
    pub failure: String,
}

impl Accumulator {
    pub fn new(metrics_from: f64, max_fin: f64) -> Self {
        Self {
            from: metrics_from,
            max_fin,
            n: 0,
            last_time: f64::NAN,
            sq: [0.0; 4],
            max: [0.0; 4],
            vertical_sum: 0.0,
            saturated: 0,
        }
    }

    /// One communication point.
    pub fn push(&mut self, t: f64, along: f64, cross: f64, vertical: f64, stern: f64, rudder: f64) {
        self.last_time = t;
        if t < self.from {
            return;
        }
        let e3 = (along * along + cross * cross + vertical * vertical).sqrt();
        for (i, v) in [along, cross, vertical, e3].into_iter().enumerate() {
            self.sq[i] += v * v;
            self.max[i] = self.max[i].max(v.abs());
        }
        self.vertical_sum += vertical;
        let lim = self.max_fin - 1e-12;
        if stern.abs() >= lim || rudder.abs() >= lim {
            self.saturated += 1;
        }
        self.n += 1;
    }

    /// The metrics, with the error that stopped the run (if any).
    pub fn finish(&self, error: Option<String>, lost_path: f64) -> RunMetrics {
        let n = self.n as f64;
        let rms = |i: usize| {
            if self.n > 0 {
                (self.sq[i] / n).sqrt()
            } else {
                f64::NAN
            }
        };
        let max = |i: usize| if self.n > 0 { self.max[i] } else { f64::NAN };
        let mut m = RunMetrics {
            samples: self.n,
            end_time: self.last_time,
            along_rms: rms(0),
            along_max: max(0),
            cross_rms: rms(1),
            cross_max: max(1),
            vertical_rms: rms(2),
            vertical_max: max(2),
            vertical_mean: if self.n > 0 {
                self.vertical_sum / n
            } else {
                f64::NAN
            },
            rms_3d: rms(3),
            max_3d: max(3),
            fin_saturation: if self.n > 0 {
                self.saturated as f64 / n
            } else {
                f64::NAN
            },
            failed: false,
            failure_kind: String::new(),
            failure: String::new(),
        };
        if let Some(e) = error {
            m.failed = true;
            m.failure_kind = "error".into();
            m.failure = e;
        } else if !(m.rms_3d.is_finite() && m.max_3d.is_finite()) {
            m.failed = true;
            m.failure_kind = "non_finite".into();
            m.failure = "no finite error samples after metrics_from".into();
        } else if m.max_3d > lost_path {
            m.failed = true;
            m.failure_kind = "lost_path".into();
            m.failure = format!("3D error reached {:.3} m > {lost_path} m", m.max_3d);
        }
        m
    }
}

/// The columns of `metrics.csv`.
pub const COLUMNS: [&str; 19] = [
    "run",
    "case",
    "law",
    "engine",
    "samples",
    "end_time",
    "along_rms",
    "along_max",
    "cross_rms",
    "cross_max",
    "vertical_rms",
    "vertical_max",
    "vertical_mean",
    "rms_3d",
    "max_3d",
    "fin_saturation",
    "failed",
    "failure_kind",
    "failure",
];

/// A row of `metrics.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsRow {
    pub run: usize,
    pub case: usize,
    pub law: String,
    /// `fmu`, `rust` (or `fmpy` from the Dask engine).
    pub engine: String,
    pub metrics: RunMetrics,
}

/// One CSV record with its newline, through the `csv` crate: a field is quoted only when it holds
/// a comma, a quote or a `\n` (`"` doubled), as Python's `csv` module writes it (`QUOTE_MINIMAL`,
/// `lineterminator="\n"`), so both engines write the same bytes (the rows' texts have no `\r`:
/// failure messages are flattened to one line).
pub fn csv_record<I, F>(fields: I) -> String
where
    I: IntoIterator<Item = F>,
    F: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing into a Vec cannot fail, and every field is UTF-8 text.
    let _ = w.write_record(fields);
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// The records of CSV text (quoted fields unquoted), header included; rows may differ in length.
pub fn csv_records(text: &str) -> Result<Vec<Vec<String>>, String> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        // The files end lines with `\n` only; a `\r` inside a field is text.
        .terminator(csv::Terminator::Any(b'\n'))
        .from_reader(text.as_bytes())
        .records()
        .map(|r| {
            r.map(|r| r.iter().map(str::to_owned).collect())
                .map_err(|e| e.to_string())
        })
        .collect()
}

/// `metrics.csv` text, rows in the given order.
pub fn to_csv(rows: &[MetricsRow]) -> String {
    let mut out = csv_record(COLUMNS);
    for r in rows {
        out.push_str(&csv_line(r));
    }
    out
}

/// One row of `metrics.csv`, with its newline (numbers in Rust's shortest round-trip form, so a
/// row read back and written again is the same text).
fn csv_line(r: &MetricsRow) -> String {
    let m = &r.metrics;
    csv_record([
        r.run.to_string(),
        r.case.to_string(),
        r.law.clone(),
        r.engine.clone(),
        m.samples.to_string(),
        m.end_time.to_string(),
        m.along_rms.to_string(),
        m.along_max.to_string(),
        m.cross_rms.to_string(),
        m.cross_max.to_string(),
        m.vertical_rms.to_string(),
        m.vertical_max.to_string(),
        m.vertical_mean.to_string(),
        m.rms_3d.to_string(),
        m.max_3d.to_string(),
        m.fin_saturation.to_string(),
        u8::from(m.failed).to_string(),
        m.failure_kind.clone(),
        m.failure.replace(['\n', '\r'], " "),
    ])
}

/// The journal of a study in progress, `metrics.partial.csv`: the `metrics.csv` header, then one
/// row per finished run in completion order, each written and flushed as the run ends, so a
/// study killed at any moment (even SIGKILL) leaves every finished run on disk.
pub struct Journal {
    file: std::sync::Mutex<std::fs::File>,
}

impl Journal {
    /// Starts the journal at `path` with `rows` already in it (the ones resumed from), replacing
    /// what was there (a torn last line of a killed study is dropped that way).
    pub fn create(path: &Path, rows: &[MetricsRow]) -> Result<Self, String> {
        use std::io::Write;
        let err = |e: std::io::Error| format!("{}: {e}", path.display());
        let tmp = path.with_extension("csv.tmp");
        std::fs::write(&tmp, to_csv(rows)).map_err(err)?;
        std::fs::rename(&tmp, path).map_err(err)?;
        let mut file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(err)?;
        file.flush().map_err(err)?;
        Ok(Self {
            file: std::sync::Mutex::new(file),
        })
    }

    /// Appends one finished run and flushes it to the file.
    pub fn append(&self, row: &MetricsRow) -> Result<(), String> {
        use std::io::Write;
        let line = csv_line(row);
        let mut f = self.file.lock().map_err(|_| "journal lock poisoned")?;
        f.write_all(line.as_bytes())
            .and_then(|()| f.flush())
            .map_err(|e| format!("metrics journal: {e}"))
    }
}

/// The complete rows of a journal (or of a `metrics.csv`): a last line without its newline is
/// a run that was being written when the study was killed, and is left out.
pub fn read_journal(path: &Path) -> Result<Vec<MetricsRow>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("read {}: {e}", path.display()))?;
    let complete = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    if complete.is_empty() {
        return Ok(Vec::new());
    }
    from_csv(complete).map_err(|e| format!("{}: {e}", path.display()))
}

pub fn write(path: &Path, rows: &[MetricsRow]) -> Result<(), String> {
    std::fs::write(path, to_csv(rows)).map_err(|e| format!("write {}: {e}", path.display()))
}

/// Reads `metrics.csv` (from any engine: columns are found by name).
pub fn from_csv(text: &str) -> Result<Vec<MetricsRow>, String> {
    let records = csv_records(text)?;
    let mut lines = records.iter();
    let header = lines.next().ok_or("empty metrics file")?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("metrics file has no column `{name}`"))
    };
    let idx: Vec<usize> = COLUMNS.iter().map(|c| col(c)).collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for (ln, f) in lines.enumerate() {
        if f.iter().all(|field| field.trim().is_empty()) {
            continue;
        }
        let get = |k: usize| -> Result<&str, String> {
            f.get(idx[k])
                .map(String::as_str)
                .ok_or_else(|| format!("metrics line {}: too few fields", ln + 2))
        };
        let num = |k: usize| -> Result<f64, String> {
            let s = get(k)?;
            match s.to_ascii_lowercase().as_str() {
                "nan" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => s
                    .parse()
                    .map_err(|e| format!("metrics line {}: `{}`: {e}", ln + 2, COLUMNS[k])),
            }
        };
        let int = |k: usize| -> Result<usize, String> {
            get(k)?
                .parse()
                .map_err(|e| format!("metrics line {}: `{}`: {e}", ln + 2, COLUMNS[k]))
        };
        rows.push(MetricsRow {
            run: int(0)?,
            case: int(1)?,
            law: get(2)?.to_owned(),
            engine: get(3)?.to_owned(),
            metrics: RunMetrics {
                samples: int(4)?,
                end_time: num(5)?,
                along_rms: num(6)?,
                along_max: num(7)?,
                cross_rms: num(8)?,
                cross_max: num(9)?,
                vertical_rms: num(10)?,
                vertical_max: num(11)?,
                vertical_mean: num(12)?,
                rms_3d: num(13)?,
                max_3d: num(14)?,
                fin_saturation: num(15)?,
                failed: matches!(get(16)?, "1" | "true" | "True"),
                failure_kind: get(17)?.to_owned(),
                failure: get(18)?.to_owned(),
            },
        });
    }
    Ok(rows)
}

pub fn read(path: &Path) -> Result<Vec<MetricsRow>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("read {}: {e}", path.display()))?;
    from_csv(&text).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(run: usize, x: f64) -> MetricsRow {
        MetricsRow {
            run,
            case: run / 3,
            law: "PID".into(),
            engine: "fmu".into(),
            metrics: RunMetrics {
                samples: 3,
                end_time: 40.0,
                along_rms: x,
                along_max: 0.1 + x,
                cross_rms: 1.0 / 3.0,
                cross_max: f64::NAN,
                vertical_rms: 1e-300,
                vertical_max: x * 7.0,
                vertical_mean: -x,
                rms_3d: x,
                max_3d: x,
                fin_saturation: 0.0,
                failed: run == 1,
                failure_kind: if run == 1 {
                    "error".into()
                } else {
                    String::new()
                },
                failure: if run == 1 {
                    "a, \"quoted\" failure".into()
                } else {
                    String::new()
                },
            },
        }
    }

    #[test]
    fn the_journal_keeps_every_finished_run_and_drops_a_torn_line() {
        let dir = std::env::temp_dir().join(format!("study-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("metrics.partial.csv");
        let first = [row(0, 0.1), row(1, 0.123_456_789_012_345_67)];
        let journal = Journal::create(&path, &first).unwrap();
        journal.append(&row(4, 2.5e-7)).unwrap();
        drop(journal);
        // A study killed while writing a row leaves part of it.
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("5,1,PID,fmu,3,40");
        std::fs::write(&path, &text).unwrap();
        let rows = read_journal(&path).unwrap();
        assert_eq!(rows.iter().map(|r| r.run).collect::<Vec<_>>(), [0, 1, 4]);
        // Read back and written again: the same text (numbers round-trip).
        assert_eq!(to_csv(&rows), text[..text.rfind('\n').unwrap() + 1]);
        assert_eq!(rows[1].metrics.failure, "a, \"quoted\" failure");
        // Resuming rewrites the journal without the torn line.
        let journal = Journal::create(&path, &rows).unwrap();
        journal.append(&row(5, 1.0)).unwrap();
        assert_eq!(read_journal(&path).unwrap().len(), 4);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A name with a comma and a quote, and values at full precision: written and read back,
    /// the same text and every `f64` the same bits; today's plain names are written unquoted,
    /// as before (and as Python's `csv` writes them).
    #[test]
    fn names_with_commas_and_full_precision_values_round_trip() {
        let mut odd = row(2, 0.1 + 0.2);
        odd.law = "law, \"four\"".into();
        odd.metrics.cross_rms = 5e-324;
        odd.metrics.max_3d = f64::MAX;
        odd.metrics.vertical_mean = -0.0;
        let plain = row(3, 1.0 / 3.0);
        let text = to_csv(&[odd.clone(), plain.clone()]);
        assert!(
            text.starts_with(&format!("{}\n", COLUMNS.join(","))),
            "{text}"
        );
        let back = from_csv(&text).unwrap();
        assert_eq!(back[0].law, odd.law);
        for (got, want) in back.iter().zip([&odd, &plain]) {
            let bits = |m: &RunMetrics| {
                [
                    m.end_time,
                    m.along_rms,
                    m.along_max,
                    m.cross_rms,
                    m.cross_max,
                    m.vertical_rms,
                    m.vertical_max,
                    m.vertical_mean,
                    m.rms_3d,
                    m.max_3d,
                    m.fin_saturation,
                ]
                .map(f64::to_bits)
            };
            assert_eq!(bits(&got.metrics), bits(&want.metrics));
        }
        assert_eq!(to_csv(&back), text);
        let header = csv_records("time,\"a,b\"\n1,2\n").unwrap();
        assert_eq!(header[0], ["time", "a,b"]);
        assert_eq!(csv_record(["time", "a,b"]), "time,\"a,b\"\n");
    }
}
