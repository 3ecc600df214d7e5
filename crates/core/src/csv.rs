//! CSV text with a header row, read into columns of finite numbers: the one reader behind sampled
//! trajectories ([`crate::sampled_trajectory`]) and the study's flight logs
//! (`shareguard_study::flight_log`). Text in, numbers out: the caller reads the file. And the one
//! writer of numeric columns ([`columns_text`]), for references and logs the front ends write.
//!
//! The rules: a leading byte-order mark, blank lines, spaces around fields and a trailing `\r`
//! (CRLF files) are ignored; a field may be quoted, `"…"`, with `""` for a quote inside; the
//! header names every column once; every value read is a finite number; the first column read is
//! a time that strictly increases; at most [`MAX_SIGNAL_SAMPLES`] rows are read (checked before
//! each row is stored). Lines and fields are 1-based.

use crate::limits::MAX_SIGNAL_SAMPLES;
use crate::text::{number, quote, MAX_QUOTED_CHARS};

/// Why CSV text could not be read; `line` is the 1-based line, `field` the 1-based field of it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CsvError {
    #[error("no header row")]
    Empty,
    #[error("column `{}` is missing (header has: {})", quote(.missing), quote(.header))]
    MissingColumn { missing: String, header: String },
    #[error("line {line}, field {field}: column `{}` appears twice in the header", quote(.column))]
    DuplicateColumn {
        line: usize,
        field: usize,
        column: String,
    },
    #[error("line {line}: expected {expected} fields, found {found}")]
    FieldCount {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line}, field {field} (column `{}`): `{}` is not a finite number", quote(.column), quote(.value))]
    NotANumber {
        line: usize,
        field: usize,
        column: String,
        value: String,
    },
    #[error("line {line}: more than {limit} rows (the limit of one signal)")]
    TooManyRows { line: usize, limit: usize },
    #[error("line {line}, field {field}: time {} s does not increase (previous {} s)", number(*.time), number(*.previous))]
    NotMonotonic {
        line: usize,
        field: usize,
        time: f64,
        previous: f64,
    },
}

/// The columns read: `columns[i]` is the i-th name asked for, `fields[i]` its 1-based field in
/// the header, `lines[k]` the line of row k.
#[derive(Clone, Debug, PartialEq)]
pub struct Columns {
    pub columns: Vec<Vec<f64>>,
    pub fields: Vec<usize>,
    pub lines: Vec<usize>,
}

/// One CSV field: trimmed, and unquoted when written `"…"` (with `""` for a quote inside).
pub fn field(raw: &str) -> std::borrow::Cow<'_, str> {
    let trimmed = raw.trim();
    match trimmed
        .strip_prefix('"')
        .and_then(|rest| rest.strip_suffix('"'))
    {
        Some(inner) if inner.contains("\"\"") => inner.replace("\"\"", "\"").into(),
        Some(inner) => inner.into(),
        None => trimmed.into(),
    }
}

/// The non-blank lines of `text` with their 1-based numbers, the byte-order mark removed.
fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
}

/// The header row: its line and its column names (unquoted), each name once.
pub fn header(text: &str) -> Result<(usize, Vec<String>), CsvError> {
    let (line, row) = lines(text).next().ok_or(CsvError::Empty)?;
    let names: Vec<String> = row.split(',').map(|f| field(f).into_owned()).collect();
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(CsvError::DuplicateColumn {
                line,
                field: i + 1,
                column: name.clone(),
            });
        }
    }
    Ok((line, names))
}

