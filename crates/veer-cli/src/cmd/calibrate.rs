//! `veer calibrate`: fits one IR sensor's curve `v = k / (d + d0) + v0` (veer-io's
//! `InverseModel`) to measured samples and prints the model and its error in metres.
//!
//! The file is CSV with a header naming `distance_m` and `voltage_v` (other columns are
//! ignored, lines starting with `#` are comments), one row per sample: the distance to a
//! flat target along the beam and the ADC voltage read there. docs/ir-calibration.md has
//! the procedure and an example.

use crate::error::{CliError, CliResult};
use std::path::PathBuf;
use veer_io::ir::{self, Curve, Fit, FitError, InverseModel};

/// Arguments of `veer calibrate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// CSV of samples: a header with `distance_m` and `voltage_v`, then one row per sample
    /// (0.05-1.5 m; 10-80 cm for a GP2Y0A21, a few cm apart).
    pub file: PathBuf,
    /// Print JSON (`model` with `k_vm`, `d0_m`, `v0_v`; `rms_error_m`, `max_error_m`,
    /// `samples`) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// One sample and the line of the file it came from.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sample {
    distance_m: f64,
    voltage_v: f64,
    line: u64,
}

/// The columns the file must have.
const COLUMNS: [&str; 2] = ["distance_m", "voltage_v"];

/// Lines of the records of a CSV text, for positions that only move forward: each byte of
/// the text is counted once over the whole file.
struct Lines<'a> {
    text: &'a str,
    /// A byte of the text and its 1-based line.
    byte: usize,
    line: u64,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Lines<'a> {
        Lines {
            text,
            byte: 0,
            line: 1,
        }
    }

    /// The 1-based line of the record that the CSV reader places at byte `byte`. The
    /// reader's own positions point before the blank and comment lines it skipped, so
    /// those are skipped here too.
    fn at(&mut self, byte: u64) -> u64 {
        let bytes = self.text.as_bytes();
        let start = usize::try_from(byte).map_or(bytes.len(), |b| b.min(bytes.len()));
        if start < self.byte {
            (self.byte, self.line) = (0, 1);
        }
        self.line += bytes[self.byte..start]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64;
        self.byte = start;
        let mut line = self.line;
        for content in self.text[start..].lines() {
            if !(content.is_empty() || content.starts_with('#')) {
                break;
            }
            line += 1;
        }
        line
    }
}

/// The header's columns as an error may show them: those that are plain names (letters,
/// digits, `_`), at most eight, each cut to an excerpt; never a line of some other file.
fn shown_columns(header: &csv::StringRecord) -> String {
    let plain =
        |h: &&str| !h.is_empty() && h.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    let names: Vec<String> = header
        .iter()
        .filter(plain)
        .take(8)
        .map(|h| format!("`{}`", veer_input::excerpt(h)))
        .collect();
    let others = header.len() - names.len();
    match (names.is_empty(), others) {
        (true, _) => format!(
            "its {} column{} {} no plain name",
            header.len(),
            if header.len() == 1 { "" } else { "s" },
            if header.len() == 1 { "has" } else { "have" }
        ),
        (false, 0) => format!("it has {}", names.join(", ")),
        (false, n) => format!("it has {} and {n} more", names.join(", ")),
    }
}

