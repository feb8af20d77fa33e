//! Line-by-line parsing of a CSV stream (stdin, a file being written, a TCP
//! client): the header fixes the columns, then each line is parsed on its own so
//! that a bad line is reported and skipped while the stream goes on.
//!
//! Streams are plain comma-separated values without quoting (what loggers write);
//! a quoted field is reported as a bad line. Parsing reuses its buffers: no
//! allocation per line.

use super::csv_reader::parse_finite;
use super::SeriesError;

/// A parsed stream row, borrowing the parser's buffers.
#[derive(Debug, Clone, Copy)]
pub struct StreamRow<'a> {
    /// Time stamp (s).
    pub time: f64,
    /// Skill label (empty if the stream has no skill column).
    pub skill: &'a str,
    /// Values of the selected columns, in the requested order.
    pub values: &'a [f64],
}

/// Parser bound to one stream's header.
#[derive(Debug, Clone)]
pub struct StreamParser {
    n_fields: usize,
    time_idx: usize,
    skill_idx: Option<usize>,
    col_idx: Vec<usize>,
    col_names: Vec<String>,
    values: Vec<f64>,
    skill: String,
    last_time: Option<f64>,
}

impl StreamParser {
    /// Bind to a header line; every requested column must be present.
    pub fn from_header(
        header: &str,
        columns: &[String],
        time_column: &str,
        skill_column: Option<&str>,
    ) -> Result<Self, SeriesError> {
        let names: Vec<&str> = header
            .trim_end_matches(['\r', '\n'])
            .split(',')
            .map(str::trim)
            .collect();
        let find = |c: &str| {
            names
                .iter()
                .position(|h| *h == c)
                .ok_or_else(|| SeriesError::MissingColumn {
                    column: c.to_string(),
                    available: names.join(","),
                })
        };
        Ok(Self {
            n_fields: names.len(),
            time_idx: find(time_column)?,
            skill_idx: skill_column.map(find).transpose()?,
            col_idx: columns.iter().map(|c| find(c)).collect::<Result<_, _>>()?,
            col_names: columns.to_vec(),
            values: vec![0.0; columns.len()],
            skill: String::new(),
            last_time: None,
        })
    }

    /// Parse one data line. On error nothing of the parser's state changes.
    pub fn parse(&mut self, line: &str) -> Result<StreamRow<'_>, SeriesError> {
        let line = line.trim_end_matches(['\r', '\n']);
        if line.contains('"') {
            return Err(SeriesError::Quoted);
        }
        let n = line.split(',').count();
        if n != self.n_fields {
            return Err(SeriesError::FieldCount {
                found: n,
                expected: self.n_fields,
            });
        }
        let field_error = |field: String| {
            move |e| SeriesError::Field {
                field,
                source: Box::new(e),
            }
        };
        let mut time = f64::NAN;
        let mut skill_range = (0, 0);
        let mut offset = 0;
        for (i, field) in line.split(',').enumerate() {
            if i == self.time_idx {
                time = parse_finite(field).map_err(field_error("time".into()))?;
            }
            if Some(i) == self.skill_idx {
                skill_range = (offset, offset + field.len());
            }
            if let Some(k) = self.col_idx.iter().position(|&c| c == i) {
                // A column may be requested twice; fill every slot that maps here.
                let v = parse_finite(field)
                    .map_err(field_error(format!("column `{}`", self.col_names[k])))?;
                for (slot, &c) in self.col_idx.iter().enumerate() {
                    if c == i {
                        self.values[slot] = v;
                    }
                }
            }
            offset += field.len() + 1;
        }
        if let Some(prev) = self.last_time {
            if time <= prev {
                return Err(SeriesError::TimeNotIncreasing { time, prev });
            }
        }
        self.last_time = Some(time);
        self.skill.clear();
        self.skill
            .push_str(line[skill_range.0..skill_range.1].trim());
        Ok(StreamRow {
            time,
            skill: &self.skill,
            values: &self.values,
        })
    }
}
