//! Maps the byte offset of a toml error back to the dotted key path it belongs to
//! (`chain.link_masses[3]`, `obstacle[1].radius`), so parse errors name the key the user typed.
//!
//! The toml crate reports where an error is (a byte span) but not, once it has a span, which key it
//! belongs to. We re-read the (syntactically valid) document into a tree of keys and values that
//! remembers their spans, and look the offset up in it. toml hands out spans through the protocol of
//! its `Spanned` wrapper; where it has no span for a node (dotted-key tables) the node is read
//! without one and the search simply descends into it. If anything here fails, callers fall back to
//! the toml message with a line and column only.

use serde::de::{self, Deserialize, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;
use std::ops::Range;

// The names toml's `Spanned<T>` asks for (serde_spanned's protocol).
const SPANNED_NAME: &str = "$__serde_spanned_private_Spanned";
const START_FIELD: &str = "$__serde_spanned_private_start";
const END_FIELD: &str = "$__serde_spanned_private_end";
const VALUE_FIELD: &str = "$__serde_spanned_private_value";
const SPANNED_FIELDS: &[&str] = &[START_FIELD, END_FIELD, VALUE_FIELD];

/// One value of the document with its span, if toml knows it.
struct Node {
    span: Option<Range<usize>>,
    kind: Kind,
}

enum Kind {
    Table(Vec<(Key, Node)>),
    Array(Vec<Node>),
    Leaf,
}

/// A table key with its span, if toml knows it.
struct Key {
    name: String,
    span: Option<Range<usize>>,
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Node, D::Error> {
        d.deserialize_struct(SPANNED_NAME, SPANNED_FIELDS, NodeVisitor { spanned: true })
    }
}

/// Reads the inner value of a spanned node (which must not ask for a span again).
struct PlainNode;

impl<'de> DeserializeSeed<'de> for PlainNode {
    type Value = Node;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Node, D::Error> {
        d.deserialize_any(NodeVisitor { spanned: false })
    }
}

struct NodeVisitor {
    /// Whether a map may be the span wrapper (false for the value inside the wrapper).
    spanned: bool,
}

fn leaf() -> Node {
    Node {
        span: None,
        kind: Kind::Leaf,
    }
}

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any TOML value")
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<Node, E> {
        Ok(leaf())
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<Node, E> {
        Ok(leaf())
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<Node, E> {
        Ok(leaf())
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<Node, E> {
        Ok(leaf())
    }
    fn visit_str<E: de::Error>(self, _: &str) -> Result<Node, E> {
        Ok(leaf())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<Node>()? {
            items.push(item);
        }
        Ok(Node {
            span: None,
            kind: Kind::Array(items),
        })
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let Some(first) = map.next_key::<Key>()? else {
            return Ok(Node {
                span: None,
                kind: Kind::Table(Vec::new()),
            });
        };
        if self.spanned && first.name == START_FIELD {
            let (mut start, mut end, mut inner) = (map.next_value::<usize>()?, None, None);
            while let Some(k) = map.next_key::<Key>()? {
                match k.name.as_str() {
                    START_FIELD => start = map.next_value()?,
                    END_FIELD => end = Some(map.next_value::<usize>()?),
                    VALUE_FIELD => inner = Some(map.next_value_seed(PlainNode)?),
                    _ => return Err(de::Error::custom("unexpected key in span wrapper")),
                }
            }
            let mut node = inner.ok_or_else(|| de::Error::custom("span wrapper without value"))?;
            node.span = end.map(|end| start..end);
            return Ok(node);
        }
        let mut entries = vec![(first, map.next_value::<Node>()?)];
        while let Some(k) = map.next_key::<Key>()? {
            let v = map.next_value::<Node>()?;
            entries.push((k, v));
        }
        Ok(Node {
            span: None,
            kind: Kind::Table(entries),
        })
    }
}

impl<'de> Deserialize<'de> for Key {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Key, D::Error> {
        d.deserialize_struct(SPANNED_NAME, SPANNED_FIELDS, KeyVisitor)
    }
}

struct KeyVisitor;

impl<'de> Visitor<'de> for KeyVisitor {
    type Value = Key;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a TOML key")
    }
    fn visit_str<E: de::Error>(self, name: &str) -> Result<Key, E> {
        Ok(Key {
            name: name.to_owned(),
            span: None,
        })
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Key, A::Error> {
        let (mut start, mut end, mut name) = (None, None, None);
        while let Some(k) = map.next_key::<String>()? {
            match k.as_str() {
                START_FIELD => start = Some(map.next_value::<usize>()?),
                END_FIELD => end = Some(map.next_value::<usize>()?),
                VALUE_FIELD => name = Some(map.next_value::<String>()?),
                _ => return Err(de::Error::custom("unexpected key in span wrapper")),
            }
        }
        let name = name.ok_or_else(|| de::Error::custom("span wrapper without key"))?;
        let span = match (start, end) {
            (Some(s), Some(e)) => Some(s..e),
            _ => None,
        };
        Ok(Key { name, span })
    }
}

/// Whether `span` (of a key or value) contains the whole error span `err`.
fn contains(span: &Option<Range<usize>>, err: &Range<usize>) -> bool {
    span.as_ref()
        .is_some_and(|s| s.start <= err.start && err.end <= s.end.max(s.start + 1))
}

/// The path suffix (".key", "[i]", ...) of the deepest key or value inside `node` containing `err`.
fn find(node: &Node, err: &Range<usize>) -> Option<String> {
    match &node.kind {
        Kind::Table(entries) => {
            for (k, v) in entries {
                if contains(&k.span, err) {
                    return Some(format!(".{}", k.name));
                }
                if let Some(sub) = find(v, err) {
                    return Some(format!(".{}{sub}", k.name));
                }
                if contains(&v.span, err) {
                    return Some(format!(".{}", k.name));
                }
            }
            None
        }
        Kind::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                if let Some(sub) = find(v, err) {
                    return Some(format!("[{i}]{sub}"));
                }
                if contains(&v.span, err) {
                    return Some(format!("[{i}]"));
                }
            }
            None
        }
        Kind::Leaf => None,
    }
}

/// Dotted key path (`obstacle[1].radius`) of the error span `err` in the TOML document `text`:
/// the deepest key or value whose span contains it. `None` if the document does not parse or
/// nothing contains the span (an error about the document as a whole).
pub(super) fn key_path(text: &str, err: Range<usize>) -> Option<String> {
    let root: Node = toml::from_str(text).ok()?;
    let end = err.end.max(err.start);
    let path = find(&root, &(err.start..end))?;
    Some(path.trim_start_matches('.').to_owned())
}

/// 1-based line and column (in characters) of byte offset `pos` of `text`.
pub(super) fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text.as_bytes()[..pos];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let col = text
        .get(line_start..pos)
        .map_or(pos - line_start, |s| s.chars().count())
        + 1;
    (line, col)
}