/// Reads the samples of a CSV file's `text`; `label` names the file in errors.
fn parse_samples(label: &str, text: &str) -> CliResult<Vec<Sample>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut lines = Lines::new(text);
    let header = reader
        .headers()
        .map_err(|e| csv_error(label, text, &e))?
        .clone();
    let header_line = header.position().map_or(0, |p| lines.at(p.byte()));
    if header.iter().all(str::is_empty) {
        return Err(CliError::input(format!(
            "{label}: no header; the first line must name the columns `distance_m,voltage_v`"
        )));
    }
    let mut index = [0; 2];
    for (slot, name) in index.iter_mut().zip(COLUMNS) {
        let mut found = header.iter().enumerate().filter(|(_, h)| *h == name);
        *slot = match (found.next(), found.next()) {
            (Some((i, _)), None) => i,
            (None, _) => {
                return Err(CliError::input(format!(
                    "{label}:{header_line}: the header has no column `{name}` ({}); it must \
                     name `distance_m` and `voltage_v`",
                    shown_columns(&header)
                )));
            }
            (Some(_), Some(_)) => {
                return Err(CliError::input(format!(
                    "{label}:{header_line}: the header names column `{name}` twice"
                )));
            }
        };
    }
    let mut samples = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(label, text, &e))?;
        let line = record.position().map_or(0, |p| lines.at(p.byte()));
        let mut values = [0.0; 2];
        for ((value, &i), name) in values.iter_mut().zip(&index).zip(COLUMNS) {
            let text = record.get(i).unwrap_or("");
            *value = match text.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                Ok(_) => {
                    return Err(CliError::input(format!(
                        "{label}:{line}: column `{name}`: `{}` is not a finite number",
                        veer_input::excerpt(text)
                    )));
                }
                Err(_) if text.is_empty() => {
                    return Err(CliError::input(format!(
                        "{label}:{line}: column `{name}`: empty"
                    )));
                }
                Err(_) => {
                    return Err(CliError::input(format!(
                        "{label}:{line}: column `{name}`: `{}` is not a number",
                        veer_input::excerpt(text)
                    )));
                }
            };
        }
        samples.push(Sample {
            distance_m: values[0],
            voltage_v: values[1],
            line,
        });
    }
    Ok(samples)
}

/// A CSV reader's error as one line naming the file and the line.
fn csv_error(label: &str, text: &str, e: &csv::Error) -> CliError {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            pos: Some(pos),
            expected_len,
            len,
        } => CliError::input(format!(
            "{label}:{}: {len} fields, but the header has {expected_len}",
            line_at(text, pos.byte())
        )),
        _ => {
            let line = e.position().map(|p| line_at(text, p.byte()));
            let msg = veer_input::scrub(&e.to_string());
            CliError::input(match line {
                Some(l) => format!("{label}:{l}: {msg}"),
                None => format!("{label}: {msg}"),
            })
        }
    }
}

/// The 1-based line of the record that the CSV reader places at byte `byte` of `text`:
/// [`Lines::at`] once (for the one error of a file).
fn line_at(text: &str, byte: u64) -> u64 {
    Lines::new(text).at(byte)
}

/// Sorts the samples by distance (those at one distance keep the file's order), as the
/// fit takes them.
fn sort_samples(samples: &mut [Sample]) {
    samples.sort_by(|a, b| a.distance_m.total_cmp(&b.distance_m));
}