/// Reads the columns `names` (the first one a time that must increase) of CSV text with a header
/// row, by the rules of the module. Fewer than two rows are not refused here: the caller says
/// what it needs.
pub fn read_columns(text: &str, names: &[&str]) -> Result<Columns, CsvError> {
    let (header_line, header) = header(text)?;
    let index: Vec<usize> = names
        .iter()
        .map(|name| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| CsvError::MissingColumn {
                    missing: name.to_string(),
                    header: header
                        .join(", ")
                        .chars()
                        .take(MAX_QUOTED_CHARS + 1)
                        .collect(),
                })
        })
        .collect::<Result<_, _>>()?;
    let mut columns = vec![Vec::new(); names.len()];
    let mut line_numbers = Vec::new();
    for (line, row) in lines(text).skip_while(|(l, _)| *l <= header_line) {
        if line_numbers.len() == MAX_SIGNAL_SAMPLES {
            return Err(CsvError::TooManyRows {
                line,
                limit: MAX_SIGNAL_SAMPLES,
            });
        }
        let fields: Vec<&str> = row.split(',').collect();
        if fields.len() != header.len() {
            return Err(CsvError::FieldCount {
                line,
                expected: header.len(),
                found: fields.len(),
            });
        }
        for ((column, &i), name) in columns.iter_mut().zip(&index).zip(names) {
            let text = field(fields[i]);
            let value = text
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| CsvError::NotANumber {
                    line,
                    field: i + 1,
                    column: name.to_string(),
                    value: text.chars().take(MAX_QUOTED_CHARS + 1).collect(),
                })?;
            column.push(value);
        }
        if let Some(time) = columns.first() {
            if time.len() >= 2 && time[time.len() - 1] <= time[time.len() - 2] {
                return Err(CsvError::NotMonotonic {
                    line,
                    field: index[0] + 1,
                    time: time[time.len() - 1],
                    previous: time[time.len() - 2],
                });
            }
        }
        line_numbers.push(line);
    }
    Ok(Columns {
        columns,
        fields: index.iter().map(|i| i + 1).collect(),
        lines: line_numbers,
    })
}

/// `columns` (each as long as the first) as CSV text under `header`: one row per sample, each
/// value in Rust's shortest round-trip form, so [`read_columns`] gives back the same numbers.
pub fn columns_text<S: AsRef<str>>(header: &[S], columns: &[&[f64]]) -> String {
    use std::fmt::Write as _;
    let rows = columns.first().map_or(0, |c| c.len());
    let mut text = String::with_capacity((rows + 1) * 24 * columns.len().max(1));
    let names: Vec<&str> = header.iter().map(AsRef::as_ref).collect();
    text.push_str(&names.join(","));
    text.push('\n');
    for k in 0..rows {
        for (i, column) in columns.iter().enumerate() {
            if i > 0 {
                text.push(',');
            }
            let _ = write!(text, "{}", column[k]);
        }
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_quoted_crlf_text_with_a_byte_order_mark() {
        let text = "\u{feff}\"t\", \"x\"\r\n0,1\r\n\r\n0.5,\"2\"\r\n";
        let read = read_columns(text, &["t", "x"]).unwrap();
        assert_eq!(read.columns, vec![vec![0.0, 0.5], vec![1.0, 2.0]]);
        assert_eq!(read.lines, vec![2, 4]);
        assert_eq!(read.fields, vec![1, 2]);
    }

    #[test]
    fn errors_name_the_line_and_field() {
        assert_eq!(read_columns("", &["t"]), Err(CsvError::Empty));
        assert!(matches!(
            read_columns("t,x,t\n", &["t"]),
            Err(CsvError::DuplicateColumn {
                line: 1,
                field: 3,
                ..
            })
        ));
        assert!(matches!(
            read_columns("t,x\n0,1\n1,nan\n", &["t", "x"]),
            Err(CsvError::NotANumber {
                line: 3,
                field: 2,
                ..
            })
        ));
        assert!(matches!(
            read_columns("x,t\n0,1\n1,1\n", &["t", "x"]),
            Err(CsvError::NotMonotonic {
                line: 3,
                field: 2,
                ..
            })
        ));
        assert!(matches!(
            read_columns("t,x\n0,1,2\n", &["t", "x"]),
            Err(CsvError::FieldCount { line: 2, .. })
        ));
        assert!(matches!(
            read_columns("t\n0\n", &["t", "x"]),
            Err(CsvError::MissingColumn { .. })
        ));
    }

    #[test]
    fn written_columns_read_back_to_the_same_numbers() {
        let time = [0.0, 0.1, 0.2];
        let values = [1.0 / 3.0, -2.5e-300, 7.0];
        let text = columns_text(&["t", "y"], &[&time, &values]);
        assert!(text.starts_with("t,y\n"));
        let read = read_columns(&text, &["t", "y"]).unwrap();
        assert_eq!(read.columns[0], time);
        assert_eq!(read.columns[1], values);
    }
}
