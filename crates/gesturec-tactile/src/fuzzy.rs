//! Fuzzy logic: membership shapes and feature expressions.
//!
//! Takes: crisp numbers (for membership shapes) or a textual expression over
//! named membership values, e.g. `corner & points_out` or
//! `(perp_vert & !perp_vel) | (perp_vert & perp_vel)`.
//! Operators: `&` / `AND` (minimum), `|` / `OR` (maximum), `!` / `NOT`
//! (complement 1 - x), parentheses; names are `[a-z_][a-z0-9_]*`.
//! Gives: membership values in [0, 1]; parsed expressions that evaluate
//! against any name → value lookup (an unknown name reads 0, a defective sensor).
//! Must never: return a value outside [0, 1], panic on a malformed
//! expression (it is rejected with a coded error and its column), or recurse
//! without bound (length and nesting are capped: [`MAX_LEN`], [`MAX_DEPTH`]).

use crate::diag::Code;

/// 0 below `lo`, 1 above `hi`, linear in between (a rising shoulder).
pub fn ramp(x: f64, lo: f64, hi: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    if hi <= lo {
        return if x >= hi { 1.0 } else { 0.0 };
    }
    ((x - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// 1 below `lo`, 0 above `hi` (a falling shoulder).
pub fn ramp_down(x: f64, lo: f64, hi: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    1.0 - ramp(x, lo, hi)
}

/// Trapezoid: 0 outside [a, d], 1 on [b, c].
pub fn trapezoid(x: f64, a: f64, b: f64, c: f64, d: f64) -> f64 {
    ramp(x, a, b).min(ramp_down(x, c, d))
}

/// Longest expression text accepted (bytes).
pub const MAX_LEN: usize = 4096;
/// Deepest nesting accepted: parentheses and `!` / `NOT` each open one level.
pub const MAX_DEPTH: usize = 64;

/// A parsed fuzzy expression. `And` / `Or` hold all operands of a flat
/// chain (`a & b & c` is one node), so only parentheses and `NOT` nest.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Var(String),
    Const(f64),
    Not(Box<Expr>),
    And(Vec<Expr>),
    Or(Vec<Expr>),
}

impl Expr {
    pub fn eval(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> f64 {
        let v = match self {
            Expr::Var(n) => lookup(n).unwrap_or(0.0),
            Expr::Const(c) => *c,
            Expr::Not(e) => 1.0 - e.eval(lookup),
            Expr::And(es) => es.iter().map(|e| e.eval(lookup)).fold(1.0, f64::min),
            Expr::Or(es) => es.iter().map(|e| e.eval(lookup)).fold(0.0, f64::max),
        };
        if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Names the expression reads.
    pub fn vars(&self, out: &mut Vec<String>) {
        match self {
            Expr::Var(n) => {
                if !out.contains(n) {
                    out.push(n.clone())
                }
            }
            Expr::Const(_) => {}
            Expr::Not(e) => e.vars(out),
            Expr::And(es) | Expr::Or(es) => {
                for e in es {
                    e.vars(out)
                }
            }
        }
    }
}

/// Writes the expression back as text that [`parse`] reads to the same tree
/// (every chain in parentheses).
impl std::fmt::Display for Expr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Expr::Var(n) => write!(f, "{n}"),
            Expr::Const(c) => write!(f, "{c}"),
            Expr::Not(e) => write!(f, "!{e}"),
            Expr::And(es) | Expr::Or(es) => {
                let op = if matches!(self, Expr::And(_)) {
                    " & "
                } else {
                    " | "
                };
                write!(f, "(")?;
                for (i, e) in es.iter().enumerate() {
                    if i > 0 {
                        write!(f, "{op}")?;
                    }
                    write!(f, "{e}")?;
                }
                write!(f, ")")
            }
        }
    }
}

/// A rejected expression: what is wrong and where (1-based character column).
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    pub code: Code,
    pub column: usize,
    pub message: String,
}

impl std::fmt::Display for ExprError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (character {} of the expression)",
            self.message, self.column
        )
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Name(String),
    Num(f64),
    And,
    Or,
    Not,
    LParen,
    RParen,
}

fn syntax(column: usize, message: String) -> ExprError {
    ExprError {
        code: Code::ExprSyntax,
        column,
        message,
    }
}

