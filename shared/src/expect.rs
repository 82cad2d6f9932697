//! Expectations: what must hold at the end of a run (`[expect]` in a scenario file).
//!
//! A small expression language over the run summary's JSON paths:
//!
//! ```toml
//! [expect]
//! "tracking.rms_task_m" = "<= 1e-3"                   # path = "OP EXPR"
//! deadline_misses = "== 0"
//! checks = [                                           # or full comparisons
//!   "estimates.theta_hat_dot_norm_last_s <= 0.1 * estimates.theta_hat_dot_norm_first_s",
//!   "round_trip_ns.p99 < 20000",
//! ]
//! ```
//!
//! Operators: `<= < >= > == !=`; arithmetic `+ - * /`, parentheses, unary minus;
//! operands are numbers (`1e-3`, `20000`) or dotted summary paths. `==`/`!=` compare
//! exactly. Paths are checked when the scenario loads, not at the end of the run.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::error::{HiloError, Result};
use crate::report::RunSummary;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Op {
    Le,
    Lt,
    Ge,
    Gt,
    Eq,
    Ne,
}

impl Op {
    pub fn as_str(&self) -> &'static str {
        match self {
            Op::Le => "<=",
            Op::Lt => "<",
            Op::Ge => ">=",
            Op::Gt => ">",
            Op::Eq => "==",
            Op::Ne => "!=",
        }
    }
    fn holds(&self, a: f64, b: f64) -> bool {
        match self {
            Op::Le => a <= b,
            Op::Lt => a < b,
            Op::Ge => a >= b,
            Op::Gt => a > b,
            Op::Eq => a == b,
            Op::Ne => a != b,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Num(f64),
    Path(String),
    Neg(Box<Expr>),
    Bin(Box<Expr>, char, Box<Expr>),
}

impl Expr {
    fn eval(&self, summary: &serde_json::Value) -> std::result::Result<f64, String> {
        Ok(match self {
            Expr::Num(x) => *x,
            Expr::Path(p) => {
                lookup(summary, p).ok_or_else(|| format!("`{p}` is not a number in the summary"))?
            }
            Expr::Neg(e) => -e.eval(summary)?,
            Expr::Bin(a, op, b) => {
                let (x, y) = (a.eval(summary)?, b.eval(summary)?);
                match op {
                    '+' => x + y,
                    '-' => x - y,
                    '*' => x * y,
                    _ => x / y,
                }
            }
        })
    }
    fn paths<'a>(&'a self, out: &mut Vec<&'a str>) {
        match self {
            Expr::Path(p) => out.push(p),
            Expr::Neg(e) => e.paths(out),
            Expr::Bin(a, _, b) => {
                a.paths(out);
                b.paths(out);
            }
            Expr::Num(_) => {}
        }
    }
}

/// One comparison, with the text it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    pub text: String,
    pub lhs: Expr,
    pub op: Op,
    pub rhs: Expr,
}

/// The outcome of one expectation after a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub expectation: String,
    /// The left-hand side's measured value.
    pub measured: Option<f64>,
    /// The right-hand side's value (the bound).
    pub bound: Option<f64>,
    pub pass: bool,
    /// Why it failed to evaluate (missing value), if it did.
    pub error: Option<String>,
}

impl Expectation {
    pub fn check(&self, summary: &serde_json::Value) -> Outcome {
        match (self.lhs.eval(summary), self.rhs.eval(summary)) {
            (Ok(a), Ok(b)) => Outcome {
                expectation: self.text.clone(),
                measured: Some(a),
                bound: Some(b),
                pass: self.op.holds(a, b),
                error: None,
            },
            (a, b) => Outcome {
                expectation: self.text.clone(),
                measured: a.as_ref().ok().copied(),
                bound: b.as_ref().ok().copied(),
                pass: false,
                error: a.err().or(b.err()),
            },
        }
    }
}

/// Follow a dotted path through JSON; numbers and booleans (1/0) count.
pub fn lookup(v: &serde_json::Value, path: &str) -> Option<f64> {
    let mut cur = v;
    for part in path.split('.') {
        cur = cur.get(part)?;
    }
    match cur {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        _ => None,
    }
}

