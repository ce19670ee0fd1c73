//! What a name or a free text may hold, wherever the server takes one (users, tokens, frames,
//! layouts and their markers, descriptions, reasons). Names are what exports, vendor programs
//! and file names carry; texts are what people read on screens. A leaf: it imports nothing.

use std::fmt;

/// A name: 1 to `max_chars` ASCII letters, digits, `-`, `_` or `.`, beginning with a letter
/// or a digit (so never a spreadsheet formula, a hidden file or an option).
pub fn is_name(value: &str, max_chars: usize) -> bool {
    let mut chars = value.chars();
    let first_ok = chars.next().is_some_and(|c| c.is_ascii_alphanumeric());
    first_ok
        && value.len() <= max_chars
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// The rule of [`is_name`] in words, for messages and hints.
pub fn name_rule(max_chars: usize) -> String {
    format!(
        "1 to {max_chars} letters (A–Z, a–z), digits, '-', '_' or '.', beginning with a letter \
         or a digit, no spaces"
    )
}

/// Why a free text was refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TextProblem {
    Empty,
    TooLong {
        chars: usize,
        max_chars: usize,
    },
    /// A control or an invisible direction character (U+202E before "nimda" shows it as "admin").
    Hidden(char),
}

impl fmt::Display for TextProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TextProblem::Empty => f.write_str("is empty"),
            TextProblem::TooLong { chars, max_chars } => {
                write!(f, "has {chars} characters (at most {max_chars})")
            }
            TextProblem::Hidden(c) => write!(
                f,
                "contains the invisible character U+{:04X}; type it again without it",
                u32::from(*c)
            ),
        }
    }
}

/// A free text, trimmed: 1 to `max_chars` characters, none of them a control character or
/// one that reorders or hides text.
pub fn check_text(value: &str, max_chars: usize) -> Result<&str, TextProblem> {
    let text = value.trim();
    if text.is_empty() {
        return Err(TextProblem::Empty);
    }
    let chars = text.chars().count();
    if chars > max_chars {
        return Err(TextProblem::TooLong { chars, max_chars });
    }
    if let Some(c) = text.chars().find(|c| is_hidden(*c)) {
        return Err(TextProblem::Hidden(c));
    }
    Ok(text)
}

/// Control characters, and the format characters that reorder or hide what is shown: the
/// bidirectional embeddings, overrides, isolates and marks, zero-width characters, the BOM.
fn is_hidden(c: char) -> bool {
    c.is_control()
        || matches!(c,
            '\u{200B}'..='\u{200F}'
            | '\u{202A}'..='\u{202E}'
            | '\u{2060}'..='\u{2069}'
            | '\u{061C}'
            | '\u{FEFF}')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_plain_and_begin_with_a_letter_or_digit() {
        for good in ["table-A", "anna.meier", "P1", "op_2", "9x"] {
            assert!(is_name(good, 40), "{good}");
        }
        for bad in [
            "",
            "=HYPERLINK(1)",
            "+1",
            "-rf",
            "@x",
            ".hidden",
            "a b",
            "<b>x</b>",
            "\u{202E}nimda",
            "ä",
        ] {
            assert!(!is_name(bad, 40), "{bad:?}");
        }
        assert!(is_name(&"a".repeat(40), 40));
        assert!(!is_name(&"a".repeat(41), 40));
    }

    #[test]
    fn texts_refuse_what_hides_or_reorders_and_say_their_limit() {
        assert_eq!(
            check_text("  Assembly table A  ", 200),
            Ok("Assembly table A")
        );
        assert_eq!(
            check_text("Tisch für Baugruppe Ä", 200),
            Ok("Tisch für Baugruppe Ä")
        );
        assert_eq!(check_text("   ", 200), Err(TextProblem::Empty));
        assert_eq!(
            check_text(&"x".repeat(10_240), 200),
            Err(TextProblem::TooLong {
                chars: 10_240,
                max_chars: 200
            })
        );
        assert_eq!(
            check_text("\u{202E}nimda", 200),
            Err(TextProblem::Hidden('\u{202E}'))
        );
        assert_eq!(check_text("a\u{0}b", 200), Err(TextProblem::Hidden('\0')));
        assert_eq!(
            TextProblem::Hidden('\u{202E}').to_string(),
            "contains the invisible character U+202E; type it again without it"
        );
    }
}
