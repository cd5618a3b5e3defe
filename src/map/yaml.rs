//! The top-level keys of a map_server YAML file, read with `saphyr` (YAML 1.2, pure Rust),
//! each with the line it is on, so key errors can name the file, line and key.

use super::text::quote;
use super::MapError;
use saphyr::{LoadableYamlNode, MarkedYaml, Scalar, YamlData};
use saphyr_parser::Event;

/// Largest map YAML accepted (bytes): a map_server file is a few hundred bytes.
pub const MAX_YAML_BYTES: usize = 64 * 1024;

/// Deepest nesting of lists and mappings accepted: a map YAML nests two (the top mapping
/// and `origin`).
const MAX_DEPTH: usize = 16;

/// A YAML value as the map keys need it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value {
    /// An integer.
    Int(i64),
    /// A floating-point number (may be infinite or NaN: `.inf`, `.nan`).
    Float(f64),
    /// `true` / `false`.
    Bool(bool),
    /// A string (quoted or not).
    Text(String),
    /// A sequence, in either style (`[a, b]` or `- a` lines), with each item's line.
    List(Vec<(usize, Value)>),
    /// Anything else (null, a mapping, an alias), described.
    Other(&'static str),
}

impl Value {
    /// The value as a number, if it is one.
    pub(crate) fn number(&self) -> Option<f64> {
        match *self {
            Value::Int(i) => Some(i as f64),
            Value::Float(f) => Some(f),
            _ => None,
        }
    }

    /// The value as written, for a message (quoted and cut short when text).
    pub(crate) fn shown(&self) -> String {
        match self {
            Value::Int(i) => i.to_string(),
            Value::Float(f) => format!("{f:?}"),
            Value::Bool(b) => b.to_string(),
            Value::Text(s) => quote(s),
            Value::List(items) => format!("a list of {}", items.len()),
            Value::Other(what) => what.to_string(),
        }
    }
}

/// One top-level key.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    /// The key.
    pub key: String,
    /// 1-based line of the key.
    pub line: usize,
    /// Its value.
    pub value: Value,
}

/// The top-level keys of a YAML document, in file order.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Keys {
    /// The file, for messages.
    pub path: String,
    /// The keys.
    pub entries: Vec<Entry>,
    /// The last line of the text (where a missing key is reported).
    pub end_line: usize,
}

impl Keys {
    /// The entry for `key`, if present.
    pub(crate) fn get(&self, key: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.key == key)
    }

    /// A [`MapError::Parse`] on `line` of this file.
    pub(crate) fn error(&self, line: usize, message: impl Into<String>) -> MapError {
        MapError::parse(&self.path, line, message)
    }

    /// The entry for a required `key`, or an error at the end of the file naming it.
    pub(crate) fn require(&self, key: &str) -> Result<&Entry, MapError> {
        self.get(key)
            .ok_or_else(|| self.error(self.end_line, format!("required key `{key}` is missing")))
    }

    /// The number under `key`, if present; an error naming the key if it is not a number.
    pub(crate) fn number(&self, key: &str) -> Result<Option<(usize, f64)>, MapError> {
        let Some(e) = self.get(key) else {
            return Ok(None);
        };
        match e.value.number() {
            Some(v) => Ok(Some((e.line, v))),
            None => Err(self.error(e.line, format!("{key} {} is not a number", e.value.shown()))),
        }
    }
}

/// Parses YAML text into its top-level keys. A file that is not one mapping of keys (or
/// is empty), holds more than one document with content, nests deeper than a map needs, or
/// is larger than [`MAX_YAML_BYTES`], is an error on the line at fault.
pub(crate) fn parse_keys(text: &str, path: &str) -> Result<Keys, MapError> {
    let end_line = text.lines().count().max(1);
    if text.len() > MAX_YAML_BYTES {
        return Err(MapError::parse(
            path,
            1,
            format!(
                "{} bytes is too large for a map YAML (at most {MAX_YAML_BYTES})",
                text.len()
            ),
        ));
    }
    check_depth(text, path)?;
    let docs = MarkedYaml::load_from_str(text).map_err(|e| {
        let line = e.marker().line().max(1);
        MapError::parse(path, line, format!("not valid YAML: {}", e.info()))
    })?;
    let mut with_content = docs
        .iter()
        .filter(|d| !matches!(d.data, YamlData::Value(Scalar::Null)));
    let mut keys = Keys {
        path: path.to_string(),
        entries: Vec::new(),
        end_line,
    };
    let Some(doc) = with_content.next() else {
        return Ok(keys);
    };
    if let Some(extra) = with_content.next() {
        return Err(keys.error(
            line_of(extra),
            "a second YAML document: a map YAML holds one",
        ));
    }
    let YamlData::Mapping(map) = &doc.data else {
        return Err(keys.error(
            line_of(doc),
            format!(
                "expected `key: value` lines, found {}",
                value_of(doc).shown()
            ),
        ));
    };
    for (k, v) in map {
        let key = match &k.data {
            YamlData::Value(Scalar::String(s)) => s.to_string(),
            _ => value_of(k).shown(),
        };
        keys.entries.push(Entry {
            key,
            line: line_of(k),
            value: value_of(v),
        });
    }
    Ok(keys)
}

fn line_of(node: &MarkedYaml<'_>) -> usize {
    node.span.start.line().max(1)
}

fn value_of(node: &MarkedYaml<'_>) -> Value {
    match &node.data {
        YamlData::Value(s) => match s {
            Scalar::Integer(i) => Value::Int(*i),
            Scalar::FloatingPoint(f) => Value::Float(f.into_inner()),
            Scalar::Boolean(b) => Value::Bool(*b),
            Scalar::String(s) => Value::Text(s.to_string()),
            Scalar::Null => Value::Other("nothing (null)"),
        },
        YamlData::Representation(s, _, _) => Value::Text(s.to_string()),
        YamlData::Sequence(items) => {
            Value::List(items.iter().map(|n| (line_of(n), value_of(n))).collect())
        }
        YamlData::Mapping(_) => Value::Other("a mapping"),
        YamlData::Tagged(_, inner) => value_of(inner),
        YamlData::Alias(_) => Value::Other("an alias"),
        YamlData::BadValue => Value::Other("a malformed value"),
    }
}

/// Refuses collections nested deeper than [`MAX_DEPTH`], from the parser's events before
/// any tree is built, so a file of `[[[[...` or `- - - -...` cannot exhaust the stack.
fn check_depth(text: &str, path: &str) -> Result<(), MapError> {
    let mut depth = 0usize;
    for event in saphyr_parser::Parser::new_from_str(text) {
        let Ok((event, span)) = event else {
            // The loader reports the error with its line.
            return Ok(());
        };
        match event {
            Event::SequenceStart(..) | Event::MappingStart(..) => depth += 1,
            Event::SequenceEnd | Event::MappingEnd => depth = depth.saturating_sub(1),
            _ => {}
        }
        if depth > MAX_DEPTH {
            return Err(MapError::parse(
                path,
                span.start.line().max(1),
                format!("lists or mappings nested deeper than {MAX_DEPTH} levels"),
            ));
        }
    }
    Ok(())
}
