//! Error type of the library.
//!
//! Every error carries a one-line message naming the file, line, field or value at fault; file
//! errors keep the underlying [`std::io::Error`] as their source. Library messages name fields and
//! values, never a command-line flag: a front end adds its own context with [`Error::context`].

use std::fmt;
use std::sync::Arc;

/// What went wrong, with a message meant for a person.
#[derive(Debug, Clone)]
pub enum Error {
    /// The input (file, field, value) is malformed or out of its domain.
    Input(String),
    /// A numerical procedure (e.g. forward-kinematics Newton iterations) failed to converge.
    NoConvergence(String),
    /// An output (a figure, a page) could not be produced.
    Output(String),
    /// A file could not be read or written.
    Io {
        /// The file (as given).
        path: String,
        /// What was attempted: `read`, `write`, `create`, `rename`.
        action: &'static str,
        /// The operating system's error.
        source: Arc<std::io::Error>,
    },
    /// The computation was asked to stop ([`crate::interrupt`]).
    Interrupted,
    /// A request ([`crate::request`]) names a field whose value cannot be used.
    Request(RequestError),
}

/// What is wrong with one field of a request: its path in the request's JSON (`limits.tolerance`,
/// `builds`), the value given, and why it cannot be used. Front ends show the field under their
/// own name for it (a command-line flag, a keyword argument); a server answers it as JSON.
#[derive(
    Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
pub struct RequestError {
    /// The field's path in the request.
    pub field: String,
    /// The value given, as text (empty when the field is missing or the fault is elsewhere).
    pub value: String,
    /// Why it cannot be used.
    pub reason: String,
}

impl RequestError {
    /// A fault of `field` with `value`.
    pub fn new(
        field: impl Into<String>,
        value: impl fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        RequestError {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// A fault of `field` that a lower layer reported as `error`.
    pub fn from_error(field: impl Into<String>, value: impl fmt::Display, error: &Error) -> Self {
        RequestError::new(field, value, error.to_string())
    }

    /// The message with the field shown as `name` (e.g. `--builds` or `builds=`).
    pub fn message_as(&self, name: &str) -> String {
        if self.value.is_empty() {
            format!("{name}: {}", self.reason)
        } else {
            format!("{name}: {}, got {}", self.reason, self.value)
        }
    }
}

impl fmt::Display for RequestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message_as(&self.field))
    }
}

impl From<serde_json::Error> for Error {
    /// A request or answer that is not the JSON its type reads.
    fn from(e: serde_json::Error) -> Self {
        Error::Input(format!("JSON: {e}"))
    }
}

impl From<RequestError> for Error {
    fn from(e: RequestError) -> Self {
        Error::Request(e)
    }
}

