//! From TOML text to a typed config with every problem at once, each with
//! its line: all syntax errors (toml's recovering parser); then every key
//! of the wrong type, unknown or with a bad value (each one is noted,
//! taken out, and deserialisation tried again, so the next one shows);
//! the caller adds its range checks, located by `Lines`.

use serde::de::DeserializeOwned;
use serde_path_to_error::Segment;
use std::borrow::Borrow;
use toml::de::{DeString, DeTable, DeValue, Deserializer};
use toml::Spanned;

/// More faults than this in one file are not worth listing one by one.
const MAX_PROBLEMS: usize = 64;

/// The line of every key path of a document (`camera.width` -> 3).
#[derive(Debug, Default)]
pub struct Lines(Vec<(String, usize)>);

impl Lines {
    fn collect(text: &str, table: &DeTable<'_>, prefix: &str, out: &mut Vec<(String, usize)>) {
        for (k, v) in table.iter() {
            let key: &str = k.get_ref().borrow();
            let path = if prefix.is_empty() {
                key.to_string()
            } else {
                format!("{prefix}.{key}")
            };
            out.push((path.clone(), line_at(text, k.span().start)));
            if let DeValue::Table(t) = v.get_ref() {
                Lines::collect(text, t, &path, out);
            }
        }
    }

    pub fn of(&self, path: &str) -> Option<usize> {
        self.0.iter().find(|(p, _)| p == path).map(|&(_, l)| l)
    }

    /// `problem` with ` (line N)` after it when it starts with a key path
    /// of the document (`camera.width = 0 must be ...`): the key stays first.
    pub fn locate(&self, problem: String) -> String {
        match self.of(key_of(&problem)) {
            Some(l) => format!("{problem} (line {l})"),
            None => problem,
        }
    }
}

/// The key path a range problem starts with (`camera.width = 0 ...`).
pub fn key_of(problem: &str) -> &str {
    problem.split([' ', ':']).next().unwrap_or("")
}

fn line_at(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// What `parse_all` found: the value (once every faulty key was taken
/// out or stood in for, so the range checks can still run), the lines of
/// the keys, the problems, and the key paths already reported.
#[derive(Debug)]
pub struct Parsed<T> {
    pub value: Option<T>,
    pub lines: Lines,
    pub problems: Vec<String>,
    pub faulty: Vec<String>,
}

/// A key taken out of the document, and what could stand in for it if it
/// turns out to be required.
struct Removed<'i> {
    path: Vec<String>,
    key: Spanned<DeString<'i>>,
    stand_in: Option<&'static str>,
}

/// Deserialises `text` as a `T`, listing every problem found.
pub fn parse_all<T: DeserializeOwned>(text: &str) -> Parsed<T> {
    let (mut doc, errors) = DeTable::parse_recoverable(text);
    let mut out = Parsed {
        value: None,
        lines: Lines::default(),
        problems: errors.iter().map(|e| describe(text, e, "")).collect(),
        faulty: Vec::new(),
    };
    if !out.problems.is_empty() {
        return out;
    }
    Lines::collect(text, doc.get_ref(), "", &mut out.lines.0);
    let mut found: Vec<(usize, String)> = Vec::new();
    let mut removed: Vec<Removed<'_>> = Vec::new();
    while found.len() < MAX_PROBLEMS {
        let de = Deserializer::from(doc.clone());
        let e = match serde_path_to_error::deserialize::<_, T>(de) {
            Ok(v) => {
                out.value = Some(v);
                break;
            }
            Err(e) => e,
        };
        let message = e.inner().message();
        let mut path: Vec<String> = Vec::new();
        for s in e.path().iter() {
            match s {
                Segment::Map { key } => path.push(key.clone()),
                // An array's element: the whole array goes.
                _ => break,
            }
        }
        // A required key we took out: put a stand-in of its type back.
        if let Some(name) = quoted_after(message, "missing field `") {
            path.push(name);
            if let Some(r) = removed.iter_mut().find(|r| r.path == path) {
                if let Some(v) = r.stand_in.take() {
                    put(doc.get_mut(), &path, r.key.clone(), v);
                    continue;
                }
            }
            path.pop();
        }
        let shown = e.path().to_string();
        let at = if shown == "." {
            String::new()
        } else {
            format!(" at `{shown}`")
        };
        let line = e.inner().span().map_or(0, |s| line_at(text, s.start));
        found.push((line, describe(text, e.inner(), &at)));
        // An unknown key is reported at its table: its name is in the message.
        if let Some(name) = quoted_after(message, "unknown field `") {
            if path.last() != Some(&name) {
                path.push(name);
            }
        }
        let stand_in = stand_in(message);
        match take(doc.get_mut(), &path) {
            Some(key) if !message.starts_with("missing field") => {
                out.faulty.push(path.join("."));
                removed.push(Removed {
                    path,
                    key,
                    stand_in,
                });
            }
            // Nothing to take out that would let the rest deserialise.
            _ => break,
        }
    }
    if found.len() >= MAX_PROBLEMS {
        found.push((
            usize::MAX,
            format!("(more than {MAX_PROBLEMS} problems; fix these first)"),
        ));
    }
    found.sort_by_key(|&(line, _)| line);
    out.problems = found.into_iter().map(|(_, m)| m).collect();
    out
}

