//! Lexing and recursive-descent parsing into [`Expr`] trees.

use crate::{Expr, Func, ParseError, Symbols, MAX_DEPTH};

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
}

fn lex(src: &str) -> Result<Vec<(Tok, usize, String)>, ParseError> {
    let b = src.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && i + 1 < b.len() && (b[i + 1] as char).is_ascii_digit())
        {
            let start = i;
            while i < b.len() && ((b[i] as char).is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let save = i;
                i += 1;
                if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                    i += 1;
                }
                if i < b.len() && (b[i] as char).is_ascii_digit() {
                    while i < b.len() && (b[i] as char).is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            let text = &src[start..i];
            let v: f64 = text.parse().map_err(|_| ParseError {
                message: "malformed number".into(),
                token: text.into(),
                position: start,
            })?;
            // Rust reads 1e400 as infinity; say so here rather than as a non-finite
            // derivative at the first step.
            if !v.is_finite() {
                return Err(ParseError {
                    message: "number out of range (larger than 1.8e308)".into(),
                    token: text.into(),
                    position: start,
                });
            }
            out.push((Tok::Num(v), start, text.to_string()));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && ((b[i] as char).is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((
                Tok::Ident(src[start..i].to_string()),
                start,
                src[start..i].to_string(),
            ));
        } else if "+-*/^(),".contains(c) {
            out.push((Tok::Op(c), i, c.to_string()));
            i += 1;
        } else {
            let ch = src[i..].chars().next().unwrap_or('?');
            return Err(ParseError {
                message: "unexpected character".into(),
                token: ch.to_string(),
                position: i,
            });
        }
    }
    Ok(out)
}

/// `src` as a tree (not yet simplified), its names resolved against `vars`.
/// The names in `src` that are not calls (not followed by `(`), in order of first
/// appearance, each once; empty if `src` does not lex (the parse reports that).
pub(crate) fn free_names(src: &str) -> Vec<String> {
    let Ok(toks) = lex(src) else {
        return Vec::new();
    };
    let mut out: Vec<String> = Vec::new();
    for (k, (t, _, _)) in toks.iter().enumerate() {
        if let Tok::Ident(name) = t {
            let call = matches!(toks.get(k + 1), Some((Tok::Op('('), _, _)));
            if !call && !out.contains(name) {
                out.push(name.clone());
            }
        }
    }
    out
}

pub(crate) fn parse(src: &str, vars: &Symbols) -> Result<Expr, ParseError> {
    let toks = lex(src)?;
    let mut p = Parser {
        toks,
        pos: 0,
        vars,
        end: src.len(),
    };
    if p.toks.is_empty() {
        return Err(p.err("empty expression"));
    }
    let (e, _) = p.expr(0)?;
    if p.pos < p.toks.len() {
        return Err(p.err("unexpected token after a complete expression"));
    }
    Ok(e)
}

struct Parser<'a> {
    toks: Vec<(Tok, usize, String)>,
    pos: usize,
    vars: &'a Symbols,
    end: usize,
}

