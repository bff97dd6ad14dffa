//! Line and column of byte offsets in a script, from an index built once.
//!
//! Takes: a script's text.
//! Gives: [`LineIndex`]: 1-based (line, column) of any byte offset in
//! O(log lines) (columns count characters, as `diagnostics::line_col` does),
//! so annotating every span of a program is linear in the script.
//! Must never: disagree with `diagnostics::line_col`.

/// The start of every line, and whether the line is plain ASCII.
pub struct LineIndex<'a> {
    text: &'a str,
    starts: Vec<usize>,
    ascii: Vec<bool>,
}

impl<'a> LineIndex<'a> {
    pub fn new(text: &'a str) -> LineIndex<'a> {
        let mut starts = vec![0];
        let mut ascii = vec![true];
        for (i, b) in text.bytes().enumerate() {
            if b == b'\n' {
                starts.push(i + 1);
                ascii.push(true);
            } else if b >= 0x80 {
                *ascii.last_mut().unwrap_or(&mut true) = false;
            }
        }
        LineIndex {
            text,
            starts,
            ascii,
        }
    }

    /// 1-based line and column of a byte offset (clamped to the text).
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while offset > 0 && !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self.starts.partition_point(|&s| s <= offset) - 1;
        let start = self.starts[line];
        let col = if self.ascii[line] {
            offset - start
        } else {
            self.text[start..offset].chars().count()
        };
        (line + 1, col + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_scan() {
        let text = "point @a\n  point (0.5, 0.1)   # é ünïcode\nend\n\nloop";
        let idx = LineIndex::new(text);
        for off in 0..=text.len() + 2 {
            assert_eq!(
                idx.line_col(off),
                crate::diagnostics::line_col(text, off),
                "offset {off}"
            );
        }
    }
}