/// Tokens with their 1-based character column.
fn lex(s: &str) -> Result<Vec<(Tok, usize)>, ExprError> {
    let mut out = Vec::new();
    let mut it = s.char_indices().peekable();
    let mut col = 0;
    // advances while `keep` holds; returns the end byte offset
    let run = |it: &mut std::iter::Peekable<std::str::CharIndices>,
               col: &mut usize,
               keep: fn(char) -> bool| {
        while let Some(&(_, c)) = it.peek() {
            if !keep(c) {
                break;
            }
            it.next();
            *col += 1;
        }
        it.peek().map_or(s.len(), |&(i, _)| i)
    };
    while let Some((st, c)) = it.next() {
        col += 1;
        let at = col;
        match c {
            c if c.is_whitespace() => {}
            '&' | '|' => {
                out.push((if c == '&' { Tok::And } else { Tok::Or }, at));
                if it.peek().map(|x| x.1) == Some(c) {
                    it.next();
                    col += 1;
                }
            }
            '!' | '~' => out.push((Tok::Not, at)),
            '(' => out.push((Tok::LParen, at)),
            ')' => out.push((Tok::RParen, at)),
            c if c.is_ascii_digit() || c == '.' => {
                let end = run(&mut it, &mut col, |c| c.is_ascii_digit() || c == '.');
                let text = &s[st..end];
                let v: f64 = text
                    .parse()
                    .map_err(|_| syntax(at, format!("bad number '{text}'")))?;
                if !(0.0..=1.0).contains(&v) {
                    return Err(syntax(
                        at,
                        format!("constant {v} is not a membership value in [0,1]"),
                    ));
                }
                out.push((Tok::Num(v), at));
            }
            c if c.is_ascii_alphabetic() || c == '_' || c == '-' => {
                let end = run(&mut it, &mut col, |c| {
                    c.is_ascii_alphanumeric() || c == '_' || c == '-'
                });
                let word = &s[st..end];
                let tok = if word.eq_ignore_ascii_case("and") {
                    Tok::And
                } else if word.eq_ignore_ascii_case("or") {
                    Tok::Or
                } else if word.eq_ignore_ascii_case("not") {
                    Tok::Not
                } else {
                    Tok::Name(
                        word.chars()
                            .map(|c| {
                                if c == '-' {
                                    '_'
                                } else {
                                    c.to_ascii_lowercase()
                                }
                            })
                            .collect(),
                    )
                };
                out.push((tok, at));
            }
            c => {
                return Err(syntax(
                    at,
                    format!("unexpected character '{}'", c.escape_debug()),
                ))
            }
        }
    }
    Ok(out)
}

/// Recursive descent whose recursion is bounded by [`MAX_DEPTH`]: every
/// level of nesting is counted before it is entered.
struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    end_col: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn col(&self) -> usize {
        self.toks.get(self.pos).map_or(self.end_col, |t| t.1)
    }
    fn deeper(&self, depth: usize) -> Result<usize, ExprError> {
        if depth >= MAX_DEPTH {
            return Err(ExprError {
                code: Code::ExprDepth,
                column: self.col(),
                message: format!(
                    "expression nests deeper than {MAX_DEPTH} levels of parentheses and NOT"
                ),
            });
        }
        Ok(depth + 1)
    }
    fn or(&mut self, depth: usize) -> Result<Expr, ExprError> {
        let mut es = vec![self.and(depth)?];
        while self.peek() == Some(&Tok::Or) {
            self.pos += 1;
            es.push(self.and(depth)?);
        }
        Ok(if es.len() == 1 {
            es.remove(0)
        } else {
            Expr::Or(es)
        })
    }
    fn and(&mut self, depth: usize) -> Result<Expr, ExprError> {
        let mut es = vec![self.unary(depth)?];
        while self.peek() == Some(&Tok::And) {
            self.pos += 1;
            es.push(self.unary(depth)?);
        }
        Ok(if es.len() == 1 {
            es.remove(0)
        } else {
            Expr::And(es)
        })
    }
    fn unary(&mut self, depth: usize) -> Result<Expr, ExprError> {
        let col = self.col();
        let leaf = match self.peek() {
            Some(Tok::Name(n)) => Some(Expr::Var(n.clone())),
            Some(Tok::Num(v)) => Some(Expr::Const(*v)),
            _ => None,
        };
        if let Some(e) = leaf {
            self.pos += 1;
            return Ok(e);
        }
        match self.peek() {
            Some(Tok::Not) => {
                let d = self.deeper(depth)?;
                self.pos += 1;
                Ok(Expr::Not(Box::new(self.unary(d)?)))
            }
            Some(Tok::LParen) => {
                let d = self.deeper(depth)?;
                self.pos += 1;
                let e = self.or(d)?;
                if self.peek() == Some(&Tok::RParen) {
                    self.pos += 1;
                    Ok(e)
                } else {
                    Err(syntax(
                        self.col(),
                        format!("missing ')' for the '(' at character {col}"),
                    ))
                }
            }
            Some(t) => Err(syntax(
                col,
                format!("expected a name, a constant, '!' or '(', found {}", show(t)),
            )),
            None => Err(syntax(col, "expression ends too early".into())),
        }
    }
}

