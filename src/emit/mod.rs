//! Emitters: the robot-program IR as text for robots and for people.
//!
//! Takes: an [`crate::ir::Program`] (spans annotated with lines when the
//! script text was known).
//! Gives: BehaviorTree.CPP v4 XML ([`bt`], documented in `docs/bt.md`) and a
//! readable listing with the resolved objects and positions ([`listing`]).
//! Must never: resolve or check anything (the IR is final), or emit XML that
//! is not well-formed.

pub mod bt;
pub mod listing;

/// Escapes text for an XML or HTML attribute value: the five markup characters as
/// entities, and every control character but the tab as a space (XML 1.0 forbids them,
/// and an attribute would normalise a line break to a space anyway).
pub fn escape_attribute(s: &str) -> String {
    escape_markup(s, false)
}

/// Escapes text for XML or HTML element content (a `<pre>` block too): the five markup
/// characters as entities; line breaks and tabs are kept, other control characters become
/// spaces.
pub fn escape_text(s: &str) -> String {
    escape_markup(s, true)
}

fn escape_markup(s: &str, keep_lines: bool) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '\n' | '\r' if keep_lines => out.push(c),
            c if (c as u32) < 0x20 && c != '\t' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// `0.4` → `0.400`: positions in emitted text, millimetre precision.
pub(crate) fn m(v: f64) -> String {
    let s = format!("{v:.3}");
    if s == "-0.000" {
        "0.000".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_markup_escape_for_attributes_and_text() {
        let s = "<a href=\"x\">&'\tb\nc\u{1}";
        assert_eq!(
            escape_attribute(s),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;\tb c "
        );
        assert_eq!(
            escape_text(s),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;\tb\nc "
        );
    }
}