/// Fits the samples, sorted by distance ([`sort_samples`]); a refusal names the line(s) at
/// fault.
fn fit_samples(label: &str, samples: &[Sample]) -> CliResult<Fit> {
    let pairs: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| (s.distance_m, s.voltage_v))
        .collect();
    ir::fit(&pairs).map_err(|e| {
        let at = |i: usize| samples[i];
        CliError::input(match e {
            FitError::TooFewSamples { given } => format!(
                "{label}: {given} sample{}; the fit needs at least {}",
                if given == 1 { "" } else { "s" },
                ir::MIN_SAMPLES
            ),
            FitError::NonFinite { index } => format!(
                "{label}:{}: distance_m and voltage_v must be finite",
                at(index).line
            ),
            FitError::DistanceOutOfRange { index, distance_m } => format!(
                "{label}:{}: column `distance_m`: {distance_m} m is outside \
                 {:.2}-{:.2} m (nearer, the sensor folds back; farther, its voltage barely \
                 changes)",
                at(index).line,
                ir::SAMPLE_DISTANCE_M.0,
                ir::SAMPLE_DISTANCE_M.1
            ),
            FitError::VoltageOutOfRange { index, voltage_v } => format!(
                "{label}:{}: column `voltage_v`: {voltage_v} V is outside {:.1}-{:.1} V (a \
                 GP2Y0A21 outputs 0 to about 3.3 V; millivolts or ADC counts in the column?)",
                at(index).line,
                ir::SAMPLE_VOLTAGE_V.0,
                ir::SAMPLE_VOLTAGE_V.1
            ),
            FitError::NotFalling { index, nearer } => {
                let (far, near) = (at(index), at(nearer));
                format!(
                    "{label}:{}: voltage_v {} V at {} m is not below line {}'s {} V at \
                     {} m, which is at least 20 % nearer; the voltage must fall with distance \
                     (a sample in the fold, below 10 cm? the columns swapped?)",
                    far.line,
                    far.voltage_v,
                    far.distance_m,
                    near.line,
                    near.voltage_v,
                    near.distance_m
                )
            }
            FitError::TooFewDistances { distinct } => format!(
                "{label}: {distinct} distinct distance{}; the fit needs at least 3, 1 mm apart",
                if distinct == 1 { "" } else { "s" }
            ),
            FitError::OffsetAtBound { d0_m } => format!(
                "{label}: no curve fits: the best offset d0 is {d0_m:.4} m, at the end of the \
                 {:.2}-{:.2} m searched (these samples do not follow a GP2Y0A21-like curve)",
                ir::D0_BRACKET_M.0,
                ir::D0_BRACKET_M.1
            ),
            other => format!("{label}: {other}"),
        })
    })
}

/// RMS and largest distance error, m, of `model`'s curve on the samples.
fn errors_of(model: &InverseModel, samples: &[Sample]) -> (f64, f64) {
    let (mut sq, mut max) = (0.0, 0.0_f64);
    for s in samples {
        let e = (model.curve_distance_m(s.voltage_v) - s.distance_m).abs();
        sq += e * e;
        max = max.max(e);
    }
    ((sq / samples.len() as f64).sqrt(), max)
}

/// The text report.
fn text_report(label: &str, samples: &[Sample], fit: &Fit) -> String {
    let m = &fit.model;
    let (lo, hi) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.distance_m), hi.max(s.distance_m))
        });
    let worst = samples[fit.worst_index];
    let (typ_rms, typ_max) = errors_of(&InverseModel::GP2Y0A21_TYPICAL, samples);
    let (near, far) = m.window_m();
    format!(
        "{label}: {n} samples, {lo:.3}-{hi:.3} m\n\
         model: v = {k:.5} V m / (d + {d0:.5} m) + {v0:.5} V, read over {near:.2}-{far:.2} m\n\
         error: rms {rms:.4} m, max {max:.4} m (line {line}: {d} m read as {read:.4} m)\n\
         the datasheet's typical curve on these samples: rms {typ_rms:.4} m, max {typ_max:.4} m\n\
         as Rust: InverseModel {{ k_vm: {k:.6}, d0_m: {d0:.6}, v0_v: {v0:.6}, \
         ..InverseModel::GP2Y0A21_TYPICAL }}",
        n = samples.len(),
        k = m.k_vm,
        d0 = m.d0_m,
        v0 = m.v0_v,
        rms = fit.rms_error_m,
        max = fit.max_error_m,
        line = worst.line,
        d = worst.distance_m,
        read = m.curve_distance_m(worst.voltage_v),
    )
}

/// The JSON report: exactly `model` (`k_vm`, `d0_m`, `v0_v`), `rms_error_m`, `max_error_m`
/// and `samples` (how many).
fn json_report(samples: &[Sample], fit: &Fit) -> serde_json::Value {
    serde_json::json!({
        "model": {
            "k_vm": fit.model.k_vm,
            "d0_m": fit.model.d0_m,
            "v0_v": fit.model.v0_v,
        },
        "rms_error_m": fit.rms_error_m,
        "max_error_m": fit.max_error_m,
        "samples": samples.len(),
    })
}