impl Error {
    /// Shorthand for [`Error::Input`].
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
    }

    /// A path refused by the file confinement ([`crate::files`], field
    /// [`REFUSED_PATH_FIELD`]) as the request field that named it (e.g. `exercise`); any other
    /// error unchanged.
    pub fn in_field(self, field: &str) -> Self {
        match self {
            Error::Request(mut r) if r.field == REFUSED_PATH_FIELD => {
                r.field = field.to_string();
                Error::Request(r)
            }
            e => e,
        }
    }

    /// A file error on `path`.
    pub fn io(path: impl fmt::Display, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_string(),
            action,
            source: Arc::new(source),
        }
    }

    /// The same error with `prefix: ` in front of its message (a file error keeps its path).
    pub fn context(self, prefix: impl fmt::Display) -> Self {
        match self {
            Error::Input(m) => Error::Input(format!("{prefix}: {m}")),
            Error::NoConvergence(m) => Error::NoConvergence(format!("{prefix}: {m}")),
            Error::Output(m) => Error::Output(format!("{prefix}: {m}")),
            io @ Error::Io { .. } => io,
            Error::Interrupted => Error::Interrupted,
            Error::Request(r) => Error::Request(RequestError {
                reason: format!("{prefix}: {}", r.reason),
                ..r
            }),
        }
    }

    /// The process exit code for this error (always 2: the run could not answer the question).
    pub fn exit_code(&self) -> i32 {
        2
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(m) | Error::NoConvergence(m) | Error::Output(m) => write!(f, "{m}"),
            Error::Interrupted => write!(f, "interrupted"),
            Error::Request(r) => write!(f, "{r}"),
            Error::Io {
                path,
                action,
                source,
            } => write!(f, "{path}: cannot {action}: {source}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// A value quoted for a message, with invisible characters (byte-order marks, NULs, control
/// characters) shown as escapes so the user sees what is wrong.
pub(crate) fn quoted(s: &str) -> String {
    let mut out = String::from("'");
    for c in s.chars() {
        if c.is_control()
            || matches!(
                c,
                '\u{feff}' | '\u{200b}'..='\u{200f}' | '\u{2028}' | '\u{2029}'
            )
        {
            out.push_str(&c.escape_unicode().to_string());
        } else {
            out.push(c);
        }
    }
    out.push('\'');
    out
}

/// Refuse control characters (NUL, ANSI escapes, …) in a text read from a file that is printed
/// later (a name, a description): they would reach the terminal raw.
pub(crate) fn refuse_control_chars(field: &str, s: &str) -> Result<()> {
    match s.char_indices().find(|(_, c)| c.is_control()) {
        None => Ok(()),
        Some((i, c)) => Err(Error::input(format!(
            "{field}: holds the control character U+{:04X} at byte {i}: names and descriptions \
             are printed, so only printable text is taken",
            c as u32
        ))),
    }
}

/// Refuse arrays of the wrong length in a TOML text: `parsed` is what the text deserialized to;
/// serde reads a fixed-size array from the first items and drops the rest, so every array of
/// the text is compared with the same key of `parsed` written back.
pub(crate) fn check_toml_array_lengths<T: serde::Serialize>(
    text: &str,
    source: &str,
    parsed: &T,
) -> Result<()> {
    fn walk(given: &toml::Table, back: &toml::Table, path: &str, source: &str) -> Result<()> {
        for (key, value) in given {
            let here = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            match (value, back.get(key)) {
                (toml::Value::Array(a), Some(toml::Value::Array(b))) => {
                    if a.len() != b.len() {
                        return Err(Error::input(format!(
                            "{source}: {here}: {} items, expected {}",
                            a.len(),
                            b.len()
                        )));
                    }
                    for (k, (x, y)) in a.iter().zip(b).enumerate() {
                        if let (toml::Value::Table(x), toml::Value::Table(y)) = (x, y) {
                            walk(x, y, &format!("{here}[{k}]"), source)?;
                        }
                    }
                }
                (toml::Value::Table(x), Some(toml::Value::Table(y))) => walk(x, y, &here, source)?,
                _ => {}
            }
        }
        Ok(())
    }
    let (Ok(given), Ok(back)) = (text.parse::<toml::Table>(), toml::Table::try_from(parsed)) else {
        return Ok(());
    };
    walk(&given, &back, "", source)
}

/// The field of a path the file confinement refused, until the request part that named it
/// relabels it ([`Error::in_field`]).
pub const REFUSED_PATH_FIELD: &str = "path";

/// Largest input file read (bytes): a lab recording of a whole day at 100 Hz is under 300 MB.
pub const MAX_INPUT_BYTES: u64 = 512 * 1024 * 1024;

/// The 1-based line and column of a byte offset of `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut cut = offset.min(text.len());
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    let upto = &text[..cut];
    let line = upto.matches('\n').count() + 1;
    let column = upto.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// One-line message from a TOML error: `source:line:column: [key: ]message`, naming the key of
/// the offending line when the parser's message does not.
pub(crate) fn toml_error(text: &str, source: &str, e: &toml::de::Error) -> Error {
    let message = e.message().trim().replace('\n', " ");
    let Some(span) = e.span() else {
        return Error::input(format!("{source}: {message}"));
    };
    let (line, column) = line_column(text, span.start);
    let key = text
        .lines()
        .nth(line - 1)
        .and_then(|l| l.split_once('='))
        .map(|(k, _)| k.trim().trim_matches('"'))
        .filter(|k| !k.is_empty() && !k.starts_with(['[', '#']));
    match key {
        Some(k) if !message.contains(&format!("`{k}`")) => {
            Error::input(format!("{source}:{line}:{column}: {k}: {message}"))
        }
        _ => Error::input(format!("{source}:{line}:{column}: {message}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn io_errors_keep_their_source_and_name_the_file() {
        let e = Error::io(
            "/no/such/file.toml",
            "read",
            std::io::Error::from(std::io::ErrorKind::NotFound),
        );
        assert!(
            e.to_string()
                .starts_with("/no/such/file.toml: cannot read:"),
            "{e}"
        );
        let src = std::error::Error::source(&e).expect("an io source");
        let io = src.downcast_ref::<std::io::Error>().unwrap();
        assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
        assert_eq!(e.clone().context("ignored").to_string(), e.to_string());
        let i = Error::input("bad value").context("robot.toml");
        assert_eq!(i.to_string(), "robot.toml: bad value");
        assert_eq!(i.exit_code(), 2);
    }
}
