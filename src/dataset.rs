//! Sampled single-input single-output records: the first artifact of the
//! pipeline, whether simulated by [`crate::plant`] or measured on a bench.
//!
//! A [`Dataset`] holds the input `u` (PWM duty, dimensionless, in [−1, 1] for
//! the spool valve) and the output `y` (spool position, mm for the spool
//! valve) at a uniform sample time `ts` (s). The CSV form has the header
//! `t,u,y` (extra columns are ignored, column order is free); `t` must be
//! uniform to a relative tolerance of [`TIME_GRID_TOLERANCE`] of `ts`.
//! A column name may carry its unit in brackets, `t[s],u[V],y[degC]`
//! ([`Dataset::header_units`]); the run's units are the config's
//! `u_unit`/`y_unit`, which such annotations must agree with.

use std::io::{Read, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

/// How far (as a fraction of the sample time) a time stamp may stray from the
/// uniform grid `t0 + k·ts` before the file is rejected. Loggers that write
/// times with 6 significant digits stay well inside this.
pub const TIME_GRID_TOLERANCE: f64 = 1e-3;

/// Most samples of one record, measured or simulated: 100 000 samples are
/// 1000 s at the spool valve's 100 Hz, and identification's ARX search and
/// Box–Jenkins minimization cost grows with the record (a record at the
/// limit takes minutes, not hours). Decimate longer records first.
pub const MAX_SAMPLES: usize = 100_000;

/// Largest CSV file read (64 MiB: a record at [`MAX_SAMPLES`] with a dozen
/// columns of full-precision numbers is about 30 MB).
pub const MAX_CSV_BYTES: u64 = 64 << 20;

/// Largest magnitude of a sample. Identification forms sums of products
/// of samples up to the fourth power (normal equations, the Gauss–Newton
/// Hessian, covariances) over up to [`MAX_SAMPLES`] samples: (1e30)⁴ · 1e5
/// stays far below the f64 range, and no physical record in sensible units
/// comes near it (a larger value is a unit mistake or a corrupt file).
pub const MAX_ABS_VALUE: f64 = 1e30;

/// Longest excerpt of a field quoted in an error message (characters).
const MAX_QUOTED: usize = 40;

/// `text`, cut to [`MAX_QUOTED`] characters with `…` if longer.
fn excerpt(text: &str) -> String {
    match text.char_indices().nth(MAX_QUOTED) {
        Some((cut, _)) => format!("{}… ({} bytes)", &text[..cut], text.len()),
        None => text.to_string(),
    }
}

/// A reader that fails once more than `limit` bytes have been read.
struct Limited<R> {
    inner: R,
    left: u64,
}

impl<R: Read> Read for Limited<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        // One byte beyond the limit tells a file at the limit from a longer one.
        let room = usize::try_from(self.left.saturating_add(1)).unwrap_or(usize::MAX);
        let len = buf.len().min(room);
        let n = self.inner.read(&mut buf[..len])?;
        if n as u64 > self.left {
            return Err(std::io::Error::other(format!(
                "the file is larger than {} MiB, the limit (a record holds at most {MAX_SAMPLES} samples)",
                MAX_CSV_BYTES >> 20
            )));
        }
        self.left -= n as u64;
        Ok(n)
    }
}

/// Longest unit text (`u_unit`, `y_unit`, a header annotation).
pub const MAX_UNIT_LENGTH: usize = 16;

/// Whether `unit` can be written into every output: labels, the ST
/// header and comments (printable ASCII that no ST compiler misreads, no
/// comment delimiter `(*`/`*)`, no CSV or annotation delimiter). A reason
/// if not.
pub fn check_unit(unit: &str) -> Result<(), String> {
    if unit.is_empty() || unit.len() > MAX_UNIT_LENGTH {
        return Err(format!(
            "`{}` must be 1 to {MAX_UNIT_LENGTH} characters",
            excerpt(unit)
        ));
    }
    if let Some(c) = unit
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || "/^.%_-".contains(*c)))
    {
        return Err(format!(
            "`{}` holds `{c}`; a unit is written of ASCII letters, digits and / ^ . % _ - \
             (it goes into ST comments: write degC for °C, um for µm, m/s^2)",
            excerpt(unit)
        ));
    }
    Ok(())
}

