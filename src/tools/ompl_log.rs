//! OMPL's benchmark log format, which `ompl_benchmark_statistics` turns into the SQLite
//! database that Planner Arena plots.
//!
//! The format (OMPL's `doc/markdown/benchmark.md`, "The benchmark logfile format") is line
//! based: an optional `<library> version <version>` line; `Experiment <name>`;
//! `Running on <host>`; `Starting at <date>`; the setup between `<<<|` and `|>>>` lines;
//! `<seed> is the random seed`; `<s> seconds per run`; `<MB> MB per run`;
//! `<n> runs per planner`; `<s> seconds spent to collect the data`; `<k> enum types` and one
//! `name|value0|value1...` line each; `<p> planners`; then per planner its name, `<c> common
//! properties` with `name = value` lines, `<r> properties for each run` with
//! `<name> <TYPE>` lines, `<n> runs` with one line per run of `value; ` fields, and a closing
//! `.` line. A missing value is an empty field. The reader takes the experiment name, the
//! host and the leading numbers as single whitespace-separated tokens, and property names
//! become SQL column names (spaces turned into `_`), so [`ExperimentLog::validate`] holds
//! them to those shapes.

use std::fmt::Write as _;
use thiserror::Error;

/// The type of a run property, as the log names it (and the database column gets).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PropertyType {
    /// `BOOLEAN`: written 0 or 1.
    Boolean,
    /// `INTEGER`.
    Integer,
    /// `REAL`.
    Real,
    /// `ENUM`: an index into the [`EnumType`] of the same name.
    Enum,
}

impl PropertyType {
    fn name(self) -> &'static str {
        match self {
            PropertyType::Boolean => "BOOLEAN",
            PropertyType::Integer => "INTEGER",
            PropertyType::Real => "REAL",
            PropertyType::Enum => "ENUM",
        }
    }
}

/// One measured value of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A `BOOLEAN`.
    Bool(bool),
    /// An `INTEGER` or an `ENUM` index.
    Int(i64),
    /// A `REAL`; NaN is written `nan`, infinities `inf` or `-inf`.
    Real(f64),
    /// Not measured in this run: an empty field.
    Missing,
}

impl Value {
    fn write(self, out: &mut String) {
        match self {
            Value::Bool(b) => out.push_str(if b { "1" } else { "0" }),
            Value::Int(n) => out.push_str(&n.to_string()),
            Value::Real(x) if x.is_nan() => out.push_str("nan"),
            Value::Real(x) if x.is_infinite() => out.push_str(if x > 0.0 { "inf" } else { "-inf" }),
            Value::Real(x) => out.push_str(&x.to_string()),
            Value::Missing => {}
        }
    }
}

/// An enumerated type: its name (that of the `ENUM` property) and its values' names.
#[derive(Debug, Clone, PartialEq)]
pub struct EnumType {
    /// The name.
    pub name: String,
    /// The values' names, in index order.
    pub values: Vec<String>,
}

/// One planner (configuration) and its runs.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerLog {
    /// The configuration's name.
    pub name: String,
    /// Settings shared by all runs, `(name, value)`.
    pub common: Vec<(String, String)>,
    /// The measured properties, `(name, type)`, in the runs' field order.
    pub properties: Vec<(String, PropertyType)>,
    /// One row per run, a value per property.
    pub runs: Vec<Vec<Value>>,
}

/// One experiment: what was run, where and when, and every planner's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentLog {
    /// The library and its version, such as `trackplan 0.1.0` (written `trackplan version
    /// 0.1.0`).
    pub library: (String, String),
    /// The experiment's name (one token).
    pub name: String,
    /// The host it ran on (one token).
    pub host: String,
    /// When it started, as text.
    pub date: String,
    /// The setup, any number of lines.
    pub setup: String,
    /// The random seed (0 for deterministic planners).
    pub seed: u64,
    /// The time allowed per run (s).
    pub time_limit_s: f64,
    /// The memory allowed per run (MB; 0 for no limit).
    pub memory_limit_mb: f64,
    /// Runs per planner.
    pub run_count: usize,
    /// Wall-clock time of the whole experiment (s).
    pub total_time_s: f64,
    /// The enumerated types that `ENUM` properties refer to.
    pub enums: Vec<EnumType>,
    /// The planners.
    pub planners: Vec<PlannerLog>,
}

