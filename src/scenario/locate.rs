//! Finds the line of a field path (`particles[3].radius`, `materials.glass.density`) in
//! RON source, so that semantic errors can name the line as syntax errors do.

#[derive(Debug, PartialEq)]
enum Tok<'a> {
    Ident(&'a str),
    Str(&'a str),
    Punct(char),
    Other,
}

fn tokens(src: &str) -> Vec<(Tok<'_>, usize)> {
    let b = src.as_bytes();
    let (mut i, mut line) = (0usize, 1usize);
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i];
        match c {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b' ' | b'\t' | b'\r' => i += 1,
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    if b[i] == b'\n' {
                        line += 1;
                    }
                    i += 1;
                }
                i += 2;
            }
            b'"' => {
                let (start, l0) = (i + 1, line);
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    if i < b.len() && b[i] == b'\n' {
                        line += 1;
                    }
                    i += 1;
                }
                out.push((Tok::Str(&src[start..i.min(b.len())]), l0));
                i += 1;
            }
            b'(' | b')' | b'[' | b']' | b'{' | b'}' | b':' | b',' => {
                out.push((Tok::Punct(c as char), line));
                i += 1;
            }
            _ if c.is_ascii_alphabetic() || c == b'_' => {
                let s = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                out.push((Tok::Ident(&src[s..i]), line));
            }
            _ => {
                while i < b.len() && !b" \t\r\n()[]{}:,\"".contains(&b[i]) {
                    i += 1;
                }
                out.push((Tok::Other, line));
            }
        }
    }
    out
}

/// Skips one value starting at `k`; returns the index after it.
fn skip_value(t: &[(Tok<'_>, usize)], mut k: usize) -> usize {
    if matches!(t.get(k), Some((Tok::Ident(_), _))) {
        k += 1;
        if !matches!(t.get(k), Some((Tok::Punct('('), _))) {
            return k;
        }
    }
    match t.get(k) {
        Some((Tok::Punct(c @ ('(' | '[' | '{')), _)) => {
            let close = match c {
                '(' => ')',
                '[' => ']',
                _ => '}',
            };
            let _ = close;
            let mut depth = 0i32;
            while k < t.len() {
                if let Tok::Punct(p) = t[k].0 {
                    match p {
                        '(' | '[' | '{' => depth += 1,
                        ')' | ']' | '}' => {
                            depth -= 1;
                            if depth == 0 {
                                return k + 1;
                            }
                        }
                        _ => {}
                    }
                }
                k += 1;
            }
            k
        }
        Some(_) => k + 1,
        None => k,
    }
}

/// One step of a field path.
#[derive(Clone, Debug, PartialEq)]
pub enum Seg {
    /// A struct field or enum-variant field.
    Field(String),
    /// A sequence element.
    Index(usize),
    /// A map key.
    Key(String),
}

/// Parses `a.b[3].c` into segments; map keys are written like fields (`materials.glass`).
pub fn parse_path(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        if let Some(b) = rest.find('[') {
            if b > 0 {
                out.push(Seg::Field(rest[..b].to_string()));
            }
            rest = &rest[b..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let e = stripped.find(']').unwrap_or(stripped.len());
                if let Ok(i) = stripped[..e].parse() {
                    out.push(Seg::Index(i));
                }
                rest = stripped.get(e + 1..).unwrap_or("");
            }
        } else if !rest.is_empty() {
            out.push(Seg::Field(rest.to_string()));
        }
    }
    out
}

/// The 1-based line where the value at `path` starts in `src`, if it can be found.
///
/// # Example
/// ```
/// let src = "S(\n a: 1,\n b: [\n  (r: 1),\n  (r: 2),\n ],\n)";
/// assert_eq!(sypka::scenario::line_of(src, "b[1].r"), Some(5));
/// ```
pub fn line_of(src: &str, path: &str) -> Option<usize> {
    let t = tokens(src);
    let mut k = 0usize;
    let mut line = None;
    for seg in parse_path(path) {
        // Step over an optional struct/variant name.
        if matches!(t.get(k), Some((Tok::Ident(_), _))) && matches!(t.get(k + 1), Some((Tok::Punct('('), _))) {
            k += 1;
        }
        let open = match t.get(k) {
            Some((Tok::Punct(c @ ('(' | '[' | '{')), _)) => *c,
            _ => return line,
        };
        k += 1;
        let mut found = false;
        let mut index = 0usize;
        while k < t.len() {
            if let (Tok::Punct(')' | ']' | '}'), _) = t[k] {
                break;
            }
            // Entry: `name: value` in structs, `"key": value` in maps, `value` in lists.
            let (is_match, value_at) = match (&t[k].0, t.get(k + 1).map(|x| &x.0)) {
                (Tok::Ident(n), Some(Tok::Punct(':'))) if open == '(' => (matches!(&seg, Seg::Field(f) if f == n), k + 2),
                (Tok::Str(n), Some(Tok::Punct(':'))) if open == '{' => {
                    (matches!(&seg, Seg::Field(f) | Seg::Key(f) if f == n), k + 2)
                }
                _ => (matches!(seg, Seg::Index(i) if i == index), k),
            };
            if is_match {
                line = Some(t[value_at.min(t.len() - 1)].1);
                if value_at != k {
                    line = Some(t[k].1);
                }
                k = value_at;
                found = true;
                break;
            }
            k = skip_value(&t, value_at);
            index += 1;
            if matches!(t.get(k), Some((Tok::Punct(','), _))) {
                k += 1;
            }
        }
        if !found {
            return line;
        }
    }
    line
}
