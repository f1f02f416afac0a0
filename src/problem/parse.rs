//! Strict parsing of problem files with JSON-path recovery.
//!
//! [`load_problem`] parses with `serde_path_to_error` so that every parse error names the
//! JSON path (`plant.liquid.depth`, `designs[2].tau`) and, for malformed JSON, the line and
//! column; serde loses paths inside internally tagged enums (`plant`, `objective`), which are
//! recovered from an untyped second parse. The rules then run (`validate_problem`).

use super::checks::{Check, fail, json};
use super::{Problem, ValidProblem};
use crate::error::InputError;
use serde_json::Value;
use serde_path_to_error::Segment;

/// Name shown for the document itself when an error has no deeper path.
const ROOT: &str = "(root)";

/// Parses a problem file strictly and validates it (a [`ValidProblem`]). Every error names
/// the JSON path, the value found and what is allowed.
///
/// ```
/// let bad = r#"{"name": "x",
///   "plant": {"kind": "modal", "frequencies": [4.0, -9.0]},
///   "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
///   "designs": [{"label": "a", "smoothness": "smooth", "tau": "min"}]}"#;
/// let e = psc::internals::problem::load_problem(bad).unwrap_err();
/// assert_eq!(e.path, "plant.frequencies[1]");
/// assert_eq!(e.value, "-9");
/// ```
pub fn load_problem(text: &str) -> Result<ValidProblem, InputError> {
    // The file cap, for text that never was a file (the Python binding's dicts and strings).
    if text.len() as u64 > super::MAX_FILE_BYTES {
        return fail(
            "(problem)",
            format!("{} bytes", text.len()),
            format!(
                "a problem is at most {} bytes (4 MiB) of JSON, as a problem file",
                super::MAX_FILE_BYTES
            ),
        );
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let parsed: Result<Problem, _> = serde_path_to_error::deserialize(&mut de);
    // A second, untyped parse: used to check the document's shape and to pin down paths
    // that serde loses inside internally tagged enums (`plant`, `objective`).
    let tree: Option<Value> = serde_json::from_str(text).ok();
    if let Some(v) = &tree
        && !v.is_object()
    {
        let allowed = format!("must be a JSON object (the problem), found {}", kind_of(v));
        return fail(ROOT, "", allowed);
    }
    let problem = match parsed {
        Ok(p) => p,
        Err(e) => {
            return Err(non_finite(text, &e).unwrap_or_else(|| parse_error(&e, tree.as_ref())));
        }
    };
    de.end()
        .map_err(|e| InputError::new(ROOT, "", e.to_string()))?;
    if let Some(v) = &tree {
        let canonical =
            serde_json::to_value(&problem).map_err(|e| InputError::new(ROOT, "", e.to_string()))?;
        check_shapes(v, &canonical, "")?;
    }
    ValidProblem::new(problem)
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn join_key(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn or_root(path: String) -> String {
    if path.is_empty() {
        ROOT.to_string()
    } else {
        path
    }
}

/// Where the input has an array but the schema an object (serde accepts a struct written
/// as a sequence of its fields; the problem format does not), echoing the array.
fn check_shapes(input: &Value, canonical: &Value, path: &str) -> Check {
    match (input, canonical) {
        (Value::Array(_), Value::Object(_)) => fail(
            or_root(path.to_string()),
            json(input),
            "must be a JSON object, not an array",
        ),
        (Value::Object(a), Value::Object(b)) => a
            .iter()
            .filter_map(|(k, v)| b.get(k).map(|c| (k, v, c)))
            .try_for_each(|(k, v, c)| check_shapes(v, c, &join_key(path, k))),
        (Value::Array(a), Value::Array(b)) => a
            .iter()
            .zip(b)
            .enumerate()
            .try_for_each(|(i, (v, c))| check_shapes(v, c, &format!("{path}[{i}]"))),
        _ => Ok(()),
    }
}

/// `NaN`, `Infinity` or `-Infinity` where JSON expects a value (Python's `json.dumps` writes
/// them): named at its path, with what is allowed, instead of "expected value at line …".
fn non_finite(text: &str, e: &serde_path_to_error::Error<serde_json::Error>) -> Option<InputError> {
    let inner = e.inner();
    if inner.classify() != serde_json::error::Category::Syntax {
        return None;
    }
    let line = text
        .split_inclusive('\n')
        .nth(inner.line().checked_sub(1)?)?;
    let at = line.get(inner.column().saturating_sub(2)..)?;
    let at = at.trim_start_matches([',', ':', ' ', '[']);
    let word = ["NaN", "-Infinity", "Infinity", "-NaN"]
        .into_iter()
        .find(|w| at.starts_with(w))?;
    let (path, _) = located(e, None);
    Some(InputError::new(
        or_root(path),
        word,
        "must be a finite number (JSON has no NaN or Infinity)",
    ))
}

/// The JSON path of a serde error, and the node there in the untyped parse.
fn located<'a>(
    e: &serde_path_to_error::Error<serde_json::Error>,
    tree: Option<&'a Value>,
) -> (String, Option<&'a Value>) {
    let mut path = String::new();
    let mut node = tree;
    for s in e.path().iter() {
        match s {
            Segment::Seq { index } => {
                path.push_str(&format!("[{index}]"));
                node = node.and_then(|v| v.get(index));
            }
            Segment::Map { key } | Segment::Enum { variant: key } => {
                path = join_key(&path, key);
                node = node.and_then(|v| v.get(key));
            }
            Segment::Unknown => {}
        }
    }
    (path, node)
}

fn parse_error(
    e: &serde_path_to_error::Error<serde_json::Error>,
    tree: Option<&Value>,
) -> InputError {
    let (mut path, node) = located(e, tree);
    let inner = e.inner();
    let message = plain_message(inner);
    if let Some(v) = node {
        if message.starts_with("data did not match any variant of untagged enum TauSpec") {
            let allowed = "must be a number of seconds (a fixed τ), \"min\" (the smallest τ on \
                           the tau_grid, or the smallest reaching a width_target) or \"exact_min\" \
                           (the smallest τ to 1e-9 s)";
            return InputError::new(or_root(path), json(v), allowed);
        }
        if v.is_array() && message.contains("expected struct ") {
            return InputError::new(
                or_root(path),
                json(v),
                "must be a JSON object, not an array",
            );
        }
        // A fixed-length array with extra entries ("trailing characters" / "invalid length"):
        // `range`s and `uniform` bounds are pairs, anything else here is a struct written as
        // an array.
        if let Some(items) = v.as_array()
            && (message.starts_with("trailing characters") || message.starts_with("invalid length"))
        {
            // The format's fixed-length arrays are pairs: ranges and `damping_ratio.uniform`.
            let allowed = if path.ends_with("range") || path.ends_with("uniform") {
                let entries = if items.len() == 1 { "entry" } else { "entries" };
                format!(
                    "must be [a, b]: exactly 2 numbers, found {} {entries}",
                    items.len()
                )
            } else {
                "must be a JSON object, not an array".to_string()
            };
            return InputError::new(or_root(path), json(v), allowed);
        }
        // Inside internally tagged enums serde buffers the object and loses the path:
        // find the offending field in the subtree.
        if let Some(sub) = locate(v, &message) {
            // the offending value, except for an unknown field (its name is the fault)
            let value = at_path(v, &sub).filter(|x| {
                !x.is_object() && !x.is_array() && !message.starts_with("unknown field")
            });
            path.push_str(&sub);
            return InputError::new(or_root(path), value.map_or(String::new(), json), message);
        }
        if !v.is_object() && !v.is_array() && message.starts_with("invalid ") {
            return InputError::new(or_root(path), json(v), message);
        }
    }
    InputError::new(or_root(path), "", message)
}

/// serde's message in the problem format's words: "a whole number" and "a number" for Rust's
/// integer and float types, and no line and column except for malformed JSON (a type error
/// is named by its JSON path, and the JSON may be generated, e.g. by the Python binding).
fn plain_message(e: &serde_json::Error) -> String {
    let mut m = e.to_string();
    if !matches!(
        e.classify(),
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof
    ) && let Some(stem) = m.strip_suffix(&format!(" at line {} column {}", e.line(), e.column()))
    {
        m = stem.to_string();
    }
    for int in ["usize", "u64", "u32", "u16", "u8", "i64", "i32"] {
        m = m.replace(&format!("expected {int}"), "expected a whole number");
    }
    m.replace("expected f64", "expected a number")
}

/// The node at a relative path (".a.b", "[2]") inside `v`, as [`children`] spells it.
fn at_path<'a>(v: &'a Value, sub: &str) -> Option<&'a Value> {
    if sub.is_empty() {
        return Some(v);
    }
    children(v, "")
        .into_iter()
        .find(|(p, _)| {
            sub.starts_with(p.as_str()) && {
                let rest = &sub[p.len()..];
                rest.is_empty() || rest.starts_with(['.', '['])
            }
        })
        .and_then(|(p, c)| at_path(c, &sub[p.len()..]))
}

