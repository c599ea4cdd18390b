//! Lexing and recursive-descent parsing into [`Expr`] trees.

use crate::{Expr, Func, ParseError};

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
pub(crate) fn parse(src: &str, vars: &[&str]) -> Result<Expr, ParseError> {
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
    let e = p.expr()?;
    if p.pos < p.toks.len() {
        return Err(p.err("unexpected token after a complete expression"));
    }
    Ok(e)
}

struct Parser<'a> {
    toks: Vec<(Tok, usize, String)>,
    pos: usize,
    vars: &'a [&'a str],
    end: usize,
}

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
    fn expect(&mut self, c: char) -> Result<(), ParseError> {
        if self.peek() == Some(&Tok::Op(c)) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.err(format!("expected '{c}'")))
        }
    }
    /// Sums and differences of terms, left-associative.
    fn expr(&mut self) -> Result<Expr, ParseError> {
        self.chain(['+', '-'], Self::term)
    }
    /// Products and quotients of factors, left-associative.
    fn term(&mut self) -> Result<Expr, ParseError> {
        self.chain(['*', '/'], Self::unary)
    }
    /// `next (op next)*` for the two operators `ops` of one precedence level, folded
    /// to the left.
    fn chain(
        &mut self, ops: [char; 2], next: fn(&mut Self) -> Result<Expr, ParseError>,
    ) -> Result<Expr, ParseError> {
        let mut a = next(self)?;
        while let Some(&Tok::Op(c)) = self.peek() {
            if !ops.contains(&c) {
                break;
            }
            self.pos += 1;
            let (l, r) = (Box::new(a), Box::new(next(self)?));
            a = match c {
                '+' => Expr::Add(l, r),
                '-' => Expr::Sub(l, r),
                '*' => Expr::Mul(l, r),
                _ => Expr::Div(l, r),
            };
        }
        Ok(a)
    }
    fn unary(&mut self) -> Result<Expr, ParseError> {
        match self.peek() {
            Some(Tok::Op('-')) => {
                self.pos += 1;
                Ok(Expr::Neg(self.unary()?.into()))
            }
            Some(Tok::Op('+')) => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }
    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.primary()?;
        if self.peek() == Some(&Tok::Op('^')) {
            self.pos += 1;
            // Right-associative, and binds tighter than unary minus on its left:
            // -x^2 = -(x^2), 2^-1 = 0.5.
            let exp = self.unary()?;
            return Ok(Expr::Pow(base.into(), exp.into()));
        }
        Ok(base)
    }
    fn primary(&mut self) -> Result<Expr, ParseError> {
        let Some((tok, _, text)) = self.toks.get(self.pos).cloned() else {
            return Err(self.err("unexpected end of expression"));
        };
        match tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(Expr::Num(v))
            }
            Tok::Op('(') => {
                self.pos += 1;
                let e = self.expr()?;
                self.expect(')')?;
                Ok(e)
            }
            Tok::Ident(name) => {
                if self.toks.get(self.pos + 1).map(|t| &t.0) == Some(&Tok::Op('(')) {
                    let Some((f, arity)) = Func::by_name(&name) else {
                        return Err(self.err(format!("unknown function '{name}'")));
                    };
                    self.pos += 2;
                    let mut args = vec![self.expr()?];
                    while self.peek() == Some(&Tok::Op(',')) {
                        self.pos += 1;
                        args.push(self.expr()?);
                    }
                    if args.len() != arity {
                        return Err(self.err(format!(
                            "{name} takes {arity} argument(s), got {}",
                            args.len()
                        )));
                    }
                    self.expect(')')?;
                    return Ok(Expr::Call(f, args));
                }
                if let Some(i) = self.vars.iter().position(|v| *v == name) {
                    self.pos += 1;
                    return Ok(Expr::Var(i));
                }
                if name == "pi" {
                    self.pos += 1;
                    return Ok(Expr::Num(std::f64::consts::PI));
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