/// Runs `veer calibrate`.
pub fn run(args: &Args) -> CliResult {
    let label = args.file.display().to_string();
    let text = veer_input::read_text(&args.file, veer_input::limit::CALIBRATION_BYTES)
        .map_err(|e| CliError::input(e.to_string()))?;
    let mut samples = parse_samples(&label, &text)?;
    sort_samples(&mut samples);
    let fit = fit_samples(&label, &samples)?;
    if args.json {
        let json = serde_json::to_string_pretty(&json_report(&samples, &fit))
            .map_err(|e| CliError::run(e.to_string()))?;
        outln!("{json}");
    } else {
        outln!("{}", text_report(&label, &samples, &fit));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> CliResult<Vec<Sample>> {
        parse_samples("t.csv", text)
    }

    fn message(r: CliResult<impl std::fmt::Debug>) -> String {
        let e = r.unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        e.to_string()
    }

    /// Samples of a unit's curve at 10-80 cm, as CSV.
    fn unit_csv() -> String {
        let unit = InverseModel {
            k_vm: 0.27,
            d0_m: 0.022,
            v0_v: 0.07,
            ..InverseModel::GP2Y0A21_TYPICAL
        };
        let mut s = String::from("distance_m,voltage_v\n");
        for i in 0..=14 {
            let d = 0.10 + 0.05 * i as f64;
            s.push_str(&format!("{d:.2},{:.6}\n", unit.voltage_v(d)));
        }
        s
    }

    #[test]
    fn lines_skip_blank_and_comment_lines() {
        let text = "# c\n\nd,v\r\n\r\n1,2\n";
        assert_eq!(line_at(text, 0), 3);
        assert_eq!(line_at(text, 10), 5);
        assert_eq!(line_at(text, 99), 6);
    }

    #[test]
    fn rows_are_read_with_their_lines() {
        let s = parse("# a comment\ndistance_m,voltage_v\n0.10, 2.30\n\n0.20,1.28\n").unwrap();
        assert_eq!(
            s,
            vec![
                Sample {
                    distance_m: 0.10,
                    voltage_v: 2.30,
                    line: 3
                },
                Sample {
                    distance_m: 0.20,
                    voltage_v: 1.28,
                    line: 5
                },
            ]
        );
        // Columns in any order, others ignored.
        let s = parse("note,voltage_v,distance_m\nwall,1.5,0.15\n").unwrap();
        assert_eq!((s[0].distance_m, s[0].voltage_v), (0.15, 1.5));
    }

    #[test]
    fn a_bad_header_is_refused_naming_the_key() {
        let m = message(parse("distance_cm,voltage_v\n10,2.3\n"));
        assert!(
            m.starts_with("t.csv:1: the header has no column `distance_m`"),
            "{m}"
        );
        let m = message(parse("0.10,2.30\n0.20,1.28\n"));
        assert!(m.contains("no column `distance_m`"), "{m}");
        let m = message(parse("distance_m,voltage_v,voltage_v\n"));
        assert!(m.contains("`voltage_v` twice"), "{m}");
        let m = message(parse(""));
        assert!(m.starts_with("t.csv: no header"), "{m}");
        let m = message(parse(
            "# samples of the left sensor\n\ndistance,voltage_v\n",
        ));
        assert!(m.starts_with("t.csv:3: the header"), "{m}");
    }

    #[test]
    fn a_bad_value_is_refused_naming_the_line_and_column() {
        let m = message(parse("distance_m,voltage_v\n0.1,2.3\n0.2,abc\n"));
        assert_eq!(m, "t.csv:3: column `voltage_v`: `abc` is not a number");
        let m = message(parse("distance_m,voltage_v\n0.1,\n"));
        assert_eq!(m, "t.csv:2: column `voltage_v`: empty");
        let m = message(parse("distance_m,voltage_v\nNaN,2.3\n"));
        assert_eq!(
            m,
            "t.csv:2: column `distance_m`: `NaN` is not a finite number"
        );
        let m = message(parse("distance_m,voltage_v\n0.1,2.3\n\n0.2\n"));
        assert_eq!(m, "t.csv:4: 1 fields, but the header has 2");
        let m = message(parse("distance_m,voltage_v\r\n0.1,2.3\r\n0.2,x\r\n"));
        assert_eq!(m, "t.csv:3: column `voltage_v`: `x` is not a number");
    }

    #[test]
    fn fit_refusals_name_the_lines() {
        let s = parse("distance_m,voltage_v\n0.1,2.3\n0.2,1.3\n").unwrap();
        assert_eq!(
            message(fit_samples("t.csv", &s)),
            "t.csv: 2 samples; the fit needs at least 3"
        );
        let s = parse("distance_m,voltage_v\n0.1,2.3\n0.03,3.0\n0.4,0.7\n").unwrap();
        let m = message(fit_samples("t.csv", &s));
        assert!(
            m.starts_with("t.csv:3: column `distance_m`: 0.03 m is outside 0.05-1.50 m"),
            "{m}"
        );
        // Columns mixed up at one row: 0.40 m reads higher than 0.20 m.
        let s = parse("distance_m,voltage_v\n0.1,2.3\n0.2,1.3\n0.4,1.4\n").unwrap();
        let m = message(fit_samples("t.csv", &s));
        assert!(
            m.starts_with("t.csv:4: voltage_v 1.4 V at 0.4 m is not below line 3's 1.3 V"),
            "{m}"
        );
        let s = parse("distance_m,voltage_v\n0.2,1.3\n0.2,1.31\n0.4,0.7\n").unwrap();
        let m = message(fit_samples("t.csv", &s));
        assert!(m.contains("2 distinct distances"), "{m}");
    }

    #[test]
    fn voltages_outside_what_the_sensor_outputs_name_their_line() {
        let s = parse("distance_m,voltage_v\n0.1,2.3\n0.2,-1.3\n0.4,0.7\n").unwrap();
        let m = message(fit_samples("t.csv", &s));
        assert!(
            m.starts_with("t.csv:3: column `voltage_v`: -1.3 V is outside 0.0-5.5 V"),
            "{m}"
        );
        // Millivolts in the column.
        let s = parse("distance_m,voltage_v\n0.1,2300\n0.2,1280\n0.4,700\n").unwrap();
        let m = message(fit_samples("t.csv", &s));
        assert!(m.starts_with("t.csv:2: column `voltage_v`: 2300 V"), "{m}");
    }

    #[test]
    fn a_best_offset_at_the_search_bound_is_refused() {
        // A curve whose d0 is 30 cm, beyond what the fit searches.
        let far = InverseModel {
            k_vm: 0.6,
            d0_m: 0.30,
            v0_v: 0.05,
            ..InverseModel::GP2Y0A21_TYPICAL
        };
        let mut text = String::from("distance_m,voltage_v\n");
        for d in [0.1, 0.2, 0.3, 0.5, 0.8] {
            text.push_str(&format!("{d},{}\n", far.voltage_v(d)));
        }
        let s = parse(&text).unwrap();
        let m = message(fit_samples("t.csv", &s));
        assert!(
            m.starts_with("t.csv: no curve fits: the best offset d0 is 0.2000 m"),
            "{m}"
        );
    }

    #[test]
    fn rows_in_any_order_are_sorted_and_keep_their_lines() {
        let mut s = parse("distance_m,voltage_v\n0.4,0.7\n0.1,2.3\n0.2,1.3\n0.3,0.9\n").unwrap();
        sort_samples(&mut s);
        let lines: Vec<u64> = s.iter().map(|s| s.line).collect();
        assert_eq!(lines, [3, 4, 5, 2]);
        assert!(fit_samples("t.csv", &s).is_ok());
    }

    #[test]
    fn a_huge_field_is_quoted_a_few_dozen_characters_at_most() {
        let field = "9".repeat(1 << 20) + "x";
        let m = message(parse(&format!("distance_m,voltage_v\n0.1,{field}\n")));
        assert!(
            m.starts_with("t.csv:2: column `voltage_v`: `9999"),
            "{m:.200}"
        );
        assert!(m.len() < 120, "{m:.200}");
        // A header that is a line of some other file is not shown.
        let m = message(parse(
            "-----BEGIN OPENSSH PRIVATE KEY-----\nb3BlbnNzaC1rZXktdjEAAAAABG5vbmU\n",
        ));
        assert!(
            m.starts_with("t.csv:1: the header has no column `distance_m`"),
            "{m}"
        );
        assert!(!m.contains("BEGIN") && !m.contains("b3Bl"), "{m}");
        let m = message(parse(&format!("{},voltage_v\n", "d".repeat(1 << 20))));
        assert!(m.len() < 200, "{m:.300}");
    }

    #[test]
    fn many_rows_are_read_in_one_pass_with_their_lines() {
        // 200 000 rows (the line of each record used to be counted from the file's start).
        let n = 200_000;
        let mut text = String::from("distance_m,voltage_v\n");
        for i in 0..n {
            let d = 0.1 + 0.7 * i as f64 / (n - 1) as f64;
            text.push_str(&format!(
                "{d:.6},{:.6}\n",
                InverseModel::GP2Y0A21_TYPICAL.voltage_v(d)
            ));
        }
        let s = parse(&text).unwrap();
        assert_eq!(s.len(), n);
        assert_eq!(s[n - 1].line, n as u64 + 1);
        let fit = fit_samples("t.csv", &s).unwrap();
        assert!(fit.rms_error_m < 1e-4, "{fit:?}");
        text.push_str("0.5,x\n");
        let m = message(parse(&text));
        assert!(m.starts_with(&format!("t.csv:{}:", n + 2)), "{m}");
    }

    #[test]
    fn the_json_has_exactly_the_documented_keys() {
        let s = parse(&unit_csv()).unwrap();
        let fit = fit_samples("t.csv", &s).unwrap();
        let j = json_report(&s, &fit);
        let keys: Vec<&str> = j.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            ["max_error_m", "model", "rms_error_m", "samples"],
            "{j}"
        );
        let model: Vec<&str> = j["model"]
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        assert_eq!(model, ["d0_m", "k_vm", "v0_v"]);
        assert_eq!(j["samples"], 15);
        // Exact samples: the unit comes back.
        assert!(
            (j["model"]["k_vm"].as_f64().unwrap() - 0.27).abs() < 1e-4,
            "{j}"
        );
        assert!(
            (j["model"]["d0_m"].as_f64().unwrap() - 0.022).abs() < 1e-4,
            "{j}"
        );
        assert!(j["rms_error_m"].as_f64().unwrap() < 1e-4, "{j}");
    }

    #[test]
    fn the_text_names_the_model_the_error_and_the_worst_line() {
        let s = parse(&unit_csv()).unwrap();
        let fit = fit_samples("t.csv", &s).unwrap();
        let t = text_report("t.csv", &s, &fit);
        assert!(t.starts_with("t.csv: 15 samples, 0.100-0.800 m\n"), "{t}");
        assert!(
            t.contains("model: v = 0.27000 V m / (d + 0.02200 m) + 0.07000 V"),
            "{t}"
        );
        assert!(t.contains("error: rms 0.0000 m"), "{t}");
        assert!(t.contains("as Rust: InverseModel { k_vm: 0.270000"), "{t}");
    }

    #[test]
    fn the_shipped_example_fits_within_a_centimetre() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs/examples/ir-samples.csv");
        let text = std::fs::read_to_string(&path).unwrap();
        let s = parse_samples("ir-samples.csv", &text).unwrap();
        let fit = fit_samples("ir-samples.csv", &s).unwrap();
        assert!(s.len() >= 10);
        assert!(fit.rms_error_m < 0.01, "{fit:?}");
        // And the typical curve reads the same samples worse: calibrating pays.
        assert!(errors_of(&InverseModel::GP2Y0A21_TYPICAL, &s).0 > 2.0 * fit.rms_error_m);
    }
}