fn show(t: &Tok) -> String {
    match t {
        Tok::Name(n) => format!("'{n}'"),
        Tok::Num(v) => format!("{v}"),
        Tok::And => "'&'".into(),
        Tok::Or => "'|'".into(),
        Tok::Not => "'!'".into(),
        Tok::LParen => "'('".into(),
        Tok::RParen => "')'".into(),
    }
}

/// Parses a fuzzy expression (at most [`MAX_LEN`] bytes, nesting at most [`MAX_DEPTH`]).
pub fn parse(s: &str) -> Result<Expr, ExprError> {
    if s.len() > MAX_LEN {
        return Err(ExprError {
            code: Code::ExprLength,
            column: 1,
            message: format!(
                "expression is {} bytes long, more than the cap of {MAX_LEN}",
                s.len()
            ),
        });
    }
    let toks = lex(s)?;
    if toks.is_empty() {
        return Err(syntax(1, "empty expression".into()));
    }
    let end_col = s.chars().count() + 1;
    let mut p = Parser {
        toks,
        pos: 0,
        end_col,
    };
    let e = p.or(0)?;
    if let Some(t) = p.peek() {
        return Err(syntax(
            p.col(),
            format!("unexpected {} after a complete expression", show(t)),
        ));
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes() {
        assert_eq!(ramp(0.0, 1.0, 2.0), 0.0);
        assert_eq!(ramp(1.5, 1.0, 2.0), 0.5);
        assert_eq!(ramp(3.0, 1.0, 2.0), 1.0);
        assert_eq!(ramp_down(1.5, 1.0, 2.0), 0.5);
        assert_eq!(trapezoid(5.0, 0.0, 1.0, 4.0, 6.0), 0.5);
        assert_eq!(ramp(f64::NAN, 0.0, 1.0), 0.0);
    }

    use std::collections::BTreeMap;

    fn eval_map(e: &Expr, m: &BTreeMap<String, f64>) -> f64 {
        e.eval(&|n| m.get(n).copied())
    }

    #[test]
    fn and_or_not() {
        let mut m = BTreeMap::new();
        m.insert("a".to_string(), 0.8);
        m.insert("b".to_string(), 0.3);
        let e = parse("a & !b").unwrap();
        assert!((eval_map(&e, &m) - 0.7).abs() < 1e-12);
        let e = parse("(a AND b) OR NOT a").unwrap();
        assert!((eval_map(&e, &m) - 0.3).abs() < 1e-12);
        let e = parse("perp-vert & missing").unwrap();
        assert_eq!(eval_map(&e, &m), 0.0);
        let e = parse("a | b & 0.1").unwrap(); // & binds tighter
        assert!((eval_map(&e, &m) - 0.8).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_expressions() {
        for bad in ["", "a &", "(a", "a b", "a + b", "2.5", "a )"] {
            assert_eq!(parse(bad).unwrap_err().code, Code::ExprSyntax, "{bad}");
        }
        let e = parse("a & (b | )").unwrap_err();
        assert_eq!(e.column, 10, "{e}");
    }

    #[test]
    fn deep_and_long_expressions_are_capped_not_overflowed() {
        let deep = format!("{}a{}", "(".repeat(100_000), ")".repeat(100_000));
        assert_eq!(parse(&deep).unwrap_err().code, Code::ExprLength);
        let nots = format!("{}a", "!".repeat(100_000));
        assert_eq!(parse(&nots).unwrap_err().code, Code::ExprLength);
        let chain = vec!["a"; 100_000].join("&");
        assert_eq!(parse(&chain).unwrap_err().code, Code::ExprLength);
        // under the length cap the nesting cap holds
        let e = parse(&format!(
            "{}a{}",
            "(".repeat(MAX_DEPTH + 1),
            ")".repeat(MAX_DEPTH + 1)
        ))
        .unwrap_err();
        assert_eq!((e.code, e.column), (Code::ExprDepth, MAX_DEPTH + 1));
        assert_eq!(
            parse(&format!("{}a", "NOT ".repeat(MAX_DEPTH + 1)))
                .unwrap_err()
                .code,
            Code::ExprDepth
        );
        assert!(parse(&format!(
            "{}a{}",
            "(".repeat(MAX_DEPTH),
            ")".repeat(MAX_DEPTH)
        ))
        .is_ok());
        // a flat chain is one node, however long
        let chain = vec!["a"; 1000].join("&");
        assert!(matches!(parse(&chain).unwrap(), Expr::And(v) if v.len() == 1000));
    }

    /// Property tests over seeded random inputs (the crate's own generator).
    mod props {
        use super::super::*;
        use rand::rngs::ChaCha8Rng;
        use rand::{RngExt, SeedableRng};

        const NAMES: [&str; 6] = [
            "corner",
            "points_out",
            "q1",
            "perp_vert",
            "long",
            "confusion",
        ];

        fn random_expr(r: &mut ChaCha8Rng, depth: usize) -> Expr {
            let pick = if depth == 0 {
                r.random_range(0..2)
            } else {
                r.random_range(0..5)
            };
            match pick {
                0 => Expr::Var(NAMES[r.random_range(0..NAMES.len())].to_string()),
                1 => Expr::Const([0.0, 0.25, 0.5, 1.0][r.random_range(0..4)]),
                2 => Expr::Not(Box::new(random_expr(r, depth - 1))),
                k => {
                    let n = r.random_range(2..5);
                    let es = (0..n).map(|_| random_expr(r, depth - 1)).collect();
                    if k == 3 {
                        Expr::And(es)
                    } else {
                        Expr::Or(es)
                    }
                }
            }
        }

        fn random_lookup(r: &mut ChaCha8Rng) -> Vec<(String, f64)> {
            NAMES
                .iter()
                .map(|n| (n.to_string(), r.random_range(0.0..=1.0)))
                .collect()
        }

        #[test]
        fn printed_expressions_parse_back_to_the_same_tree() {
            let mut r = ChaCha8Rng::seed_from_u64(11);
            for _ in 0..3000 {
                let e = random_expr(&mut r, 6);
                let text = e.to_string();
                let back = parse(&text).unwrap_or_else(|err| panic!("{text}: {err}"));
                assert_eq!(back, e, "{text}");
                let m = random_lookup(&mut r);
                let v = e.eval(&|n| m.iter().find(|(k, _)| k == n).map(|x| x.1));
                assert!((0.0..=1.0).contains(&v), "{text} = {v}");
            }
        }

        #[test]
        fn any_text_is_parsed_or_rejected_with_a_column_inside_it() {
            let mut r = ChaCha8Rng::seed_from_u64(12);
            let pieces = [
                "(",
                ")",
                "!",
                "~",
                "&",
                "&&",
                "|",
                "||",
                "AND",
                "or",
                "NOT",
                " ",
                "corner",
                "q1",
                "0.5",
                "1",
                "2",
                "1.2.3",
                ".",
                "-",
                "_x",
                "é",
                "\u{0}",
                "+",
                "\n",
                "points-out",
            ];
            for _ in 0..20_000 {
                let n = r.random_range(0..40);
                let text: String = (0..n)
                    .map(|_| pieces[r.random_range(0..pieces.len())])
                    .collect();
                match parse(&text) {
                    Ok(e) => assert_eq!(parse(&e.to_string()).as_ref(), Ok(&e), "{text}"),
                    Err(err) => {
                        let len = text.chars().count();
                        assert!(err.column >= 1 && err.column <= len + 1, "{text}: {err}");
                    }
                }
            }
        }

        #[test]
        fn nesting_is_accepted_exactly_up_to_the_cap() {
            let mut r = ChaCha8Rng::seed_from_u64(13);
            for _ in 0..500 {
                let parens = r.random_range(0..80);
                let nots = r.random_range(0..80);
                let text = format!(
                    "{}{}q1{}",
                    "(".repeat(parens),
                    "!".repeat(nots),
                    ")".repeat(parens)
                );
                let ok = parse(&text).is_ok();
                assert_eq!(
                    ok,
                    parens + nots <= MAX_DEPTH,
                    "{parens} parens, {nots} nots"
                );
            }
        }
    }
}