/// The relative path (".a.b", "[2]") inside `v` that a serde message most likely refers to.
fn locate(v: &Value, message: &str) -> Option<String> {
    if let Some(rest) = message.strip_prefix("unknown field `") {
        let name = rest.split('`').next()?;
        let expected: Vec<&str> = rest.split('`').skip(2).step_by(2).collect();
        // An object holding the unknown field whose other keys the message's list allows.
        let fits = |o: &Value| {
            o.as_object().is_some_and(|m| {
                m.contains_key(name)
                    && m.keys()
                        .all(|k| k == name || k == "kind" || expected.contains(&k.as_str()))
            })
        };
        let found = find_all(v, "", &fits);
        let at = found.first()?;
        return Some(format!("{at}.{name}"));
    }
    let unexpected = message
        .strip_prefix("invalid type: ")
        .or_else(|| message.strip_prefix("invalid value: "))?;
    // The number serde quotes (`1.8446744073709552e+19`), compared by value: serde and
    // serde_json spell large floats differently.
    let quoted: Option<f64> = unexpected
        .split('`')
        .nth(1)
        .and_then(|t| t.parse::<f64>().ok());
    let matches = |x: &Value| {
        describe(x)
            .iter()
            .any(|d| unexpected.starts_with(&format!("{d}, expected")))
            || (unexpected.starts_with("floating point")
                && quoted.is_some()
                && x.as_f64() == quoted
                && x.is_f64())
    };
    let found: Vec<String> = children(v, "")
        .into_iter()
        .flat_map(|(p, c)| find_all(c, &p, &matches))
        .collect();
    // Only a unique match is trusted: otherwise keep the enclosing path.
    match found.as_slice() {
        [one] => Some(one.clone()),
        _ => None,
    }
}