/// Why a log would not read back as written.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OmplLogError {
    /// A field the reader takes as one token is empty or has whitespace.
    #[error("{field} `{value}` must be one token without whitespace")]
    NotOneToken {
        /// Which field.
        field: &'static str,
        /// Its value.
        value: String,
    },
    /// A name or value has a line break, or a setup line would end the setup block.
    #[error("{field} `{value}` must be one line")]
    LineBreak {
        /// Which field.
        field: &'static str,
        /// Its value.
        value: String,
    },
    /// A property name would not make an SQL column name.
    #[error("property name `{0}` must be letters, digits, spaces and `_`, starting with a letter")]
    PropertyName(String),
    /// A run has a different number of values than the planner has properties.
    #[error("planner `{planner}` run {run} has {values} values for {properties} properties")]
    RunWidth {
        /// The planner.
        planner: String,
        /// The run's index.
        run: usize,
        /// Values in the run.
        values: usize,
        /// Properties of the planner.
        properties: usize,
    },
    /// A number in the header is NaN or infinite.
    #[error("{field} must be a finite number, got {value}")]
    NonFinite {
        /// Which field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

fn one_token(field: &'static str, value: &str) -> Result<(), OmplLogError> {
    if value.is_empty() || value.chars().any(char::is_whitespace) {
        return Err(OmplLogError::NotOneToken {
            field,
            value: value.into(),
        });
    }
    Ok(())
}

fn one_line(field: &'static str, value: &str) -> Result<(), OmplLogError> {
    if value.contains(['\n', '\r']) {
        return Err(OmplLogError::LineBreak {
            field,
            value: value.into(),
        });
    }
    Ok(())
}

fn property_name(name: &str) -> Result<(), OmplLogError> {
    let ok = name.starts_with(|c: char| c.is_ascii_alphabetic())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == ' ' || c == '_');
    ok.then_some(())
        .ok_or_else(|| OmplLogError::PropertyName(name.into()))
}

impl ExperimentLog {
    /// Checks that the log reads back as written (see [`OmplLogError`]).
    pub fn validate(&self) -> Result<(), OmplLogError> {
        one_token("library name", &self.library.0)?;
        one_token("library version", &self.library.1)?;
        one_token("experiment name", &self.name)?;
        one_token("host", &self.host)?;
        one_line("date", &self.date)?;
        if self.setup.lines().any(|l| l.starts_with("|>>>")) {
            return Err(OmplLogError::LineBreak {
                field: "setup line",
                value: "|>>>".into(),
            });
        }
        let numbers = [
            ("time limit", self.time_limit_s),
            ("memory limit", self.memory_limit_mb),
            ("total time", self.total_time_s),
        ];
        for (field, value) in numbers {
            if !value.is_finite() {
                return Err(OmplLogError::NonFinite { field, value });
            }
        }
        for e in &self.enums {
            property_name(&e.name)?;
            for v in &e.values {
                one_line("enum value", v)?;
                if v.contains('|') {
                    return Err(OmplLogError::NotOneToken {
                        field: "enum value (no `|`)",
                        value: v.clone(),
                    });
                }
            }
        }
        self.planners.iter().try_for_each(validate_planner)
    }

    /// The log's text, after [`ExperimentLog::validate`].
    pub fn to_log_string(&self) -> Result<String, OmplLogError> {
        self.validate()?;
        let mut t = String::new();
        // Writing to a String cannot fail.
        let _ = self.write_header(&mut t);
        for p in &self.planners {
            let _ = write_planner(&mut t, p);
        }
        Ok(t)
    }

    fn write_header(&self, t: &mut String) -> std::fmt::Result {
        writeln!(t, "{} version {}", self.library.0, self.library.1)?;
        writeln!(t, "Experiment {}", self.name)?;
        writeln!(t, "Running on {}", self.host)?;
        writeln!(t, "Starting at {}", self.date)?;
        writeln!(t, "<<<|")?;
        for line in self.setup.lines() {
            writeln!(t, "{line}")?;
        }
        writeln!(t, "|>>>")?;
        writeln!(t, "{} is the random seed", self.seed)?;
        writeln!(t, "{} seconds per run", self.time_limit_s)?;
        writeln!(t, "{} MB per run", self.memory_limit_mb)?;
        writeln!(t, "{} runs per planner", self.run_count)?;
        writeln!(t, "{} seconds spent to collect the data", self.total_time_s)?;
        writeln!(t, "{} enum types", self.enums.len())?;
        for e in &self.enums {
            writeln!(t, "{}|{}", e.name, e.values.join("|"))?;
        }
        writeln!(t, "{} planners", self.planners.len())
    }
}