/// A subtree and its depth (a leaf is 1), which [`MAX_DEPTH`] bounds.
type Node = (Expr, usize);

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn err(&self, message: impl Into<String>) -> ParseError {
        match self.toks.get(self.pos) {
            Some((_, p, s)) => ParseError {
                message: message.into(),
                token: s.clone(),
                position: *p,
            },
            None => ParseError {
                message: message.into(),
                token: String::new(),
                position: self.end,
            },
        }
    }
    /// Refuses a tree deeper than [`MAX_DEPTH`] at the token that makes it so, before
    /// it is built any deeper (every later pass recurses over the tree).
    fn deeper(&self, depth: usize) -> Result<usize, ParseError> {
        if depth > MAX_DEPTH {
            return Err(self.err(format!(
                "the expression nests deeper than {MAX_DEPTH} levels (each operator of a \
                 chain such as a+b+c, each parenthesis, unary minus and function call is \
                 a level)"
            )));
        }
        Ok(depth)
    }
    fn expect(&mut self, c: char) -> Result<(), ParseError> {
        if self.peek() == Some(&Tok::Op(c)) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.err(format!("expected '{c}'")))
        }
    }
    /// Sums and differences of terms, left-associative. `level` is the depth of the
    /// tree above this subexpression.
    fn expr(&mut self, level: usize) -> Result<Node, ParseError> {
        self.chain(['+', '-'], Self::term, level)
    }
    /// Products and quotients of factors, left-associative.
    fn term(&mut self, level: usize) -> Result<Node, ParseError> {
        self.chain(['*', '/'], Self::unary, level)
    }
    /// `next (op next)*` for the two operators `ops` of one precedence level, folded
    /// to the left: each operator deepens the tree by one.
    fn chain(
        &mut self, ops: [char; 2], next: fn(&mut Self, usize) -> Result<Node, ParseError>,
        level: usize,
    ) -> Result<Node, ParseError> {
        let (mut a, mut depth) = next(self, level)?;
        while let Some(&Tok::Op(c)) = self.peek() {
            if !ops.contains(&c) {
                break;
            }
            self.pos += 1;
            let (r, dr) = next(self, level + 1)?;
            depth = self.deeper(depth.max(dr) + 1)?;
            let (l, r) = (Box::new(a), Box::new(r));
            a = match c {
                '+' => Expr::Add(l, r),
                '-' => Expr::Sub(l, r),
                '*' => Expr::Mul(l, r),
                _ => Expr::Div(l, r),
            };
        }
        Ok((a, depth))
    }
    fn unary(&mut self, level: usize) -> Result<Node, ParseError> {
        match self.peek() {
            Some(Tok::Op('-')) => {
                self.deeper(level + 1)?;
                self.pos += 1;
                let (a, d) = self.unary(level + 1)?;
                Ok((Expr::Neg(a.into()), self.deeper(d + 1)?))
            }
            Some(Tok::Op('+')) => {
                self.deeper(level + 1)?;
                self.pos += 1;
                self.unary(level + 1)
            }
            _ => self.power(level),
        }
    }
    fn power(&mut self, level: usize) -> Result<Node, ParseError> {
        let (base, db) = self.primary(level)?;
        if self.peek() == Some(&Tok::Op('^')) {
            self.deeper(level + 1)?;
            self.pos += 1;
            // Right-associative, and binds tighter than unary minus on its left:
            // -x^2 = -(x^2), 2^-1 = 0.5.
            let (exp, de) = self.unary(level + 1)?;
            let depth = self.deeper(db.max(de) + 1)?;
            return Ok((Expr::Pow(base.into(), exp.into()), depth));
        }
        Ok((base, db))
    }
    fn primary(&mut self, level: usize) -> Result<Node, ParseError> {
        let Some((tok, _, text)) = self.toks.get(self.pos).cloned() else {
            return Err(self.err("unexpected end of expression"));
        };
        match tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok((Expr::Num(v), 1))
            }
            Tok::Op('(') => {
                // A parenthesis adds no node, but it does add the parser's own
                // recursion, which the same limit bounds.
                self.deeper(level + 1)?;
                self.pos += 1;
                let e = self.expr(level + 1)?;
                self.expect(')')?;
                Ok(e)
            }
            Tok::Ident(name) => {
                if self.toks.get(self.pos + 1).map(|t| &t.0) == Some(&Tok::Op('(')) {
                    let Some((f, arity)) = Func::by_name(&name) else {
                        return Err(self.err(format!("unknown function '{name}'")));
                    };
                    self.deeper(level + 1)?;
                    self.pos += 2;
                    let (first, mut depth) = self.expr(level + 1)?;
                    let mut args = vec![first];
                    while self.peek() == Some(&Tok::Op(',')) {
                        self.pos += 1;
                        let (a, d) = self.expr(level + 1)?;
                        depth = depth.max(d);
                        args.push(a);
                    }
                    if args.len() != arity {
                        return Err(self.err(format!(
                            "{name} takes {arity} argument(s), got {}",
                            args.len()
                        )));
                    }
                    self.expect(')')?;
                    let depth = self.deeper(depth + 1)?;
                    return Ok((Expr::Call(f, args), depth));
                }
                if let Some(i) = self.vars.index(&name) {
                    self.pos += 1;
                    return Ok((Expr::Var(i), 1));
                }
                if name == "pi" {
                    self.pos += 1;
                    return Ok((Expr::Num(std::f64::consts::PI), 1));
                }
                Err(self.err(format!("unknown variable '{name}'")))
            }
            Tok::Op(_) => Err(ParseError {
                message: "unexpected operator".into(),
                token: text,
                position: self.toks[self.pos].1,
            }),
        }
    }
}