/// Pre-order search for every node satisfying `pred`; returns their relative paths.
fn find_all(v: &Value, at: &str, pred: &dyn Fn(&Value) -> bool) -> Vec<String> {
    let mut found = Vec::new();
    if pred(v) {
        found.push(at.to_string());
    }
    for (p, c) in children(v, at) {
        found.extend(find_all(c, &p, pred));
    }
    found
}

fn children<'a>(v: &'a Value, at: &str) -> Vec<(String, &'a Value)> {
    match v {
        Value::Object(m) => m.iter().map(|(k, c)| (format!("{at}.{k}"), c)).collect(),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, c)| (format!("{at}[{i}]"), c))
            .collect(),
        _ => Vec::new(),
    }
}

/// How serde describes a value in "invalid type/value" messages.
fn describe(v: &Value) -> Vec<String> {
    use serde::de::Unexpected as U;
    match v {
        Value::Null => vec![
            "null".to_string(),
            U::Unit.to_string(),
            U::Option.to_string(),
        ],
        Value::Bool(b) => vec![U::Bool(*b).to_string()],
        Value::Number(n) => {
            let mut d = Vec::new();
            if let Some(u) = n.as_u64() {
                d.push(U::Unsigned(u).to_string());
            }
            if let Some(i) = n.as_i64() {
                d.push(U::Signed(i).to_string());
            }
            if let Some(f) = n.as_f64() {
                d.push(U::Float(f).to_string());
            }
            d
        }
        Value::String(s) => vec![U::Str(s).to_string()],
        Value::Array(_) => vec![U::Seq.to_string()],
        Value::Object(_) => vec![U::Map.to_string()],
    }
}
