//! FITS header cards (FITS Standard 4.0): 2880-byte blocks of 80-character ASCII cards. The
//! reader's keyword values and parser, and the writer's card builder.

pub(super) const BLOCK: usize = 2880;
pub(super) const CARD: usize = 80;

/// A header keyword value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Logical(bool),
    Int(i64),
    Real(f64),
    Str(String),
    /// A blank value field.
    Undefined,
    /// A value this reader does not interpret (complex numbers), as written.
    Other(String),
}

/// The keyword cards of one header, in order (COMMENT, HISTORY and cards without `= ` left out).
#[derive(Debug, Clone, Default)]
pub struct Keywords(pub Vec<(String, Value)>);

impl Keywords {
    /// The first card with this keyword (keywords are upper case in FITS).
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    pub fn int(&self, key: &str) -> Option<i64> {
        match self.get(key) {
            Some(Value::Int(v)) => Some(*v),
            _ => None,
        }
    }

    /// A real or integer value as f64.
    pub fn real(&self, key: &str) -> Option<f64> {
        match self.get(key) {
            Some(Value::Real(v)) => Some(*v),
            Some(Value::Int(v)) => Some(*v as f64),
            _ => None,
        }
    }

    pub fn string(&self, key: &str) -> Option<&str> {
        match self.get(key) {
            Some(Value::Str(s)) => Some(s),
            _ => None,
        }
    }
}

/// Parses a card's value field (columns 11-80): a quoted string (doubled quotes inside), T/F,
/// an integer, a real (E or D exponent), or something else; a comment after `/` is dropped.
pub(super) fn parse_value(field: &str) -> std::result::Result<Value, String> {
    let t = field.trim_start();
    if let Some(rest) = t.strip_prefix('\'') {
        let mut s = String::new();
        let mut chars = rest.chars().peekable();
        loop {
            match chars.next() {
                None => return Err(format!("unterminated string {t:?}")),
                Some('\'') if chars.peek() == Some(&'\'') => {
                    chars.next();
                    s.push('\'');
                }
                Some('\'') => break,
                Some(c) => s.push(c),
            }
        }
        return Ok(Value::Str(s.trim_end().to_string()));
    }
    let v = t.split('/').next().unwrap_or("").trim();
    Ok(match v {
        "" => Value::Undefined,
        "T" => Value::Logical(true),
        "F" => Value::Logical(false),
        _ => {
            if let Ok(i) = v.parse::<i64>() {
                Value::Int(i)
            } else if let Ok(x) = v.replace(['D', 'd'], "E").parse::<f64>() {
                Value::Real(x)
            } else {
                Value::Other(v.to_string())
            }
        }
    })
}

/// FITS header builder: 80-byte cards, padded with spaces to whole blocks on `finish`.
#[derive(Debug, Default)]
pub struct Header {
    bytes: Vec<u8>,
}

/// Printable ASCII only (the standard allows 0x20-0x7E in headers).
pub(super) fn ascii(s: &str) -> String {
    s.chars()
        .map(|c| if (' '..='~').contains(&c) { c } else { '?' })
        .collect()
}

/// A FITS real: shortest round-trip decimal, with an upper-case exponent and a decimal point.
pub(super) fn real(v: f64) -> String {
    if !v.is_finite() {
        return "0.0".into();
    }
    let s = format!("{v:?}").to_uppercase();
    if s.contains(['.', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

impl Header {
    fn card(&mut self, text: &str) {
        let mut c = ascii(text);
        c.truncate(80);
        self.bytes.extend_from_slice(format!("{c:<80}").as_bytes());
    }

    /// A fixed-format value (logical, integer or real) right-justified to column 30.
    pub fn value(&mut self, key: &str, value: &str, comment: &str) {
        let c = if comment.is_empty() {
            String::new()
        } else {
            format!(" / {comment}")
        };
        self.card(&format!("{key:<8}= {value:>20}{c}"));
    }

    pub fn int(&mut self, key: &str, v: i64, comment: &str) {
        self.value(key, &v.to_string(), comment);
    }

    pub fn real(&mut self, key: &str, v: f64, comment: &str) {
        self.value(key, &real(v), comment);
    }

    pub fn logical(&mut self, key: &str, v: bool, comment: &str) {
        self.value(key, if v { "T" } else { "F" }, comment);
    }

    /// A string value: quoted, inner quotes doubled, at least 8 characters, at most 68.
    pub fn string(&mut self, key: &str, v: &str, comment: &str) {
        let mut s = ascii(v).replace('\'', "''");
        if s.len() > 66 {
            s.truncate(63);
            s.push_str("...");
        }
        let q = format!("'{s:<8}'");
        let c = if comment.is_empty() {
            String::new()
        } else {
            format!(" / {comment}")
        };
        self.card(&format!("{key:<8}= {q:<20}{c}"));
    }

    /// COMMENT cards, wrapped at 72 characters.
    pub fn comment(&mut self, text: &str) {
        let t = ascii(text);
        let chars: Vec<char> = t.chars().collect();
        for chunk in chars.chunks(72) {
            let s: String = chunk.iter().collect();
            self.card(&format!("COMMENT {s}"));
        }
    }

    /// Appends END and pads to a whole number of blocks.
    pub fn finish(mut self) -> Vec<u8> {
        self.card("END");
        while !self.bytes.len().is_multiple_of(BLOCK) {
            self.bytes.push(b' ');
        }
        self.bytes
    }
}