/// Every numeric path of the run summary (what expectations may refer to).
pub fn known_paths() -> BTreeSet<String> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&p, x, out);
                }
            }
            // Null: an optional figure (e.g. manipulability.mean_with_subtask) that only
            // some runs fill in; checking it on another run reports "no value".
            serde_json::Value::Number(_) | serde_json::Value::Bool(_) | serde_json::Value::Null => {
                out.insert(prefix.to_string());
            }
            _ => {}
        }
    }
    let mut out = BTreeSet::new();
    let mut summary = RunSummary::default();
    // A histogram that measured nothing is `null`: give it one sample so its paths show.
    summary.plant.compute_ns.count = 1;
    let v = serde_json::to_value(summary).expect("summary serialises");
    walk("", &v, &mut out);
    out
}

// ---- parsing ----

struct Lexer<'a> {
    s: &'a [u8],
    i: usize,
}

#[derive(Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(Op),
    Sym(char),
    End,
}

impl<'a> Lexer<'a> {
    fn next(&mut self) -> std::result::Result<Tok, String> {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
        let Some(&c) = self.s.get(self.i) else {
            return Ok(Tok::End);
        };
        let two = self.s.get(self.i..self.i + 2);
        let op = match two {
            Some(b"<=") => Some(Op::Le),
            Some(b">=") => Some(Op::Ge),
            Some(b"==") => Some(Op::Eq),
            Some(b"!=") => Some(Op::Ne),
            _ => None,
        };
        if let Some(op) = op {
            self.i += 2;
            return Ok(Tok::Op(op));
        }
        match c {
            b'<' => {
                self.i += 1;
                Ok(Tok::Op(Op::Lt))
            }
            b'>' => {
                self.i += 1;
                Ok(Tok::Op(Op::Gt))
            }
            b'+' | b'-' | b'*' | b'/' | b'(' | b')' => {
                self.i += 1;
                Ok(Tok::Sym(c as char))
            }
            b'0'..=b'9' | b'.' => {
                let start = self.i;
                while self.i < self.s.len() {
                    let d = self.s[self.i];
                    let exp_sign =
                        (d == b'-' || d == b'+') && matches!(self.s[self.i - 1], b'e' | b'E');
                    if d.is_ascii_digit() || d == b'.' || d == b'e' || d == b'E' || exp_sign {
                        self.i += 1;
                    } else {
                        break;
                    }
                }
                let t = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
                t.parse()
                    .map(Tok::Num)
                    .map_err(|_| format!("`{t}` is not a number"))
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_alphanumeric()
                        || matches!(self.s[self.i], b'_' | b'.'))
                {
                    self.i += 1;
                }
                Ok(Tok::Ident(
                    String::from_utf8_lossy(&self.s[start..self.i]).into_owned(),
                ))
            }
            other => Err(format!("unexpected `{}`", other as char)),
        }
    }
}

struct Parser<'a> {
    lx: Lexer<'a>,
    tok: Tok,
}

impl<'a> Parser<'a> {
    fn new(s: &'a str) -> std::result::Result<Self, String> {
        let mut lx = Lexer {
            s: s.as_bytes(),
            i: 0,
        };
        let tok = lx.next()?;
        Ok(Parser { lx, tok })
    }
    fn bump(&mut self) -> std::result::Result<Tok, String> {
        let t = self.lx.next()?;
        Ok(std::mem::replace(&mut self.tok, t))
    }
    fn expr(&mut self) -> std::result::Result<Expr, String> {
        let mut e = self.term()?;
        while let Tok::Sym(c @ ('+' | '-')) = self.tok {
            self.bump()?;
            e = Expr::Bin(Box::new(e), c, Box::new(self.term()?));
        }
        Ok(e)
    }
    fn term(&mut self) -> std::result::Result<Expr, String> {
        let mut e = self.factor()?;
        while let Tok::Sym(c @ ('*' | '/')) = self.tok {
            self.bump()?;
            e = Expr::Bin(Box::new(e), c, Box::new(self.factor()?));
        }
        Ok(e)
    }
    fn factor(&mut self) -> std::result::Result<Expr, String> {
        match self.bump()? {
            Tok::Num(x) => Ok(Expr::Num(x)),
            Tok::Ident(p) => Ok(Expr::Path(p)),
            Tok::Sym('-') => Ok(Expr::Neg(Box::new(self.factor()?))),
            Tok::Sym('(') => {
                let e = self.expr()?;
                match self.bump()? {
                    Tok::Sym(')') => Ok(e),
                    t => Err(format!("expected `)`, found {t:?}")),
                }
            }
            Tok::End => Err("expression ends too early".into()),
            t => Err(format!("unexpected {t:?}")),
        }
    }
    fn op(&mut self) -> std::result::Result<Op, String> {
        match self.bump()? {
            Tok::Op(o) => Ok(o),
            t => Err(format!(
                "expected a comparison (<=, <, >=, >, ==, !=), found {t:?}"
            )),
        }
    }
    fn end(&mut self) -> std::result::Result<(), String> {
        match &self.tok {
            Tok::End => Ok(()),
            t => Err(format!("unexpected {t:?} after the expression")),
        }
    }
}