fn quoted_after(message: &str, lead: &str) -> Option<String> {
    let rest = &message[message.find(lead)? + lead.len()..];
    Some(rest[..rest.find('`')?].to_string())
}

/// A one-key document `v = ...` holding a value of the type serde
/// expected, from its message.
fn stand_in(message: &str) -> Option<&'static str> {
    let expected = &message[message.rfind("expected ")? + "expected ".len()..];
    let int = [
        "u8", "u16", "u32", "u64", "usize", "i8", "i16", "i32", "i64", "isize",
    ];
    Some(match expected.trim() {
        t if int.contains(&t) => "v = 0",
        "f32" | "f64" => "v = 0.0",
        "a string" => "v = \"\"",
        "a boolean" => "v = false",
        "a sequence" => "v = []",
        t if t.starts_with("struct") || t == "a map" => "v = {}",
        _ => return None,
    })
}

/// Takes the key at `path` out of the document; None if there is none.
fn take<'i>(table: &mut DeTable<'i>, path: &[String]) -> Option<Spanned<DeString<'i>>> {
    match path {
        [] => None,
        [last] => table.remove_entry(last.as_str()).map(|(k, _)| k),
        [first, rest @ ..] => match table.get_mut(first.as_str()).map(|v| v.get_mut()) {
            Some(DeValue::Table(t)) => take(t, rest),
            // A value where a table was expected: it goes.
            Some(_) => table.remove_entry(first.as_str()).map(|(k, _)| k),
            None => None,
        },
    }
}

/// Puts `key` at `path` with the value of `doc` (a `stand_in`).
fn put<'i>(
    table: &mut DeTable<'i>,
    path: &[String],
    key: Spanned<DeString<'i>>,
    doc: &'static str,
) {
    match path {
        [] => {}
        [_] => {
            if let Some((_, v)) = DeTable::parse(doc)
                .ok()
                .and_then(|t| t.into_inner().remove_entry("v"))
            {
                table.insert(key, v);
            }
        }
        [first, rest @ ..] => {
            if let Some(DeValue::Table(t)) = table.get_mut(first.as_str()).map(|v| v.get_mut()) {
                put(t, rest, key, doc);
            }
        }
    }
}

/// The line a problem names (`line N ...` or `... (line N)`), for sorting;
/// those naming none go last.
pub fn line_of_problem(p: &str) -> usize {
    let n = p
        .strip_prefix("line ")
        .or_else(|| p.rfind("(line ").map(|i| &p[i + 6..]));
    n.and_then(|n| n.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(usize::MAX)
}

/// `line N at `key`: message`, the form every config fault takes.
pub fn describe(text: &str, e: &toml::de::Error, at: &str) -> String {
    match e.span() {
        Some(s) => format!(
            "line {}{at}: {}",
            line_at(text, s.start),
            e.message().trim()
        ),
        None => format!("{}{at}", e.message().trim()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        a: Inner,
        #[serde(default)]
        b: Option<Inner>,
    }

    #[derive(Debug, Deserialize, Default)]
    #[serde(deny_unknown_fields, default)]
    struct Inner {
        n: u32,
        s: String,
    }

    #[test]
    fn every_fault_is_listed_with_its_line() {
        let text = "[a]\nn = \"ten\"\ncolour = 3\n[b]\ns = 4\n";
        let r = parse_all::<Doc>(text);
        let p = r.problems;
        assert!(r.value.is_some(), "the rest still deserialises");
        assert_eq!(p.len(), 3, "{p:?}");
        let has =
            |lead: &str, what: &str| p.iter().any(|m| m.starts_with(lead) && m.contains(what));
        assert!(has("line 2 at `a.n`: ", "invalid type"), "{p:?}");
        assert!(
            has("line 3 at `a.colour`: ", "unknown field `colour`"),
            "{p:?}"
        );
        assert!(has("line 5 at `b.s`: ", "invalid type"), "{p:?}");
    }

    #[test]
    fn all_syntax_errors_and_a_missing_table() {
        let p = parse_all::<Doc>("[a]\nn = = 1\ns = \"x\n").problems;
        assert!(p.len() >= 2 && p[0].starts_with("line 2"), "{p:?}");
        assert!(p.iter().any(|m| m.starts_with("line 3")), "{p:?}");
        let r = parse_all::<Doc>("[b]\nn = 1\n");
        let p = r.problems;
        assert!(r.value.is_none());
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].contains("missing field `a`"), "{p:?}");
    }

    #[test]
    fn a_good_document_and_its_key_lines() {
        let r = parse_all::<Doc>("# c\n[a]\nn = 3\n\n[b]\ns = \"x\"\n");
        let (d, lines) = (r.value.unwrap(), r.lines);
        assert!(r.problems.is_empty());
        assert_eq!((d.a.n, d.b.unwrap().s.as_str()), (3, "x"));
        assert_eq!(
            (lines.of("a.n"), lines.of("b.s"), lines.of("b")),
            (Some(3), Some(6), Some(5))
        );
        assert_eq!(
            lines.locate("a.n = 3 must be even".into()),
            "a.n = 3 must be even (line 3)"
        );
        assert_eq!(lines.locate("nothing here".into()), "nothing here");
        assert_eq!(line_of_problem("line 12 at `a`: x"), 12);
        assert_eq!(line_of_problem("a.n = 3 must be even (line 7)"), 7);
        assert_eq!(line_of_problem("no sink"), usize::MAX);
    }
}