/// The units of u and y, for every label that shows a value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Units {
    /// Unit of u; empty when not known.
    pub u: String,
    /// Unit of y; empty when not known.
    pub y: String,
}

/// ` V` after a value in `unit`; nothing for no unit or the
/// dimensionless "1".
pub fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() || unit == "1" {
        String::new()
    } else {
        format!(" {unit}")
    }
}

impl Units {
    /// The units a data set carries.
    pub fn of(data: &Dataset) -> Units {
        Units {
            u: data.u_unit.clone(),
            y: data.y_unit.clone(),
        }
    }

    /// `quantity (unit)`, or `quantity` when the unit is not known.
    pub fn label(quantity: &str, unit: &str) -> String {
        if unit.is_empty() {
            quantity.to_string()
        } else {
            format!("{quantity} ({unit})")
        }
    }

    /// ` unit` to follow a value, or nothing when the unit is not known.
    pub fn suffix(unit: &str) -> String {
        if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        }
    }

    /// The unit of a gain from `from` to `to`: `V per degC`, `degC per
    /// unit u` for a dimensionless input; `None` when a unit is not known.
    pub fn per(to: &str, from: &str, from_name: &str) -> Option<String> {
        if to.is_empty() || from.is_empty() {
            return None;
        }
        Some(if from == "1" {
            format!("{to} per unit {from_name}")
        } else if to == "1" {
            format!(
                "unit {} per {from}",
                if from_name == "u" { "y" } else { "u" }
            )
        } else {
            format!("{to} per {from}")
        })
    }
}

/// A uniformly sampled input/output record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    /// Sample time in seconds.
    pub ts: f64,
    /// Time of the first sample in seconds.
    pub t0: f64,
    /// Input samples (for the spool valve: PWM duty, −1..1).
    pub u: Vec<f64>,
    /// Output samples (for the spool valve: spool position in mm).
    pub y: Vec<f64>,
    /// Unit of `u`, for reports ("1" on the embedded valve; for measured
    /// data the config's `u_unit`, empty if it gives none).
    pub u_unit: String,
    /// Unit of `y`, for reports ("mm" on the embedded valve).
    pub y_unit: String,
    /// The units the CSV header annotates (`u[V]`), `None` where a column
    /// has no annotation; not part of the serialized record.
    #[serde(skip)]
    pub header_units: HeaderUnits,
}

/// The units written in a CSV header (`t[s],u[V],y[degC]`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct HeaderUnits {
    pub t: Option<String>,
    pub u: Option<String>,
    pub y: Option<String>,
}

/// What is wrong with a data set or its CSV file.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{source_name}: cannot read: {message}")]
    Io {
        source_name: String,
        message: String,
    },
    #[error("{source_name}: the header has no column `{column}` (expected the columns t,u,y)")]
    MissingColumn {
        source_name: String,
        column: &'static str,
    },
    #[error("{source_name}, line {line}: column `{column}`: {message}")]
    BadValue {
        source_name: String,
        line: u64,
        column: &'static str,
        message: String,
    },
    #[error(
        "{source_name}, line {line}: time {t} s is off the uniform grid (expected {expected} s for sample time {ts} s)"
    )]
    NonUniformTime {
        source_name: String,
        line: u64,
        t: f64,
        expected: f64,
        ts: f64,
    },
    #[error("{source_name}: time must increase; line {line} has t = {t} s after {previous} s")]
    TimeNotIncreasing {
        source_name: String,
        line: u64,
        t: f64,
        previous: f64,
    },
    #[error(
        "{source_name}, line {line}: more than {limit} rows; a record holds at most {limit} samples (decimate the data)"
    )]
    TooLong {
        source_name: String,
        line: u64,
        limit: usize,
    },
    #[error(
        "{source_name}, line {line}: time steps by {step} s from the previous row where the sample time is {ts} s ({missing} missing row(s)?)"
    )]
    TimeGap {
        source_name: String,
        line: u64,
        step: f64,
        ts: f64,
        missing: f64,
    },
    #[error("{source_name}: {count} samples; at least {minimum} are needed")]
    TooShort {
        source_name: String,
        count: usize,
        minimum: usize,
    },
    #[error("data set: u has {u} samples but y has {y}")]
    LengthMismatch { u: usize, y: usize },
    #[error("data set: sample time must be finite and positive, got {ts}")]
    BadSampleTime { ts: f64 },
    #[error("data set: sample {index} of `{signal}` is not finite ({value})")]
    NotFinite {
        signal: &'static str,
        index: usize,
        value: f64,
    },
    #[error(
        "data set: sample {index} of `{signal}` is {value:e}, beyond ±{MAX_ABS_VALUE:e} (a unit mistake or a corrupt file; rescale the column)"
    )]
    OutOfRange {
        signal: &'static str,
        index: usize,
        value: f64,
    },
    #[error("data set: {count} samples; a record holds at most {MAX_SAMPLES} (decimate the data)")]
    TooManySamples { count: usize },
}