/// Parse a full comparison `LHS OP RHS`.
pub fn parse_comparison(text: &str) -> std::result::Result<Expectation, String> {
    let mut p = Parser::new(text)?;
    let lhs = p.expr()?;
    let op = p.op()?;
    let rhs = p.expr()?;
    p.end()?;
    Ok(Expectation {
        text: text.trim().to_string(),
        lhs,
        op,
        rhs,
    })
}

/// Parse `path = "OP EXPR"`.
pub fn parse_bound(path: &str, bound: &str) -> std::result::Result<Expectation, String> {
    let mut p = Parser::new(bound)?;
    let op = p.op()?;
    let rhs = p.expr()?;
    p.end()?;
    Ok(Expectation {
        text: format!("{path} {}", bound.trim()),
        lhs: Expr::Path(path.to_string()),
        op,
        rhs,
    })
}

/// Parse the `[expect]` table of a scenario, checking every path exists.
pub fn parse_table(table: &toml::Table, file: &str) -> Result<Vec<Expectation>> {
    let known = known_paths();
    let mut out = Vec::new();
    let check_paths = |e: &Expectation, field: &str| -> Result<()> {
        let mut ps = Vec::new();
        e.lhs.paths(&mut ps);
        e.rhs.paths(&mut ps);
        for p in ps {
            if !known.contains(p) {
                return Err(HiloError::config(
                    file,
                    field,
                    format!("unknown summary path `{p}` (see docs/hil-testing.md for the list)"),
                ));
            }
        }
        Ok(())
    };
    for (k, v) in table {
        let field = format!("expect.{k}");
        if k == "checks" {
            let toml::Value::Array(items) = v else {
                return Err(HiloError::config(
                    file,
                    &field,
                    "expected an array of comparisons",
                ));
            };
            for (i, it) in items.iter().enumerate() {
                let f = format!("{field}[{i}]");
                let toml::Value::String(s) = it else {
                    return Err(HiloError::config(
                        file,
                        &f,
                        "expected a string such as \"deadline_misses == 0\"",
                    ));
                };
                let e = parse_comparison(s)
                    .map_err(|r| HiloError::config(file, &f, format!("`{s}`: {r}")))?;
                check_paths(&e, &f)?;
                out.push(e);
            }
            continue;
        }
        let e = match v {
            toml::Value::String(s) => parse_bound(k, s)
                .map_err(|r| HiloError::config(file, &field, format!("`{s}`: {r}")))?,
            toml::Value::Integer(_) | toml::Value::Float(_) => {
                let x = if let toml::Value::Integer(i) = v {
                    *i as f64
                } else {
                    v.as_float().unwrap_or(0.0)
                };
                Expectation {
                    text: format!("{k} == {x}"),
                    lhs: Expr::Path(k.clone()),
                    op: Op::Eq,
                    rhs: Expr::Num(x),
                }
            }
            other => {
                return Err(HiloError::config(
                    file,
                    &field,
                    format!(
                        "expected a bound such as \"<= 1e-3\", found {}",
                        other.type_str()
                    ),
                ))
            }
        };
        check_paths(&e, &field)?;
        out.push(e);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> serde_json::Value {
        serde_json::json!({
            "deadline_misses": 0, "cycles": 1000,
            "tracking": {"rms_task_m": 2.5e-4},
            "estimates": {"theta_hat_dot_norm_first_s": 3.0, "theta_hat_dot_norm_last_s": 0.2},
            "round_trip_ns": {"p99": 15000},
            "interrupted": false
        })
    }

    fn holds(text: &str) -> bool {
        let e = parse_comparison(text).unwrap_or_else(|m| panic!("{text}: {m}"));
        e.check(&summary()).pass
    }

    #[test]
    fn every_operator() {
        assert!(holds("tracking.rms_task_m <= 1e-3"));
        assert!(!holds("tracking.rms_task_m <= 1e-4"));
        assert!(holds("tracking.rms_task_m < 2.6e-4"));
        assert!(!holds("tracking.rms_task_m < 2.5e-4"));
        assert!(holds("cycles >= 1000"));
        assert!(!holds("cycles > 1000"));
        assert!(holds("cycles > 999"));
        assert!(holds("deadline_misses == 0"));
        assert!(!holds("deadline_misses != 0"));
        assert!(holds("interrupted == 0"));
    }

    #[test]
    fn arithmetic_precedence_parentheses_and_paths_on_both_sides() {
        assert!(holds(
            "estimates.theta_hat_dot_norm_last_s <= 0.1 * estimates.theta_hat_dot_norm_first_s"
        ));
        assert!(!holds(
            "estimates.theta_hat_dot_norm_last_s <= 0.05 * estimates.theta_hat_dot_norm_first_s"
        ));
        assert!(holds("1 + 2 * 3 == 7"));
        assert!(holds("(1 + 2) * 3 == 9"));
        assert!(holds("-2 * -3 == 6"));
        assert!(holds("round_trip_ns.p99 / 1000 < 20"));
        assert!(holds("cycles - 1000 == 0"));
    }

    #[test]
    fn measured_value_is_reported() {
        let o = parse_bound("tracking.rms_task_m", "<= 1e-4")
            .unwrap()
            .check(&summary());
        assert!(!o.pass);
        assert_eq!(o.measured, Some(2.5e-4));
        assert_eq!(o.bound, Some(1e-4));
    }

    #[test]
    fn syntax_errors_are_explained() {
        for bad in [
            "cycles",
            "cycles <=",
            "<= 3",
            "cycles <= 3 4",
            "cycles <= (3",
            "cycles ~ 3",
            "cycles <= 1e",
        ] {
            assert!(parse_comparison(bad).is_err(), "{bad} should not parse");
        }
    }

    #[test]
    fn table_paths_are_checked_at_load_time() {
        let t: toml::Table = "\"tracking.rms_task_mm\" = \"<= 1\"".parse().unwrap();
        let e = parse_table(&t, "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml: field `expect.tracking.rms_task_mm`: unknown summary path `tracking.rms_task_mm`"), "{e}");
        let t: toml::Table =
            "checks = [\"deadline_misses == 0\", \"round_trip_ns.p99 <= nonsense.x\"]"
                .parse()
                .unwrap();
        let e = parse_table(&t, "s.toml").unwrap_err().to_string();
        assert!(
            e.contains("field `expect.checks[1]`: unknown summary path `nonsense.x`"),
            "{e}"
        );
        let t: toml::Table = "deadline_misses = 0\n\"round_trip_ns.p99\" = \"< 20000\""
            .parse()
            .unwrap();
        assert_eq!(parse_table(&t, "s.toml").unwrap().len(), 2);
        let t: toml::Table = "deadline_misses = true".parse().unwrap();
        assert!(parse_table(&t, "s.toml")
            .unwrap_err()
            .to_string()
            .contains("expected a bound"));
    }

    #[test]
    fn known_paths_cover_the_summary() {
        let k = known_paths();
        for p in [
            "deadline_misses",
            "round_trip_ns.p99",
            "tracking.rms_task_m",
            "compute_ns.p999",
            "estimates.rel_err_final",
        ] {
            assert!(k.contains(p), "{p}");
        }
    }
}