fn validate_planner(p: &PlannerLog) -> Result<(), OmplLogError> {
    one_line("planner name", &p.name)?;
    if p.name.is_empty() {
        return Err(OmplLogError::NotOneToken {
            field: "planner name",
            value: String::new(),
        });
    }
    for (name, value) in &p.common {
        one_line("common property", name)?;
        one_line("common property value", value)?;
    }
    for (name, _) in &p.properties {
        property_name(name)?;
    }
    for (run, values) in p.runs.iter().enumerate() {
        if values.len() != p.properties.len() {
            return Err(OmplLogError::RunWidth {
                planner: p.name.clone(),
                run,
                values: values.len(),
                properties: p.properties.len(),
            });
        }
    }
    Ok(())
}

fn write_planner(t: &mut String, p: &PlannerLog) -> std::fmt::Result {
    writeln!(t, "{}", p.name)?;
    writeln!(t, "{} common properties", p.common.len())?;
    for (name, value) in &p.common {
        writeln!(t, "{name} = {value}")?;
    }
    writeln!(t, "{} properties for each run", p.properties.len())?;
    for (name, kind) in &p.properties {
        writeln!(t, "{name} {}", kind.name())?;
    }
    writeln!(t, "{} runs", p.runs.len())?;
    for run in &p.runs {
        for v in run {
            v.write(t);
            t.push_str("; ");
        }
        t.push('\n');
    }
    writeln!(t, ".")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log() -> ExperimentLog {
        ExperimentLog {
            library: ("trackplan".into(), "0.1.0".into()),
            name: "demo".into(),
            host: "box".into(),
            date: "2026-01-02T03:04:05.000Z".into(),
            setup: "map a\nmode b".into(),
            seed: 0,
            time_limit_s: 1.0,
            memory_limit_mb: 0.0,
            run_count: 2,
            total_time_s: 0.5,
            enums: vec![EnumType {
                name: "status".into(),
                values: vec!["ok".into(), "timeout".into()],
            }],
            planners: vec![PlannerLog {
                name: "p".into(),
                common: vec![("cell REAL".into(), "0.1".into())],
                properties: vec![
                    ("time".into(), PropertyType::Real),
                    ("solved".into(), PropertyType::Boolean),
                    ("status".into(), PropertyType::Enum),
                ],
                runs: vec![
                    vec![Value::Real(0.25), Value::Bool(true), Value::Int(0)],
                    vec![Value::Real(f64::NAN), Value::Bool(false), Value::Missing],
                ],
            }],
        }
    }

    #[test]
    fn runs_are_semicolon_terminated_fields_and_the_planner_ends_with_a_dot() {
        let text = log().to_log_string().unwrap();
        assert!(text.starts_with("trackplan version 0.1.0\nExperiment demo\n"));
        assert!(text.contains("\n<<<|\nmap a\nmode b\n|>>>\n0 is the random seed\n"));
        assert!(text.contains("\n1 enum types\nstatus|ok|timeout\n1 planners\np\n"));
        assert!(text.ends_with("3 properties for each run\ntime REAL\nsolved BOOLEAN\nstatus ENUM\n2 runs\n0.25; 1; 0; \nnan; 0; ; \n.\n"));
    }

    #[test]
    fn what_would_not_read_back_is_refused() {
        let mut bad = log();
        bad.name = "two words".into();
        assert!(matches!(
            bad.validate(),
            Err(OmplLogError::NotOneToken { .. })
        ));
        let mut bad = log();
        bad.planners[0].runs[1].pop();
        assert!(matches!(
            bad.validate(),
            Err(OmplLogError::RunWidth { run: 1, .. })
        ));
        let mut bad = log();
        bad.planners[0].properties[0].0 = "time; drop".into();
        assert!(matches!(bad.validate(), Err(OmplLogError::PropertyName(_))));
    }
}
