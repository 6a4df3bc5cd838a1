//! CSV files of demonstrations and queries.
//!
//! The format: a header row naming the columns, then one sample per row.
//! Columns are addressed by name. A demonstration column (by default `demo`;
//! its values may be numbers or text) splits the rows into demonstrations in
//! order of first appearance; without one the whole file is one
//! demonstration. The point coordinates follow the ambient order of the
//! manifold (for example `t, x, y, z, qw, qx, qy, qz` on R¹ × R³ × Quat).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use riepbd_manifold_core::Manifold;

use crate::error::{IoError, Result};

/// A CSV file read whole: its header and its records with their line numbers.
#[derive(Debug, Clone)]
pub struct Table {
    path: PathBuf,
    header: Vec<String>,
    records: Vec<csv::StringRecord>,
    lines: Vec<u64>,
}

impl Table {
    /// Reads `path`.
    ///
    /// # Errors
    /// The file cannot be read, a record does not parse or has another
    /// number of fields than the header, the header repeats a name, or the
    /// file has no header.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let file = std::fs::File::open(&path).map_err(|source| IoError::File {
            path: path.clone(),
            source,
        })?;
        Self::from_reader(path, file)
    }

    /// Reads CSV text from `reader`; `path` names it in errors.
    ///
    /// # Errors
    /// As [`read`](Self::read).
    pub fn from_reader(path: PathBuf, reader: impl std::io::Read) -> Result<Self> {
        let (mut rdr, header) = Self::open(&path, reader)?;
        let mut table = Table {
            path,
            header,
            records: Vec::new(),
            lines: Vec::new(),
        };
        table.fill(&mut rdr, usize::MAX)?;
        Ok(table)
    }

    /// Reads `path` in chunks of at most `rows` data rows (at least one),
    /// each a table with the file's header and the rows' own line numbers,
    /// and hands them to `each` in file order, so that memory holds one
    /// chunk whatever the length of the file. `each` sees at least one
    /// chunk, empty for a file without data rows, so that a header missing
    /// a column is still found. Returns the number of data rows.
    ///
    /// # Errors
    /// As [`read`](Self::read), found chunk by chunk (earlier chunks have
    /// been handed on by then); what `each` returns.
    pub fn read_chunks<F, E>(path: impl AsRef<Path>, rows: usize, mut each: F) -> Result<usize, E>
    where
        F: FnMut(&Table) -> Result<(), E>,
        E: From<IoError>,
    {
        let path = path.as_ref().to_path_buf();
        let file = std::fs::File::open(&path).map_err(|source| IoError::File {
            path: path.clone(),
            source,
        })?;
        let (mut rdr, header) = Self::open(&path, file)?;
        let mut chunk = Table {
            path,
            header,
            records: Vec::new(),
            lines: Vec::new(),
        };
        let mut total = 0;
        loop {
            chunk.records.clear();
            chunk.lines.clear();
            let more = chunk.fill(&mut rdr, rows.max(1))?;
            total += chunk.len();
            if !chunk.is_empty() || total == 0 {
                each(&chunk)?;
            }
            if !more {
                return Ok(total);
            }
        }
    }

    /// A CSV reader positioned after the header, and the header, checked.
    fn open<R: std::io::Read>(path: &Path, reader: R) -> Result<(csv::Reader<R>, Vec<String>)> {
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(reader);
        let header: Vec<String> = rdr
            .headers()
            .map_err(|source| IoError::Csv {
                path: path.to_path_buf(),
                source,
            })?
            .iter()
            .map(str::to_string)
            .collect();
        let shape = |reason: String| IoError::Shape {
            path: path.to_path_buf(),
            reason,
        };
        if header.iter().all(String::is_empty) {
            return Err(shape(
                "the file is empty; it needs a header row naming the columns".into(),
            ));
        }
        for (j, name) in header.iter().enumerate() {
            if header[..j].contains(name) {
                return Err(shape(format!("the header names column `{name}` twice")));
            }
        }
        Ok((rdr, header))
    }

    /// Appends up to `rows` records of `rdr`; whether the file may hold more.
    fn fill(&mut self, rdr: &mut csv::Reader<impl std::io::Read>, rows: usize) -> Result<bool> {
        let mut record = csv::StringRecord::new();
        while self.records.len() < rows {
            let more = rdr
                .read_record(&mut record)
                .map_err(|source| IoError::Csv {
                    path: self.path.clone(),
                    source,
                })?;
            if !more {
                return Ok(false);
            }
            self.lines
                .push(record.position().map_or(0, csv::Position::line));
            self.records.push(record.clone());
        }
        Ok(true)
    }

    /// The file this table came from.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The column names.
    #[must_use]
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Number of data rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Whether the file has no data rows.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// The 1-based line of data row `i`.
    #[must_use]
    pub fn line(&self, i: usize) -> u64 {
        self.lines[i]
    }

    /// Whether the header has a column `name`.
    #[must_use]
    pub fn has_column(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// The index of column `name`.
    ///
    /// # Errors
    /// [`IoError::MissingColumn`] naming the header.
    pub fn column(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| IoError::MissingColumn {
                path: self.path.clone(),
                name: name.to_string(),
                header: self.header.join(","),
            })
    }

    /// The text of column `col` in every row.
    #[must_use]
    pub fn strings(&self, col: usize) -> Vec<&str> {
        self.records.iter().map(|r| &r[col]).collect()
    }

    /// The numbers of columns `cols` of row `i`, appended to `out`.
    ///
    /// # Errors
    /// [`IoError::Number`] naming line and column for a field that is not a
    /// finite number.
    pub fn row_numbers(&self, i: usize, cols: &[usize], out: &mut Vec<f64>) -> Result<()> {
        let record = &self.records[i];
        for &c in cols {
            let text = &record[c];
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => out.push(v),
                _ => {
                    return Err(IoError::Number {
                        path: self.path.clone(),
                        line: self.lines[i],
                        column: c + 1,
                        name: self.header[c].clone(),
                        value: text.to_string(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Columns `cols` of every row, row-major (N × `cols.len()`).
    ///
    /// # Errors
    /// As [`row_numbers`](Self::row_numbers).
    pub fn numbers(&self, cols: &[usize]) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(self.len() * cols.len());
        for i in 0..self.len() {
            self.row_numbers(i, cols, &mut out)?;
        }
        Ok(out)
    }

    /// The indices of `names`, or of every column but `except` when `names`
    /// is `None`.
    ///
    /// # Errors
    /// A named column that is missing, or a name given twice.
    pub fn select(&self, names: Option<&[String]>, except: &[&str]) -> Result<Vec<usize>> {
        match names {
            Some(names) => {
                if let Some((j, name)) = names
                    .iter()
                    .enumerate()
                    .find(|(j, n)| names[..*j].contains(n))
                {
                    return Err(IoError::Shape {
                        path: self.path.clone(),
                        reason: format!(
                            "column `{name}` is selected twice (at positions {} and {}); each \
                             coordinate needs its own column",
                            names.iter().position(|n| n == name).unwrap_or(0) + 1,
                            j + 1
                        ),
                    });
                }
                names.iter().map(|n| self.column(n)).collect()
            }
            None => Ok((0..self.header.len())
                .filter(|&j| !except.contains(&self.header[j].as_str()))
                .collect()),
        }
    }

    /// Reads the points of `manifold` from columns `cols` of every row,
    /// checking each against the manifold.
    ///
    /// # Errors
    /// A wrong number of columns for the manifold, a field that is not a
    /// number, or a row that is not a point ([`IoError::NotAPoint`] names the
    /// line, the columns and the violated constraint, e.g. a quaternion norm).
    pub fn points(&self, manifold: &dyn Manifold, cols: &[usize]) -> Result<Vec<f64>> {
        let a = manifold.ambient_dim();
        if cols.len() != a {
            let names: Vec<&str> = cols.iter().map(|&c| self.header[c].as_str()).collect();
            return Err(IoError::Shape {
                path: self.path.clone(),
                reason: format!(
                    "{} has {a} coordinates per point but {} columns were selected ({})",
                    manifold.label(),
                    cols.len(),
                    names.join(",")
                ),
            });
        }
        let mut out = Vec::with_capacity(self.len() * a);
        for i in 0..self.len() {
            let start = out.len();
            self.row_numbers(i, cols, &mut out)?;
            manifold
                .check(&out[start..])
                .map_err(|source| IoError::NotAPoint {
                    path: self.path.clone(),
                    line: self.lines[i],
                    columns: self.describe(cols),
                    manifold: manifold.label(),
                    source: Box::new(source),
                })?;
        }
        Ok(out)
    }

    fn describe(&self, cols: &[usize]) -> String {
        cols.iter()
            .map(|&c| format!("{}({})", self.header[c], c + 1))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// One demonstration read from a file.
#[derive(Debug, Clone)]
pub struct Demo {
    /// Its value in the demonstration column (`"0"` without one).
    pub id: String,
    /// Its points, row-major (`len × ambient_dim`).
    pub points: Vec<f64>,
    /// The 1-based file line of each point.
    pub lines: Vec<u64>,
}

impl Demo {
    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// Whether it has no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
}

/// The demonstrations of a CSV file, as points of one manifold.
#[derive(Debug, Clone)]
pub struct Demonstrations {
    /// The file.
    pub path: PathBuf,
    /// The names of the point columns, in ambient order.
    pub columns: Vec<String>,
    /// The demonstrations in order of first appearance.
    pub demos: Vec<Demo>,
}

impl Demonstrations {
    /// Reads `path`: the point columns `columns` (all but `demo_column` when
    /// `None`), split by `demo_column` when the file has it. The file is read
    /// in chunks, so memory holds the points, not the file's text.
    ///
    /// # Errors
    /// As [`Table::read`] and [`Table::points`]; a file with no data rows.
    pub fn read(
        path: impl AsRef<Path>,
        manifold: &dyn Manifold,
        columns: Option<&[String]>,
        demo_column: &str,
    ) -> Result<Self> {
        let path = path.as_ref();
        let mut grouping = Grouping::new(path, columns, demo_column)?;
        Table::read_chunks(path, READ_CHUNK, |chunk| {
            grouping.add(chunk, manifold, columns, demo_column)
        })?;
        grouping.finish()
    }

    /// As [`read`](Self::read), from a table already read.
    ///
    /// # Errors
    /// As [`read`](Self::read).
    pub fn from_table(
        table: &Table,
        manifold: &dyn Manifold,
        columns: Option<&[String]>,
        demo_column: &str,
    ) -> Result<Self> {
        let mut grouping = Grouping::new(table.path(), columns, demo_column)?;
        grouping.add(table, manifold, columns, demo_column)?;
        grouping.finish()
    }

    /// All points of all demonstrations, concatenated.
    #[must_use]
    pub fn all_points(&self) -> Vec<f64> {
        self.demos
            .iter()
            .flat_map(|d| d.points.iter().copied())
            .collect()
    }

    /// The number of samples of each demonstration.
    #[must_use]
    pub fn lengths(&self) -> Vec<usize> {
        self.demos.iter().map(Demo::len).collect()
    }

    /// The demonstration index and sample of row `row` of
    /// [`all_points`](Self::all_points), or `None` past the end.
    #[must_use]
    pub fn locate(&self, mut row: usize) -> Option<(usize, usize)> {
        for (d, demo) in self.demos.iter().enumerate() {
            if row < demo.len() {
                return Some((d, row));
            }
            row -= demo.len();
        }
        None
    }
}

/// Rows read by [`Demonstrations::read`] at a time.
const READ_CHUNK: usize = 8192;

/// Demonstrations being gathered from the chunks of a file, in the order of
/// their first row; the index by id keeps the grouping linear in the number
/// of rows.
struct Grouping {
    path: PathBuf,
    columns: Vec<String>,
    demos: Vec<Demo>,
    index: HashMap<String, usize>,
}

impl Grouping {
    fn new(path: &Path, columns: Option<&[String]>, demo_column: &str) -> Result<Self> {
        if let Some(names) = columns
            && names.iter().any(|n| n == demo_column)
        {
            return Err(IoError::Shape {
                path: path.to_path_buf(),
                reason: format!(
                    "column `{demo_column}` names demonstrations and cannot be a coordinate"
                ),
            });
        }
        Ok(Grouping {
            path: path.to_path_buf(),
            columns: Vec::new(),
            demos: Vec::new(),
            index: HashMap::new(),
        })
    }

    /// Adds the rows of `table` (a whole file or one chunk of it).
    fn add(
        &mut self,
        table: &Table,
        manifold: &dyn Manifold,
        columns: Option<&[String]>,
        demo_column: &str,
    ) -> Result<()> {
        let cols = table.select(columns, &[demo_column])?;
        let points = table.points(manifold, &cols)?;
        if self.columns.is_empty() {
            self.columns = cols.iter().map(|&c| table.header()[c].clone()).collect();
        }
        let a = manifold.ambient_dim();
        let ids = table
            .has_column(demo_column)
            .then(|| table.column(demo_column))
            .transpose()?;
        for i in 0..table.len() {
            let id = ids.map_or("0", |c| &table.records[i][c]);
            let k = match self.index.get(id) {
                Some(&k) => k,
                None => {
                    self.index.insert(id.to_string(), self.demos.len());
                    self.demos.push(Demo {
                        id: id.to_string(),
                        points: Vec::new(),
                        lines: Vec::new(),
                    });
                    self.demos.len() - 1
                }
            };
            let demo = &mut self.demos[k];
            demo.points.extend_from_slice(&points[i * a..(i + 1) * a]);
            demo.lines.push(table.line(i));
        }
        Ok(())
    }

    fn finish(self) -> Result<Demonstrations> {
        if self.demos.is_empty() {
            return Err(IoError::Shape {
                path: self.path,
                reason: "the file has a header but no data rows".into(),
            });
        }
        Ok(Demonstrations {
            path: self.path,
            columns: self.columns,
            demos: self.demos,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use riepbd_euclidean as _;
    use riepbd_manifold_core::spec::parse as parse_spec;
    use riepbd_quaternion as _;

    fn table(text: &str) -> Table {
        Table::from_reader(PathBuf::from("demo.csv"), text.as_bytes()).unwrap()
    }

    #[test]
    fn demonstrations_split_by_the_demo_column_in_order_of_appearance() {
        let m = parse_spec("R1*R2").unwrap();
        let t = table("demo,t,x,y\nb,0,1,2\na,0,3,4\nb,1,5,6\n");
        let d = Demonstrations::from_table(&t, &*m, None, "demo").unwrap();
        assert_eq!(d.columns, ["t", "x", "y"]);
        assert_eq!(d.demos.len(), 2);
        assert_eq!(d.demos[0].id, "b");
        assert_eq!(d.demos[0].points, [0.0, 1.0, 2.0, 1.0, 5.0, 6.0]);
        assert_eq!(d.demos[0].lines, [2, 4]);
        assert_eq!(d.demos[1].points, [0.0, 3.0, 4.0]);
    }

    #[test]
    fn many_interleaved_demonstrations_are_grouped_row_by_row() {
        let m = parse_spec("R1").unwrap();
        let (demos, rows) = (5_000, 4);
        let mut text = String::from("demo,t\n");
        for r in 0..rows {
            for d in 0..demos {
                text.push_str(&format!("d{d},{r}\n"));
            }
        }
        // The 20 000 rows of the file are read in three chunks; a table read
        // whole is grouped the same.
        let path =
            std::env::temp_dir().join(format!("riepbd-io-chunks-{}.csv", std::process::id()));
        std::fs::write(&path, &text).unwrap();
        let read = Demonstrations::read(&path, &*m, None, "demo").unwrap();
        std::fs::remove_file(&path).unwrap();
        let whole = Demonstrations::from_table(&table(&text), &*m, None, "demo").unwrap();
        for g in [read, whole] {
            assert_eq!(g.demos.len(), demos);
            assert_eq!(g.columns, ["t"]);
            for (d, demo) in g.demos.iter().enumerate() {
                assert_eq!(demo.id, format!("d{d}"));
                assert_eq!(demo.points, [0.0, 1.0, 2.0, 3.0]);
                let lines: Vec<u64> = (0..rows).map(|r| (r * demos + d + 2) as u64).collect();
                assert_eq!(demo.lines, lines);
            }
        }
    }

    #[test]
    fn selected_columns_are_read_in_the_given_order() {
        let m = parse_spec("R2").unwrap();
        let t = table("x,y,z\n1,2,3\n");
        let cols = ["z".to_string(), "x".to_string()];
        let d = Demonstrations::from_table(&t, &*m, Some(&cols), "demo").unwrap();
        assert_eq!(d.demos[0].points, [3.0, 1.0]);
    }

    #[test]
    fn bad_fields_are_named_by_line_and_column() {
        let m = parse_spec("R1*R2").unwrap();
        let t = table("t,x,y\n0,1,2\n1,oops,2\n");
        let err = Demonstrations::from_table(&t, &*m, None, "demo").unwrap_err();
        assert_eq!(
            err.to_string(),
            "demo.csv:3:2: `oops` in column `x` is not a finite number"
        );
        let t = table("t,x,y\n0,1,NaN\n");
        let err = Demonstrations::from_table(&t, &*m, None, "demo").unwrap_err();
        assert!(err.to_string().starts_with("demo.csv:2:3:"), "{err}");
    }

    #[test]
    fn a_non_unit_quaternion_names_its_line_and_residual() {
        let m = parse_spec("R1*Quat").unwrap();
        let t = table("t,qw,qx,qy,qz\n0,1,0,0,0\n1,0.9,0,0,0\n");
        let msg = Demonstrations::from_table(&t, &*m, None, "demo")
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("demo.csv:3: columns"), "{msg}");
        assert!(msg.contains("qw(2)") && msg.contains("Quat"), "{msg}");
        assert!(
            msg.contains("|x| - 1 | = 9.99"),
            "the residual | |q| − 1 | = 0.1 is named: {msg}"
        );
    }

    #[test]
    fn missing_columns_and_wrong_widths_are_refused() {
        let m = parse_spec("R1*R2").unwrap();
        let t = table("t,x\n0,1\n");
        let msg = Demonstrations::from_table(&t, &*m, None, "demo")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("3 coordinates per point but 2 columns"),
            "{msg}"
        );
        let cols = ["t".to_string(), "x".to_string(), "w".to_string()];
        let msg = Demonstrations::from_table(&t, &*m, Some(&cols), "demo")
            .unwrap_err()
            .to_string();
        assert_eq!(msg, "demo.csv:1: no column `w` in the header (t,x)");
        let msg = Table::from_reader(PathBuf::from("e.csv"), "t,x\n1,2,3\n".as_bytes())
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("e.csv:"), "{msg}");
    }
}
