//! The CSV writer for recorded outputs: a `time` column, then one column per output, through
//! the `csv` crate (a column name with a comma, a quote or a line break is quoted, `"` doubled:
//! RFC 4180, as Python's `csv` module writes and reads it).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::RunnerError;
use crate::master::Recorder;

/// Writes `time,unit.var,...` and one row per communication point. Numbers are written in
/// Rust's shortest round-trip form (`{:?}`: `0.1`, `1.0`, `1e-7`, `NaN`, `inf`), so a value read
/// back is the same `f64`, bit for bit.
pub struct CsvWriter<W: Write> {
    out: csv::Writer<W>,
    path: Option<PathBuf>,
    columns: Vec<String>,
    field: String,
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

/// The writer the project's CSV files share: `,`, `"` only where needed, `\n` line ends.
fn builder() -> csv::WriterBuilder {
    let mut b = csv::WriterBuilder::new();
    b.terminator(csv::Terminator::Any(b'\n'))
        .quote_style(csv::QuoteStyle::Necessary);
    b
}

impl<W: Write> CsvWriter<W> {
    pub fn new(out: W, columns: &[String]) -> Result<Self, RunnerError> {
        let mut w = CsvWriter {
            out: builder().from_writer(out),
            path: None,
            columns: columns.to_vec(),
            field: String::new(),
        };
        let header = std::iter::once("time").chain(columns.iter().map(String::as_str));
        let result = w.out.write_record(header);
        result.map_err(|e| w.csv_error(e))?;
        Ok(w)
    }

    fn csv_error(&self, e: csv::Error) -> RunnerError {
        let source = match e.into_kind() {
            csv::ErrorKind::Io(e) => e,
            other => std::io::Error::other(format!("{other:?}")),
        };
        RunnerError::Io {
            path: self.path.clone(),
            source,
        }
    }

    fn write_row(&mut self, t: f64, values: &[f64]) -> Result<(), RunnerError> {
        use std::fmt::Write as _;
        if values.len() != self.columns.len() {
            return Err(RunnerError::InvalidArgument(format!(
                "CSV row has {} values for {} columns",
                values.len(),
                self.columns.len()
            )));
        }
        for v in std::iter::once(&t).chain(values) {
            self.field.clear();
            // Writing to a String cannot fail.
            let _ = write!(self.field, "{v:?}");
            let result = self.out.write_field(&self.field);
            result.map_err(|e| self.csv_error(e))?;
        }
        let result = self.out.write_record(None::<&[u8]>);
        result.map_err(|e| self.csv_error(e))
    }

    /// Flushes and returns the underlying writer.
    pub fn finish(mut self) -> Result<W, RunnerError> {
        let result = self.out.flush();
        result.map_err(|source| RunnerError::Io {
            path: self.path.clone(),
            source,
        })?;
        let path = self.path.clone();
        self.out.into_inner().map_err(|e| RunnerError::Io {
            path,
            source: std::io::Error::other(e.to_string()),
        })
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

    /// A column name with a comma, a quote and a line break, and values at full precision
    /// (subnormal, the largest finite, a sum that is not its decimal, -0, infinities), read back
    /// by the `csv` crate's reader: the same names, and every value the same bits.
    #[test]
    fn names_and_values_round_trip_bit_for_bit() {
        let columns = vec![
            "plant.x".to_owned(),
            "odd, \"quoted\"\nname".to_owned(),
            "u.y".to_owned(),
        ];
        let rows: [(f64, [f64; 3]); 3] = [
            (0.0, [0.1 + 0.2, 5e-324, f64::MAX]),
            (0.02, [-0.0, f64::INFINITY, f64::NEG_INFINITY]),
            (
                1.0 / 3.0,
                [std::f64::consts::PI, -1.0e-300, 123_456_789.012_345_67],
            ),
        ];
        let mut w = CsvWriter::new(Vec::new(), &columns).unwrap();
        for (t, v) in &rows {
            w.write_row(*t, v).unwrap();
        }
        let bytes = w.finish().unwrap();
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
        assert_eq!(header[0], "time");
        assert_eq!(header[1..], columns[..]);
        let back: Vec<Vec<f64>> = r
            .records()
            .map(|rec| rec.unwrap().iter().map(|f| f.parse().unwrap()).collect())
            .collect();
        assert_eq!(back.len(), rows.len());
        for (got, (t, v)) in back.iter().zip(&rows) {
            let want: Vec<u64> = std::iter::once(t).chain(v).map(|x| x.to_bits()).collect();
            let got: Vec<u64> = got.iter().map(|x| x.to_bits()).collect();
            assert_eq!(got, want);
        }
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
