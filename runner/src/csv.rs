//! A small CSV writer for recorded outputs: a `time` column, then one column per output.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::RunnerError;
use crate::master::Recorder;

/// Writes `time,unit.var,...` and one row per communication point. Numbers are written in
/// Rust's shortest round-trip form (`{:?}`: `0.1`, `1.0`, `1e-7`, `NaN`, `inf`).
pub struct CsvWriter<W: Write> {
    out: W,
    path: Option<PathBuf>,
    columns: Vec<String>,
    line: String,
}

impl CsvWriter<BufWriter<File>> {
    /// Creates (truncates) the file, creating its parent directory if needed, and writes
    /// the header.
    pub fn create(path: &Path, columns: &[String]) -> Result<Self, RunnerError> {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(RunnerError::io(parent))?;
        }
        let file = File::create(path).map_err(RunnerError::io(path))?;
        let mut w = CsvWriter::new(BufWriter::new(file), columns)?;
        w.path = Some(path.to_path_buf());
        Ok(w)
    }
}

fn quoted(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_owned()
    }
}

impl<W: Write> CsvWriter<W> {
    pub fn new(mut out: W, columns: &[String]) -> Result<Self, RunnerError> {
        let mut header = String::from("time");
        for c in columns {
            header.push(',');
            header.push_str(&quoted(c));
        }
        header.push('\n');
        out.write_all(header.as_bytes())
            .map_err(|source| RunnerError::Io { path: None, source })?;
        Ok(CsvWriter {
            out,
            path: None,
            columns: columns.to_vec(),
            line: String::new(),
        })
    }

    fn io_error(&self, source: std::io::Error) -> RunnerError {
        RunnerError::Io {
            path: self.path.clone(),
            source,
        }
    }

    pub fn write_row(&mut self, t: f64, values: &[f64]) -> Result<(), RunnerError> {
        use std::fmt::Write as _;
        if values.len() != self.columns.len() {
            return Err(RunnerError::InvalidArgument(format!(
                "CSV row has {} values for {} columns",
                values.len(),
                self.columns.len()
            )));
        }
        self.line.clear();
        // Writing to a String cannot fail.
        let _ = write!(self.line, "{t:?}");
        for v in values {
            let _ = write!(self.line, ",{v:?}");
        }
        self.line.push('\n');
        let result = self.out.write_all(self.line.as_bytes());
        result.map_err(|e| self.io_error(e))
    }

    /// Flushes and returns the underlying writer.
    pub fn finish(mut self) -> Result<W, RunnerError> {
        let result = self.out.flush();
        result.map_err(|e| self.io_error(e))?;
        Ok(self.out)
    }
}

impl<W: Write> Recorder for CsvWriter<W> {
    fn record(&mut self, t: f64, values: &[f64]) -> Result<(), RunnerError> {
        self.write_row(t, values)
    }

    fn columns(&self) -> Option<&[String]> {
        Some(&self.columns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_rows_and_number_format() {
        let columns = vec!["plant.x".to_owned(), "odd,\"name\"".to_owned()];
        let mut w = CsvWriter::new(Vec::new(), &columns).unwrap();
        w.write_row(0.0, &[1.0, 0.1]).unwrap();
        w.write_row(0.02, &[1e-7, f64::NAN]).unwrap();
        assert!(matches!(
            w.write_row(0.04, &[1.0]),
            Err(RunnerError::InvalidArgument(_))
        ));
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert_eq!(
            text,
            "time,plant.x,\"odd,\"\"name\"\"\"\n0.0,1.0,0.1\n0.02,1e-7,NaN\n"
        );
    }

    #[test]
    fn create_makes_the_parent_directory() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/dir/out.csv");
        let w = CsvWriter::create(&path, &["u.y".to_owned()]).unwrap();
        w.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "time,u.y\n");
    }
}
