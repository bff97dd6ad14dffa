//! Fuzzy logic: membership shapes and feature expressions.
//!
//! Takes: crisp numbers (for membership shapes) or a textual expression over
//! named membership values, e.g. `corner & points_out` or
//! `(perp_vert & !perp_vel) | (perp_vert & perp_vel)`.
//! Operators: `&` / `AND` (minimum), `|` / `OR` (maximum), `!` / `NOT`
//! (complement 1 - x), parentheses; names are `[a-z_][a-z0-9_]*`.
//! Gives: membership values in [0, 1]; parsed expressions that evaluate
//! against any name → value lookup (an unknown name reads 0, a defective sensor).
//! Must never: return a value outside [0, 1], or panic on a malformed expression
//! (it is rejected with a message instead).

use std::collections::BTreeMap;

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

/// A parsed fuzzy expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Var(String),
    Const(f64),
    Not(Box<Expr>),
    And(Box<Expr>, Box<Expr>),
    Or(Box<Expr>, Box<Expr>),
}

impl Expr {
    pub fn eval(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> f64 {
        let v = match self {
            Expr::Var(n) => lookup(n).unwrap_or(0.0),
            Expr::Const(c) => *c,
            Expr::Not(e) => 1.0 - e.eval(lookup),
            Expr::And(a, b) => a.eval(lookup).min(b.eval(lookup)),
            Expr::Or(a, b) => a.eval(lookup).max(b.eval(lookup)),
        };
        if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    pub fn eval_map(&self, m: &BTreeMap<String, f64>) -> f64 {
        self.eval(&|n| m.get(n).copied())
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
            Expr::And(a, b) | Expr::Or(a, b) => {
                a.vars(out);
                b.vars(out)
            }
        }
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

fn lex(s: &str) -> Result<Vec<Tok>, String> {
    let mut out = Vec::new();
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if c == '&' {
            out.push(Tok::And);
            i += 1;
            if i < chars.len() && chars[i] == '&' {
                i += 1;
            }
        } else if c == '|' {
            out.push(Tok::Or);
            i += 1;
            if i < chars.len() && chars[i] == '|' {
                i += 1;
            }
        } else if c == '!' || c == '~' {
            out.push(Tok::Not);
            i += 1;
        } else if c == '(' {
            out.push(Tok::LParen);
            i += 1;
        } else if c == ')' {
            out.push(Tok::RParen);
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let st = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            let text: String = chars[st..i].iter().collect();
            let v: f64 = text
                .parse()
                .map_err(|_| format!("bad number '{text}' in expression"))?;
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("constant {v} is not a membership value in [0,1]"));
            }
            out.push(Tok::Num(v));
        } else if c.is_ascii_alphabetic() || c == '_' || c == '-' {
            let st = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_' || chars[i] == '-') {
                i += 1;
            }
            let word: String = chars[st..i].iter().collect();
            let word = word.replace('-', "_");
            match word.to_ascii_uppercase().as_str() {
                "AND" => out.push(Tok::And),
                "OR" => out.push(Tok::Or),
                "NOT" => out.push(Tok::Not),
                _ => out.push(Tok::Name(word.to_ascii_lowercase())),
            }
        } else {
            return Err(format!("unexpected character '{c}' in expression"));
        }
    }
    Ok(out)
}

struct Parser {
    toks: Vec<Tok>,
    pos: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos)
    }
    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).cloned();
        self.pos += 1;
        t
    }
    fn or(&mut self) -> Result<Expr, String> {
        let mut e = self.and()?;
        while self.peek() == Some(&Tok::Or) {
            self.pos += 1;
            let r = self.and()?;
            e = Expr::Or(Box::new(e), Box::new(r));
        }
        Ok(e)
    }
    fn and(&mut self) -> Result<Expr, String> {
        let mut e = self.unary()?;
        while self.peek() == Some(&Tok::And) {
            self.pos += 1;
            let r = self.unary()?;
            e = Expr::And(Box::new(e), Box::new(r));
        }
        Ok(e)
    }
    fn unary(&mut self) -> Result<Expr, String> {
        match self.next() {
            Some(Tok::Not) => Ok(Expr::Not(Box::new(self.unary()?))),
            Some(Tok::LParen) => {
                let e = self.or()?;
                match self.next() {
                    Some(Tok::RParen) => Ok(e),
                    _ => Err("missing ')'".into()),
                }
            }
            Some(Tok::Name(n)) => Ok(Expr::Var(n)),
            Some(Tok::Num(v)) => Ok(Expr::Const(v)),
            Some(t) => Err(format!("unexpected {t:?}")),
            None => Err("expression ends too early".into()),
        }
    }
}

/// Parses a fuzzy expression.
pub fn parse(s: &str) -> Result<Expr, String> {
    let toks = lex(s)?;
    if toks.is_empty() {
        return Err("empty expression".into());
    }
    let mut p = Parser { toks, pos: 0 };
    let e = p.or()?;
    if p.pos != p.toks.len() {
        return Err(format!("trailing input in expression '{s}'"));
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

    #[test]
    fn and_or_not() {
        let mut m = BTreeMap::new();
        m.insert("a".to_string(), 0.8);
        m.insert("b".to_string(), 0.3);
        let e = parse("a & !b").unwrap();
        assert!((e.eval_map(&m) - 0.7).abs() < 1e-12);
        let e = parse("(a AND b) OR NOT a").unwrap();
        assert!((e.eval_map(&m) - 0.3).abs() < 1e-12);
        let e = parse("perp-vert & missing").unwrap();
        assert_eq!(e.eval_map(&m), 0.0);
        let e = parse("a | b & 0.1").unwrap(); // & binds tighter
        assert!((e.eval_map(&m) - 0.8).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_expressions() {
        for bad in ["", "a &", "(a", "a b", "a + b", "2.5", "a )"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }
}
