//! A small, bounded s-expression reader for the server's text messages.
//!
//! The server's grammar is: lists in parentheses, bare atoms separated by white space,
//! and double-quoted strings without escapes (`"hello players"`, `"."`). The reader
//! never panics and never recurses deeper than [`MAX_DEPTH`]; every failure is a
//! [`ParseError`] with the byte offset where it was found.

use crate::error::ParseError;

/// Deepest list nesting accepted (the server's messages nest at most 4 levels).
pub const MAX_DEPTH: usize = 32;

/// One node of a parsed message. Borrows from the datagram's text.
#[derive(Debug, Clone, PartialEq)]
pub enum Sexp<'a> {
    /// A bare token: `see_global`, `-52.5`, `play_on`.
    Atom(&'a str),
    /// A double-quoted string, without its quotes.
    Str(&'a str),
    /// A parenthesised list.
    List(Vec<Sexp<'a>>),
}

impl<'a> Sexp<'a> {
    /// The text of an atom or a string.
    pub fn text(&self) -> Option<&'a str> {
        match self {
            Sexp::Atom(s) | Sexp::Str(s) => Some(s),
            Sexp::List(_) => None,
        }
    }

    /// The text of a bare atom only.
    pub fn atom(&self) -> Option<&'a str> {
        match self {
            Sexp::Atom(s) => Some(s),
            _ => None,
        }
    }

    /// The items of a list.
    pub fn list(&self) -> Option<&[Sexp<'a>]> {
        match self {
            Sexp::List(items) => Some(items),
            _ => None,
        }
    }
}

fn is_delim(b: u8) -> bool {
    matches!(b, b'(' | b')' | b'"') || b.is_ascii_whitespace()
}

/// Parses exactly one list, allowing white space around it.
pub fn parse_one(text: &str) -> Result<Sexp<'_>, ParseError> {
    let bytes = text.as_bytes();
    let mut pos = skip_ws(bytes, 0);
    if pos >= bytes.len() {
        return Err(ParseError::Empty);
    }
    if bytes[pos] != b'(' {
        return Err(ParseError::NotAList { offset: pos });
    }
    // Explicit stack instead of recursion: depth is bounded by MAX_DEPTH.
    let mut stack: Vec<Vec<Sexp<'_>>> = Vec::new();
    loop {
        pos = skip_ws(bytes, pos);
        let Some(&b) = bytes.get(pos) else {
            return Err(ParseError::Unbalanced { offset: pos });
        };
        match b {
            b'(' => {
                if stack.len() >= MAX_DEPTH {
                    return Err(ParseError::TooDeep { max: MAX_DEPTH });
                }
                stack.push(Vec::new());
                pos += 1;
            }
            b')' => {
                let Some(done) = stack.pop() else {
                    return Err(ParseError::Unbalanced { offset: pos });
                };
                pos += 1;
                let node = Sexp::List(done);
                match stack.last_mut() {
                    Some(parent) => parent.push(node),
                    None => {
                        let rest = skip_ws(bytes, pos);
                        if rest < bytes.len() {
                            return Err(ParseError::TrailingData { offset: rest });
                        }
                        return Ok(node);
                    }
                }
            }
            b'"' => {
                let start = pos + 1;
                let Some(len) = bytes[start..].iter().position(|&c| c == b'"') else {
                    return Err(ParseError::UnterminatedString { offset: pos });
                };
                // Quotes are ASCII, so these indices are char boundaries.
                let s = text.get(start..start + len).unwrap_or_default();
                pos = start + len + 1;
                if let Some(top) = stack.last_mut() {
                    top.push(Sexp::Str(s));
                }
            }
            _ => {
                let start = pos;
                while pos < bytes.len() && !is_delim(bytes[pos]) {
                    pos += 1;
                }
                // Delimiters are ASCII, so these indices are char boundaries.
                let s = text.get(start..pos).unwrap_or_default();
                if let Some(top) = stack.last_mut() {
                    top.push(Sexp::Atom(s));
                }
            }
        }
    }
}

fn skip_ws(bytes: &[u8], mut pos: usize) -> usize {
    while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
        pos += 1;
    }
    pos
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_atoms_strings() {
        let s = parse_one(r#" (hear 14 (p "L" 1) "hello")  "#).unwrap();
        let l = s.list().unwrap();
        assert_eq!(l[0], Sexp::Atom("hear"));
        assert_eq!(l[1], Sexp::Atom("14"));
        assert_eq!(l[2].list().unwrap()[1], Sexp::Str("L"));
        assert_eq!(l[3], Sexp::Str("hello"));
        assert_eq!(parse_one("(a\"b c\"d)").unwrap().list().unwrap().len(), 3);
        assert_eq!(
            parse_one("(x \"\")").unwrap().list().unwrap()[1],
            Sexp::Str("")
        );
    }

    #[test]
    fn errors_are_typed() {
        let table: &[(&str, ParseError)] = &[
            ("", ParseError::Empty),
            ("   ", ParseError::Empty),
            ("hello", ParseError::NotAList { offset: 0 }),
            ("(dash 50", ParseError::Unbalanced { offset: 8 }),
            ("(turn 10)(dash 30)", ParseError::TrailingData { offset: 9 }),
            ("(a \"b)", ParseError::UnterminatedString { offset: 3 }),
            (")", ParseError::NotAList { offset: 0 }),
        ];
        for (input, want) in table {
            assert_eq!(&parse_one(input).unwrap_err(), want, "{input:?}");
        }
        let deep = "(".repeat(MAX_DEPTH + 1) + &")".repeat(MAX_DEPTH + 1);
        assert_eq!(
            parse_one(&deep).unwrap_err(),
            ParseError::TooDeep { max: MAX_DEPTH }
        );
        let ok = "(".repeat(MAX_DEPTH) + &")".repeat(MAX_DEPTH);
        assert!(parse_one(&ok).is_ok());
    }
}