impl Dataset {
    /// Builds a data set, checking that the signals have equal length, finite
    /// values and a finite positive sample time.
    pub fn new(ts: f64, u: Vec<f64>, y: Vec<f64>) -> Result<Self, DatasetError> {
        let data = Dataset {
            ts,
            t0: 0.0,
            u,
            y,
            u_unit: "1".to_string(),
            y_unit: "mm".to_string(),
            header_units: HeaderUnits::default(),
        };
        data.validate()?;
        Ok(data)
    }

    /// Checks the invariants that [`Dataset::new`] establishes; call it after
    /// building a `Dataset` by hand or deserializing one.
    pub fn validate(&self) -> Result<(), DatasetError> {
        if !(self.ts.is_finite() && self.ts > 0.0) {
            return Err(DatasetError::BadSampleTime { ts: self.ts });
        }
        if self.u.len() != self.y.len() {
            return Err(DatasetError::LengthMismatch {
                u: self.u.len(),
                y: self.y.len(),
            });
        }
        if self.u.len() > MAX_SAMPLES {
            return Err(DatasetError::TooManySamples {
                count: self.u.len(),
            });
        }
        for (signal, values) in [("u", &self.u), ("y", &self.y)] {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(DatasetError::NotFinite {
                    signal,
                    index,
                    value,
                });
            }
            if let Some((index, &value)) = values
                .iter()
                .enumerate()
                .find(|(_, v)| v.abs() > MAX_ABS_VALUE)
            {
                return Err(DatasetError::OutOfRange {
                    signal,
                    index,
                    value,
                });
            }
        }
        Ok(())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.u.len()
    }

    /// True when the data set holds no samples.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }

    /// Time stamp of sample `k`.
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.ts
    }

    /// Writes the CSV form (`t,u,y`, full round-trip precision).
    pub fn write_csv<W: Write>(&self, writer: W) -> Result<(), DatasetError> {
        let io = |e: csv::Error| DatasetError::Io {
            source_name: "CSV output".to_string(),
            message: e.to_string(),
        };
        let mut w = csv::Writer::from_writer(writer);
        w.write_record(["t", "u", "y"]).map_err(io)?;
        for k in 0..self.len() {
            // `{}` on f64 prints the shortest string that parses back to the
            // same value, so the file round-trips bit for bit.
            w.write_record([
                format!("{}", self.time(k)),
                format!("{}", self.u[k]),
                format!("{}", self.y[k]),
            ])
            .map_err(io)?;
        }
        w.flush().map_err(|e| DatasetError::Io {
            source_name: "CSV output".to_string(),
            message: e.to_string(),
        })
    }

    /// Reads a CSV file with the columns `t`, `u`, `y` (any order, extra
    /// columns ignored). `source_name` names the file in error messages.
    pub fn read_csv<R: Read>(reader: R, source_name: &str) -> Result<Self, DatasetError> {
        let name = || source_name.to_string();
        let reader = Limited {
            inner: reader,
            left: MAX_CSV_BYTES,
        };
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(reader);
        let headers = r
            .headers()
            .map_err(|e| DatasetError::Io {
                source_name: name(),
                message: e.to_string(),
            })?
            .clone();
        // `u[V]` is column `u` in V (a space before the bracket allowed).
        let split = |h: &str| -> (String, Option<String>) {
            match (h.find('['), h.strip_suffix(']')) {
                (Some(open), Some(inner)) => (
                    h[..open].trim().to_string(),
                    Some(inner[open + 1..].trim().to_string()),
                ),
                _ => (h.to_string(), None),
            }
        };
        let columns: Vec<(String, Option<String>)> = headers.iter().map(split).collect();
        let column = |label: &'static str| -> Result<(usize, Option<String>), DatasetError> {
            let index = columns
                .iter()
                .position(|(h, _)| h.eq_ignore_ascii_case(label))
                .ok_or(DatasetError::MissingColumn {
                    source_name: name(),
                    column: label,
                })?;
            let unit = columns[index].1.clone();
            if let Some(unit) = &unit {
                check_unit(unit).map_err(|message| DatasetError::BadValue {
                    source_name: name(),
                    line: 1,
                    column: label,
                    message: format!("the unit in the header: {message}"),
                })?;
            }
            Ok((index, unit))
        };
        let ((it, t_unit), (iu, u_unit), (iy, y_unit)) = (column("t")?, column("u")?, column("y")?);
        if let Some(unit) = t_unit.as_deref().filter(|u| *u != "s") {
            return Err(DatasetError::BadValue {
                source_name: name(),
                line: 1,
                column: "t",
                message: format!("time in `{unit}`; t is in seconds (`t` or `t[s]`)"),
            });
        }

        let mut t = Vec::new();
        let mut u = Vec::new();
        let mut y = Vec::new();
        let mut lines = Vec::new();
        for record in r.records() {
            let record = record.map_err(|e| DatasetError::Io {
                source_name: name(),
                message: e.to_string(),
            })?;
            let line = record.position().map_or(0, |p| p.line());
            if t.len() == MAX_SAMPLES {
                return Err(DatasetError::TooLong {
                    source_name: name(),
                    line,
                    limit: MAX_SAMPLES,
                });
            }
            let field = |index: usize, label: &'static str| -> Result<f64, DatasetError> {
                let text = record.get(index).ok_or_else(|| DatasetError::BadValue {
                    source_name: name(),
                    line,
                    column: label,
                    message: "missing value".to_string(),
                })?;
                let value: f64 = text.parse().map_err(|_| DatasetError::BadValue {
                    source_name: name(),
                    line,
                    column: label,
                    message: format!("`{}` is not a number", excerpt(text)),
                })?;
                if !value.is_finite() {
                    return Err(DatasetError::BadValue {
                        source_name: name(),
                        line,
                        column: label,
                        message: format!("`{}` is not a finite number", excerpt(text)),
                    });
                }
                if value.abs() > MAX_ABS_VALUE {
                    return Err(DatasetError::BadValue {
                        source_name: name(),
                        line,
                        column: label,
                        message: format!(
                            "{value:e} is beyond ±{MAX_ABS_VALUE:e} (a unit mistake or a corrupt file; rescale the column)"
                        ),
                    });
                }
                Ok(value)
            };
            t.push(field(it, "t")?);
            u.push(field(iu, "u")?);
            y.push(field(iy, "y")?);
            lines.push(line);
        }
        if t.len() < 2 {
            return Err(DatasetError::TooShort {
                source_name: name(),
                count: t.len(),
                minimum: 2,
            });
        }
        for k in 1..t.len() {
            if t[k] <= t[k - 1] {
                return Err(DatasetError::TimeNotIncreasing {
                    source_name: name(),
                    line: lines[k],
                    t: t[k],
                    previous: t[k - 1],
                });
            }
        }
        // Missing rows show as one step of a whole multiple of the median
        // step: reported where they are (the grid check below would report
        // the drift they cause a few rows in).
        let n = t.len();
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let typical = steps[steps.len() / 2];
        for k in 1..n {
            let step = t[k] - t[k - 1];
            let multiple = (step / typical).round();
            if multiple >= 2.0 && (step - multiple * typical).abs() <= 0.01 * typical {
                return Err(DatasetError::TimeGap {
                    source_name: name(),
                    line: lines[k],
                    step,
                    ts: typical,
                    missing: multiple - 1.0,
                });
            }
        }
        // The sample time is estimated from the whole span, so that rounding
        // in individual stamps does not bias it.
        let ts = (t[n - 1] - t[0]) / (n - 1) as f64;
        for k in 0..n {
            let expected = t[0] + k as f64 * ts;
            if (t[k] - expected).abs() > TIME_GRID_TOLERANCE * ts {
                return Err(DatasetError::NonUniformTime {
                    source_name: name(),
                    line: lines[k],
                    t: t[k],
                    expected,
                    ts,
                });
            }
        }
        let data = Dataset {
            ts,
            t0: t[0],
            u,
            y,
            u_unit: u_unit.clone().unwrap_or_default(),
            y_unit: y_unit.clone().unwrap_or_default(),
            header_units: HeaderUnits {
                t: t_unit,
                u: u_unit,
                y: y_unit,
            },
        };
        data.validate()?;
        Ok(data)
    }

    /// Reads a CSV file from disk; errors name the file.
    pub fn read_csv_file(path: &Path) -> Result<Self, DatasetError> {
        let file = std::fs::File::open(path).map_err(|e| DatasetError::Io {
            source_name: path.display().to_string(),
            message: e.to_string(),
        })?;
        if let Ok(meta) = file.metadata()
            && meta.is_file()
            && meta.len() > MAX_CSV_BYTES
        {
            return Err(DatasetError::Io {
                source_name: path.display().to_string(),
                message: format!(
                    "{} MiB is larger than {} MiB, the limit (a record holds at most {MAX_SAMPLES} samples)",
                    meta.len() >> 20,
                    MAX_CSV_BYTES >> 20
                ),
            });
        }
        Self::read_csv(std::io::BufReader::new(file), &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Dataset, DatasetError> {
        Dataset::read_csv(text.as_bytes(), "test.csv")
    }

    #[test]
    fn csv_round_trip_is_bit_exact() {
        let u: Vec<f64> = (0..50).map(|k| (k as f64 * 0.37).sin()).collect();
        let y: Vec<f64> = (0..50).map(|k| 1e-7 * k as f64 - 3.0 / 7.0).collect();
        let data = Dataset::new(0.01, u, y).unwrap();
        let mut buffer = Vec::new();
        data.write_csv(&mut buffer).unwrap();
        let back = parse(std::str::from_utf8(&buffer).unwrap()).unwrap();
        assert_eq!(back.u, data.u);
        assert_eq!(back.y, data.y);
        assert!((back.ts - 0.01).abs() < 1e-15);
    }

    #[test]
    fn columns_may_come_in_any_order_with_extras() {
        let data = parse("y,extra,t,u\n1.0,x,0.0,0.5\n2.0,y,0.01,0.25\n3.0,z,0.02,0.0\n").unwrap();
        assert_eq!(data.u, vec![0.5, 0.25, 0.0]);
        assert_eq!(data.y, vec![1.0, 2.0, 3.0]);
    }

    #[test]
    fn header_annotations_give_the_units() {
        let data = parse("t [s],u[V],y [degC]\n0,1,2\n0.01,2,3\n").unwrap();
        assert_eq!((data.u_unit.as_str(), data.y_unit.as_str()), ("V", "degC"));
        assert_eq!(data.header_units.u.as_deref(), Some("V"));
        assert_eq!(data.u, vec![1.0, 2.0]);
        let plain = parse("t,u,y\n0,1,2\n0.01,2,3\n").unwrap();
        assert_eq!(plain.header_units, HeaderUnits::default());
        assert!(plain.u_unit.is_empty() && plain.y_unit.is_empty());
        let err = parse("t[ms],u,y\n0,1,2\n10,2,3\n").unwrap_err();
        assert!(err.to_string().contains("seconds"), "{err}");
        let err = parse("t,u[°C],y\n0,1,2\n0.01,2,3\n").unwrap_err();
        assert!(
            err.to_string().contains("line 1") && err.to_string().contains("degC"),
            "{err}"
        );
    }

    #[test]
    fn units_are_checked_and_labelled() {
        assert!(check_unit("m/s^2").is_ok());
        assert!(check_unit("").is_err());
        assert!(check_unit("(*").is_err());
        assert!(check_unit("µm").is_err());
        assert!(check_unit(&"m".repeat(MAX_UNIT_LENGTH + 1)).is_err());
        assert_eq!(Units::label("y", "V"), "y (V)");
        assert_eq!(Units::label("y", ""), "y");
        assert_eq!(
            Units::per("mm", "1", "duty").as_deref(),
            Some("mm per unit duty")
        );
        assert_eq!(Units::per("V", "degC", "y").as_deref(), Some("V per degC"));
        assert_eq!(Units::per("V", "", "u"), None);
    }

    #[test]
    fn missing_column_is_named() {
        let err = parse("t,u\n0,1\n0.01,2\n").unwrap_err();
        assert!(err.to_string().contains("`y`"), "{err}");
    }

    #[test]
    fn nan_is_reported_with_its_line() {
        let err = parse("t,u,y\n0,0,0\n0.01,NaN,1\n0.02,0,2\n").unwrap_err();
        match err {
            DatasetError::BadValue { line, column, .. } => {
                assert_eq!(line, 3);
                assert_eq!(column, "u");
            }
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn text_in_a_number_column_is_reported() {
        let err = parse("t,u,y\n0,0,0\n0.01,0,abc\n").unwrap_err();
        assert!(err.to_string().contains("line 3"), "{err}");
        assert!(err.to_string().contains("abc"), "{err}");
    }

    #[test]
    fn non_uniform_time_is_reported_with_its_line() {
        let err = parse("t,u,y\n0,0,0\n0.01,0,0\n0.025,0,0\n0.03,0,0\n").unwrap_err();
        match err {
            DatasetError::NonUniformTime { line, .. } => assert_eq!(line, 4),
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn decreasing_time_is_reported() {
        let err = parse("t,u,y\n0,0,0\n0.02,0,0\n0.01,0,0\n").unwrap_err();
        assert!(
            matches!(err, DatasetError::TimeNotIncreasing { line: 4, .. }),
            "{err}"
        );
    }

    #[test]
    fn a_single_row_is_too_short() {
        assert!(matches!(
            parse("t,u,y\n0,0,0\n"),
            Err(DatasetError::TooShort { .. })
        ));
    }

    /// One dropped row of a long record is reported where it is dropped
    /// (the grid check alone found the drift it causes a few rows in).
    #[test]
    fn a_missing_row_is_reported_at_its_line() {
        let rows: String = (0..6000)
            .filter(|&k| k != 3000)
            .map(|k| format!("{},0,0\n", k as f64 * 0.01))
            .collect();
        let err = parse(&format!("t,u,y\n{rows}")).unwrap_err();
        match err {
            // Line 1 is the header, row k is line k + 2; row 3001 follows 2999.
            DatasetError::TimeGap { line, step, ts, .. } => {
                assert_eq!(line, 3002);
                assert!((step - 0.02).abs() < 1e-9 && (ts - 0.01).abs() < 1e-12);
            }
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn a_huge_field_is_quoted_in_part() {
        let field = "x".repeat(1 << 20);
        let err = parse(&format!("t,u,y\n0,0,0\n0.01,{field},0\n")).unwrap_err();
        let text = err.to_string();
        assert!(text.len() < 300, "{} bytes", text.len());
        assert!(
            text.contains("line 3") && text.contains("1048576 bytes"),
            "{text}"
        );
    }

    #[test]
    fn values_beyond_the_range_of_identification_are_rejected() {
        let err = parse("t,u,y\n0,0,0\n0.01,1e200,0\n0.02,0,0\n").unwrap_err();
        assert!(
            matches!(
                err,
                DatasetError::BadValue {
                    line: 3,
                    column: "u",
                    ..
                }
            ),
            "{err}"
        );
        assert!(Dataset::new(0.01, vec![0.0, 2e30], vec![0.0, 0.0]).is_err());
    }

    /// An endless stream (`/dev/zero`, a pipe) stops at the size limit
    /// instead of filling memory; too many rows stop at the row limit.
    #[test]
    fn the_size_and_row_limits_stop_reading() {
        let zeros = std::io::repeat(0).take(MAX_CSV_BYTES + 10);
        let err = Dataset::read_csv(zeros, "zeros").unwrap_err();
        assert!(err.to_string().contains("larger than 64 MiB"), "{err}");
        let rows: String = (0..=MAX_SAMPLES).map(|k| format!("{k},0,0\n")).collect();
        let err = parse(&format!("t,u,y\n{rows}")).unwrap_err();
        assert!(
            matches!(err, DatasetError::TooLong { line, .. } if line == MAX_SAMPLES as u64 + 2),
            "{err}"
        );
    }

    #[test]
    fn new_rejects_bad_input() {
        assert!(Dataset::new(0.0, vec![0.0], vec![0.0]).is_err());
        assert!(Dataset::new(0.01, vec![0.0, 1.0], vec![0.0]).is_err());
        assert!(Dataset::new(0.01, vec![f64::INFINITY], vec![0.0]).is_err());
    }
}
