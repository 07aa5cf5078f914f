#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]
//! Parametric, conditional, bracketed L-systems (section 4.5 of the book).
//!
//! Rules are written as text, one statement a line (`#` starts a comment):
//!
//! ```text
//! r1 = 0.8                      # a constant, usable in every expression below
//! axiom: A(100, 30)
//! A(s, w) : s >= min -> !(w) F(s) [ +(a1) /(p1) A(s*r1, w*q^e) ] [ +(a2) /(p2) A(s*r2, w*(1-q)^e) ]
//! ```
//!
//! A module is a letter or one of `+ - / \ & ^ ! [ ]`, with an optional parameter list. A rule's
//! predecessor names a module and its formal parameters; the condition after `:` is optional;
//! the successor's arguments are expressions over the formals and the constants
//! (`+ - * / ^`, comparisons, `&&`, `||`, `!`, parentheses). Each derivation step rewrites every
//! module by the first rule whose name and arity match and whose condition holds; modules
//! without such a rule are copied. Parse errors give the line and column.

use std::collections::HashMap;
use std::fmt;

/// A module with evaluated parameters: `F(100)`, `[`, `A(32.768, 3.53553)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Module {
    pub symbol: char,
    pub params: Vec<f64>,
}

impl Module {
    pub fn new(symbol: char, params: Vec<f64>) -> Self {
        Self { symbol, params }
    }
}

/// Formats numbers the way the book's listing does (C++ stream default: 6 significant digits,
/// no trailing zeros): 14.1421, 32.768, 100.
pub fn fmt_number(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let exp = x.abs().log10().floor() as i32;
    if !(-5..6).contains(&exp) {
        let s = format!("{:.5e}", x);
        return s;
    }
    let decimals = (5 - exp).max(0) as usize;
    let s = format!("{:.*}", decimals, x);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

impl fmt::Display for Module {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.symbol)?;
        if !self.params.is_empty() {
            let p: Vec<String> = self.params.iter().map(|x| fmt_number(*x)).collect();
            write!(f, "({})", p.join(","))?;
        }
        Ok(())
    }
}

/// Writes a derived string in the book's notation.
pub fn to_string(modules: &[Module]) -> String {
    modules.iter().map(|m| m.to_string()).collect()
}

/// Where in the rules text something went wrong, 1-based.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {}, column {}: {}",
            self.line, self.column, self.message
        )
    }
}

impl std::error::Error for ParseError {}

// --- expressions -----------------------------------------------------------------------------

#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Num(f64),
    /// A formal parameter, by position in the predecessor.
    Param(usize),
    Neg(Box<Expr>),
    Not(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl Expr {
    pub fn eval(&self, args: &[f64]) -> f64 {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        match self {
            Expr::Num(x) => *x,
            Expr::Param(i) => args.get(*i).copied().unwrap_or(0.0),
            Expr::Neg(e) => -e.eval(args),
            Expr::Not(e) => b(e.eval(args) == 0.0),
            Expr::Bin(op, l, r) => {
                let (x, y) = (l.eval(args), r.eval(args));
                match op {
                    BinOp::Add => x + y,
                    BinOp::Sub => x - y,
                    BinOp::Mul => x * y,
                    BinOp::Div => x / y,
                    BinOp::Pow => x.powf(y),
                    BinOp::Lt => b(x < y),
                    BinOp::Le => b(x <= y),
                    BinOp::Gt => b(x > y),
                    BinOp::Ge => b(x >= y),
                    BinOp::Eq => b(x == y),
                    BinOp::Ne => b(x != y),
                    BinOp::And => b(x != 0.0 && y != 0.0),
                    BinOp::Or => b(x != 0.0 || y != 0.0),
                }
            }
        }
    }
}

/// A module in a rule's successor (or the axiom): its arguments are expressions.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleTemplate {
    pub symbol: char,
    pub args: Vec<Expr>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    pub symbol: char,
    pub formals: Vec<String>,
    pub condition: Option<Expr>,
    pub successor: Vec<ModuleTemplate>,
    /// Line of the rule in the text, for messages.
    pub line: usize,
}

/// A parsed L-system: axiom, rules, constants.
#[derive(Clone, Debug, PartialEq)]
pub struct LSystem {
    pub axiom: Vec<Module>,
    pub rules: Vec<Rule>,
    pub constants: Vec<(String, f64)>,
}

/// Limits that keep a derivation from exhausting memory: the string may not grow past this
/// (a module with a parameter takes about 40 bytes, and a step holds two strings: some 300 MB
/// at the limit; the nine trees of Table 1 stay under 100,000 at their n).
pub const MAX_MODULES: usize = 4_000_000;

impl LSystem {
    pub fn parse(text: &str) -> Result<Self, ParseError> {
        let mut constants: Vec<(String, f64)> = Vec::new();
        let mut axiom = None;
        let mut rules = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = raw.split('#').next().unwrap_or("");
            if line.trim().is_empty() {
                continue;
            }
            let consts: HashMap<String, f64> = constants.iter().cloned().collect();
            let mut p = Parser::new(line, line_no, &consts, &[]);
            p.skip_ws();
            if let Some(rest) = p.try_keyword("axiom") {
                p.pos = rest;
                p.skip_ws();
                p.expect(':')?;
                let templates = p.modules()?;
                p.end()?;
                let mut modules = Vec::with_capacity(templates.len());
                for t in templates {
                    let args: Vec<f64> = t.args.iter().map(|e| e.eval(&[])).collect();
                    if let Some(v) = args.iter().find(|v| !v.is_finite()) {
                        return Err(ParseError {
                            line: line_no,
                            column: 1,
                            message: not_finite(&format!("the axiom's {}", t.symbol), *v),
                        });
                    }
                    modules.push(Module::new(t.symbol, args));
                }
                axiom = Some(modules);
                continue;
            }
            if line.contains("->") {
                rules.push(p.rule()?);
                continue;
            }
            if line.contains('=') {
                let (name, value) = p.constant()?;
                if !value.is_finite() {
                    return Err(ParseError {
                        line: line_no,
                        column: 1,
                        message: format!(
                            "the constant {name} is {value}, not a finite number (a division by zero or an overflow)"
                        ),
                    });
                }
                constants.retain(|(n, _)| *n != name);
                constants.push((name, value));
                continue;
            }
            return Err(p.error(
                "expected 'axiom: ...', a rule 'A(s) : cond -> ...' or a constant 'name = value'",
            ));
        }
        let axiom = axiom.ok_or(ParseError {
            line: 1,
            column: 1,
            message: "no 'axiom:' line".into(),
        })?;
        Ok(Self {
            axiom,
            rules,
            constants,
        })
    }

    /// One parallel rewriting step.
    pub fn step(&self, modules: &[Module]) -> Result<Vec<Module>, String> {
        let mut out = Vec::with_capacity(modules.len() * 2);
        for m in modules {
            let rule = self.rules.iter().find(|r| {
                r.symbol == m.symbol
                    && r.formals.len() == m.params.len()
                    && r.condition
                        .as_ref()
                        .is_none_or(|c| c.eval(&m.params) != 0.0)
            });
            match rule {
                Some(r) => {
                    for t in &r.successor {
                        let args: Vec<f64> = t.args.iter().map(|e| e.eval(&m.params)).collect();
                        if let Some(v) = args.iter().find(|v| !v.is_finite()) {
                            return Err(format!(
                                "line {}: rewriting {}{:?} {}",
                                r.line,
                                m.symbol,
                                m.params,
                                not_finite(&format!("gives {}", t.symbol), *v)
                            ));
                        }
                        out.push(Module::new(t.symbol, args));
                    }
                }
                None => out.push(m.clone()),
            }
            if out.len() > MAX_MODULES {
                return Err(format!(
                    "the string grew past {MAX_MODULES} modules; use fewer steps"
                ));
            }
        }
        Ok(out)
    }

    /// The string after `steps` derivation steps from the axiom.
    pub fn derive(&self, steps: u32) -> Result<Vec<Module>, String> {
        self.derive_with(steps, |_| Ok(()))
    }

    /// [`Self::derive`], calling `between(k)` after each step k (1 to `steps`): its error (a
    /// cancel) stops the derivation and is returned.
    pub fn derive_with(
        &self,
        steps: u32,
        mut between: impl FnMut(u32) -> Result<(), String>,
    ) -> Result<Vec<Module>, String> {
        let mut s = self.axiom.clone();
        for k in 1..=steps {
            s = self.step(&s)?;
            between(k)?;
        }
        Ok(s)
    }
}

/// "WHAT an argument that is not a finite number (V): ..." for the messages above: geometry
/// from an infinite or NaN length or angle would be garbage, so the derivation stops.
fn not_finite(what: &str, v: f64) -> String {
    format!(
        "{what} an argument that is not a finite number ({v}): a division by zero or an overflow; arguments must stay finite"
    )
}

/// Counts for `--stats`: drawn segments, their total length, growth modules left.
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    pub modules: usize,
    pub f_count: usize,
    pub f_length: f64,
    pub a_count: usize,
}

pub fn stats(modules: &[Module]) -> Stats {
    let f: Vec<&Module> = modules.iter().filter(|m| m.symbol == 'F').collect();
    Stats {
        modules: modules.len(),
        f_count: f.len(),
        f_length: f
            .iter()
            .map(|m| m.params.first().copied().unwrap_or(1.0))
            .sum(),
        a_count: modules.iter().filter(|m| m.symbol == 'A').count(),
    }
}

// --- the parser ------------------------------------------------------------------------------

const TURTLE_SYMBOLS: &str = "+-/\\&^![]|";

struct Parser<'a> {
    chars: Vec<char>,
    pos: usize,
    line: usize,
    consts: &'a HashMap<String, f64>,
    formals: &'a [String],
    /// Unary operators, powers and parentheses open around the position (bounded, so a long
    /// `----1` or `((((` line is an error and not a stack overflow).
    nesting: u32,
    /// Binary operators read on this line (bounded, so an expression's tree stays shallow
    /// enough to evaluate and drop).
    operators: u32,
}

/// The deepest nesting of unary operators, powers and parentheses an expression may have.
pub const MAX_NESTING: u32 = 64;
/// The most binary operators a line may have.
pub const MAX_OPERATORS: u32 = 1024;

impl<'a> Parser<'a> {
    fn new(
        text: &str,
        line: usize,
        consts: &'a HashMap<String, f64>,
        formals: &'a [String],
    ) -> Self {
        Self {
            chars: text.chars().collect(),
            pos: 0,
            line,
            consts,
            formals,
            nesting: 0,
            operators: 0,
        }
    }

    /// Parses one level deeper (a unary operator, a power, a parenthesis), refusing beyond
    /// [`MAX_NESTING`].
    fn nested<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, ParseError>,
    ) -> Result<T, ParseError> {
        if self.nesting >= MAX_NESTING {
            return Err(self.error(format!(
                "the expression nests deeper than {MAX_NESTING} levels (unary operators, powers and parentheses); write it more simply"
            )));
        }
        self.nesting += 1;
        let out = f(self);
        self.nesting -= 1;
        out
    }

    /// Counts a binary operator, refusing beyond [`MAX_OPERATORS`] on a line.
    fn operator(&mut self) -> Result<(), ParseError> {
        self.operators += 1;
        if self.operators > MAX_OPERATORS {
            return Err(self.error(format!(
                "more than {MAX_OPERATORS} operators on one line; split the expression"
            )));
        }
        Ok(())
    }

    fn error(&self, message: impl Into<String>) -> ParseError {
        ParseError {
            line: self.line,
            column: self.pos + 1,
            message: message.into(),
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }

    /// The characters from `from` to `to` (none where that is not within the line).
    fn span(&self, from: usize, to: usize) -> &[char] {
        self.chars.get(from..to).unwrap_or_default()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.pos += 1;
        }
    }

    fn eat(&mut self, s: &str) -> bool {
        self.skip_ws();
        let n = s.chars().count();
        if self
            .span(self.pos, self.chars.len())
            .iter()
            .take(n)
            .copied()
            .eq(s.chars())
        {
            self.pos += n;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: char) -> Result<(), ParseError> {
        self.skip_ws();
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(match self.peek() {
                Some(x) => format!("expected '{c}', found '{x}'"),
                None => format!("expected '{c}' before the end of the line"),
            }))
        }
    }

    fn end(&mut self) -> Result<(), ParseError> {
        self.skip_ws();
        match self.peek() {
            None => Ok(()),
            Some(c) => Err(self.error(format!("unexpected '{c}'"))),
        }
    }

    /// After an item of a parenthesised list: true after ',', false after ')'.
    fn list_continues(&mut self) -> Result<bool, ParseError> {
        self.skip_ws();
        match self.peek() {
            Some(',') => {
                self.pos += 1;
                Ok(true)
            }
            Some(')') => {
                self.pos += 1;
                Ok(false)
            }
            Some(c) => Err(self.error(format!("expected ',' or ')', found '{c}'"))),
            None => Err(self.error("expected ')' before the end of the line")),
        }
    }

    fn try_keyword(&self, kw: &str) -> Option<usize> {
        let n = kw.chars().count();
        let word: String = self
            .span(self.pos, self.chars.len())
            .iter()
            .take(n)
            .collect();
        let after = self.chars.get(self.pos + n).copied();
        (word == kw && !after.is_some_and(|c| c.is_alphanumeric() || c == '_'))
            .then_some(self.pos + n)
    }

    fn ident(&mut self) -> Option<String> {
        self.skip_ws();
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_alphanumeric() || c == '_') {
            if self.pos == start && self.peek().is_some_and(|c| c.is_ascii_digit()) {
                break;
            }
            self.pos += 1;
        }
        (self.pos > start).then(|| self.span(start, self.pos).iter().collect())
    }

    fn constant(&mut self) -> Result<(String, f64), ParseError> {
        let name = self
            .ident()
            .ok_or_else(|| self.error("expected a constant name"))?;
        self.expect('=')?;
        let e = self.expr()?;
        self.end()?;
        Ok((name, e.eval(&[])))
    }

    fn rule(&mut self) -> Result<Rule, ParseError> {
        self.skip_ws();
        let symbol = self.symbol()?;
        let mut formals = Vec::new();
        if self.eat("(") {
            loop {
                let name = self
                    .ident()
                    .ok_or_else(|| self.error("expected a parameter name"))?;
                if formals.contains(&name) {
                    return Err(self.error(format!("parameter '{name}' appears twice")));
                }
                formals.push(name);
                if !self.list_continues()? {
                    break;
                }
            }
        }
        let consts = self.consts;
        let line = self.line;
        let mut inner = Parser {
            chars: self.chars.clone(),
            pos: self.pos,
            line,
            consts,
            formals: &formals,
            nesting: 0,
            operators: 0,
        };
        let condition = if inner.eat(":") {
            Some(inner.expr()?)
        } else {
            None
        };
        if !inner.eat("->") {
            return Err(inner.error("expected '->' after the predecessor (and its condition)"));
        }
        let successor = inner.modules()?;
        inner.end()?;
        Ok(Rule {
            symbol,
            formals,
            condition,
            successor,
            line,
        })
    }

    fn symbol(&mut self) -> Result<char, ParseError> {
        self.skip_ws();
        match self.peek() {
            Some(c) if c.is_ascii_alphabetic() || TURTLE_SYMBOLS.contains(c) => {
                self.pos += 1;
                Ok(c)
            }
            Some(c) => Err(self.error(format!(
                "'{c}' is not a module symbol (a letter or one of {TURTLE_SYMBOLS})"
            ))),
            None => Err(self.error("expected a module")),
        }
    }

    fn modules(&mut self) -> Result<Vec<ModuleTemplate>, ParseError> {
        let mut out = Vec::new();
        let mut depth = 0i32;
        loop {
            self.skip_ws();
            if self.peek().is_none() {
                break;
            }
            let col = self.pos;
            let symbol = self.symbol()?;
            let mut args = Vec::new();
            self.skip_ws();
            if self.peek() == Some('(') {
                self.pos += 1;
                loop {
                    args.push(self.expr()?);
                    if self.list_continues()? {
                        continue;
                    }
                    break;
                }
            }
            match symbol {
                '[' => depth += 1,
                ']' => {
                    depth -= 1;
                    if depth < 0 {
                        self.pos = col;
                        return Err(self.error("']' without a matching '['"));
                    }
                }
                _ => {}
            }
            out.push(ModuleTemplate { symbol, args });
        }
        if depth > 0 {
            return Err(self.error(format!("{depth} '[' not closed")));
        }
        if out.is_empty() {
            return Err(self.error("expected at least one module"));
        }
        Ok(out)
    }

    // expr := or
    fn expr(&mut self) -> Result<Expr, ParseError> {
        self.or()
    }

    fn or(&mut self) -> Result<Expr, ParseError> {
        let mut l = self.and()?;
        while self.eat("||") {
            self.operator()?;
            l = Expr::Bin(BinOp::Or, Box::new(l), Box::new(self.and()?));
        }
        Ok(l)
    }

    fn and(&mut self) -> Result<Expr, ParseError> {
        let mut l = self.cmp()?;
        while self.eat("&&") {
            self.operator()?;
            l = Expr::Bin(BinOp::And, Box::new(l), Box::new(self.cmp()?));
        }
        Ok(l)
    }

    fn cmp(&mut self) -> Result<Expr, ParseError> {
        let l = self.sum()?;
        for (tok, op) in [
            (">=", BinOp::Ge),
            ("<=", BinOp::Le),
            ("==", BinOp::Eq),
            ("!=", BinOp::Ne),
            (">", BinOp::Gt),
            ("<", BinOp::Lt),
        ] {
            if self.eat(tok) {
                self.operator()?;
                return Ok(Expr::Bin(op, Box::new(l), Box::new(self.sum()?)));
            }
        }
        Ok(l)
    }

    fn sum(&mut self) -> Result<Expr, ParseError> {
        let mut l = self.product()?;
        loop {
            // A '-' or '+' followed by '>' is the rule arrow, not an operator.
            self.skip_ws();
            if self.peek() == Some('-') && self.chars.get(self.pos + 1) == Some(&'>') {
                break;
            }
            if self.eat("+") {
                self.operator()?;
                l = Expr::Bin(BinOp::Add, Box::new(l), Box::new(self.product()?));
            } else if self.eat("-") {
                self.operator()?;
                l = Expr::Bin(BinOp::Sub, Box::new(l), Box::new(self.product()?));
            } else {
                break;
            }
        }
        Ok(l)
    }

    fn product(&mut self) -> Result<Expr, ParseError> {
        let mut l = self.unary()?;
        loop {
            if self.eat("*") {
                self.operator()?;
                l = Expr::Bin(BinOp::Mul, Box::new(l), Box::new(self.unary()?));
            } else if self.eat("/") {
                self.operator()?;
                l = Expr::Bin(BinOp::Div, Box::new(l), Box::new(self.unary()?));
            } else {
                break;
            }
        }
        Ok(l)
    }

    fn unary(&mut self) -> Result<Expr, ParseError> {
        if self.eat("-") {
            return self.nested(|p| Ok(Expr::Neg(Box::new(p.unary()?))));
        }
        if self.eat("+") {
            return self.nested(|p| p.unary());
        }
        self.skip_ws();
        if self.peek() == Some('!') && self.chars.get(self.pos + 1) != Some(&'=') {
            self.pos += 1;
            return self.nested(|p| Ok(Expr::Not(Box::new(p.unary()?))));
        }
        self.power()
    }

    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.atom()?;
        if self.eat("^") {
            // Right-associative, binds tighter than unary minus on its right.
            self.operator()?;
            let exponent = self.nested(|p| p.unary())?;
            return Ok(Expr::Bin(BinOp::Pow, Box::new(base), Box::new(exponent)));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Expr, ParseError> {
        self.skip_ws();
        match self.peek() {
            Some('(') => {
                self.pos += 1;
                let e = self.nested(|p| p.expr())?;
                self.expect(')')?;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == '.' => {
                let start = self.pos;
                while self.peek().is_some_and(|c| c.is_ascii_digit() || c == '.') {
                    self.pos += 1;
                }
                if self.peek().is_some_and(|c| c == 'e' || c == 'E') {
                    let save = self.pos;
                    self.pos += 1;
                    if self.peek().is_some_and(|c| c == '-' || c == '+') {
                        self.pos += 1;
                    }
                    if self.peek().is_some_and(|c| c.is_ascii_digit()) {
                        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
                            self.pos += 1;
                        }
                    } else {
                        self.pos = save;
                    }
                }
                let text: String = self.span(start, self.pos).iter().collect();
                text.parse::<f64>().map(Expr::Num).map_err(|_| {
                    self.pos = start;
                    self.error(format!("'{text}' is not a number"))
                })
            }
            Some(c) if c.is_alphabetic() || c == '_' => {
                let start = self.pos;
                let name = self.ident().unwrap_or_default();
                if let Some(i) = self.formals.iter().position(|f| *f == name) {
                    Ok(Expr::Param(i))
                } else if let Some(v) = self.consts.get(&name) {
                    Ok(Expr::Num(*v))
                } else {
                    self.pos = start;
                    let mut known: Vec<&str> = self.formals.iter().map(String::as_str).collect();
                    known.extend(self.consts.keys().map(String::as_str));
                    known.sort();
                    Err(self.error(if known.is_empty() {
                        format!("unknown name '{name}' (no parameters or constants defined)")
                    } else {
                        format!("unknown name '{name}'; known here: {}", known.join(", "))
                    }))
                }
            }
            Some(c) => Err(self.error(format!("expected a number, a name or '(', found '{c}'"))),
            None => Err(self.error("expected a value before the end of the line")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_division_by_zero_or_an_overflow_is_an_error_naming_the_line() {
        let l = LSystem::parse("axiom: A(3)\nA(x) -> F(1/(x-1)) A(x-1)\n").unwrap();
        assert!(l.derive(1).is_ok());
        let e = l.derive(3).unwrap_err();
        assert!(
            e.contains("line 2") && e.contains("gives F") && e.contains("not a finite"),
            "{e}"
        );
        let e = LSystem::parse("axiom: F(1/0)\n").unwrap_err();
        assert!(e.line == 1 && e.message.contains("not a finite"), "{e}");
        let e = LSystem::parse("k = 10^400\naxiom: F(k)\n").unwrap_err();
        assert!(e.line == 1 && e.message.contains("constant k"), "{e}");
        let e = LSystem::parse("axiom: A(2)\nA(x) -> A(x^x^x)\n")
            .unwrap()
            .derive(6)
            .unwrap_err();
        assert!(e.contains("not a finite"), "{e}");
    }

    const KOCH: &str = "axiom: F(1) +(-120) F(1) +(-120) F(1)\nF(s) -> F(s/3) +(60) F(s/3) +(-120) F(s/3) +(60) F(s/3)\n";

    #[test]
    fn numbers_print_like_the_book() {
        assert_eq!(fmt_number(100.0), "100");
        assert_eq!(fmt_number(20.0 * 0.5f64.sqrt()), "14.1421");
        assert_eq!(fmt_number(32.768), "32.768");
        assert_eq!(fmt_number(7.0710678), "7.07107");
        assert_eq!(fmt_number(-30.0), "-30");
        assert_eq!(fmt_number(0.5), "0.5");
    }

    #[test]
    fn koch_grows_by_four() {
        let l = LSystem::parse(KOCH).unwrap();
        let s1 = l.derive(1).unwrap();
        assert_eq!(stats(&s1).f_count, 12);
        assert_eq!(stats(&l.derive(3).unwrap()).f_count, 3 * 64);
        assert!(to_string(&s1).starts_with("F(0.333333)+(60)F(0.333333)+(-120)"));
    }

    #[test]
    fn conditions_and_constants() {
        let l = LSystem::parse("k = 2\naxiom: A(1)\nA(x) : x < 8 -> F(x) A(x*k)\n").unwrap();
        let s = l.derive(10).unwrap();
        assert_eq!(to_string(&s), "F(1)F(2)F(4)A(8)");
    }

    #[test]
    fn deep_or_long_expressions_are_refused_not_a_stack_overflow() {
        for (inner, want) in [
            ("-".repeat(100_000) + "1", "nests deeper"),
            ("(".repeat(100_000) + "1", "nests deeper"),
            ("!".repeat(5_000) + "1", "nests deeper"),
            ("2^".repeat(5_000) + "1", "nests deeper"),
            ("1+".repeat(5_000) + "1", "operators on one line"),
        ] {
            let e = LSystem::parse(&format!("axiom: A({inner})\nA(x) -> F(x)\n")).unwrap_err();
            assert!(e.message.contains(want), "{}", e.message);
            assert_eq!(e.line, 1);
        }
        // Up to the limits is fine.
        let ok = format!("axiom: A({}1)\nA(x) -> F(x)\n", "-".repeat(60));
        assert!(LSystem::parse(&ok).is_ok());
    }

    #[test]
    fn errors_say_where() {
        let e = LSystem::parse("axiom: A(1)\nA(x) : x < 8 -> F(y)\n").unwrap_err();
        assert_eq!((e.line, e.column), (2, 19));
        assert!(
            e.message.contains("unknown name 'y'") && e.message.contains("x"),
            "{e}"
        );
        let e = LSystem::parse("axiom: A(1\n").unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.message.contains("expected ')'"), "{e}");
        let e = LSystem::parse("axiom: [ F ] ]\n").unwrap_err();
        assert!(e.message.contains("without a matching"), "{e}");
        let e = LSystem::parse("A -> B\n").unwrap_err();
        assert!(e.message.contains("no 'axiom:'"), "{e}");
        let e = LSystem::parse("axiom: A\nA(x x) -> F\n").unwrap_err();
        assert_eq!(e.line, 2);
        let e = LSystem::parse("axiom: A\nhello world\n").unwrap_err();
        assert!(e.message.contains("expected 'axiom"), "{e}");
    }

    #[test]
    fn a_runaway_derivation_is_refused() {
        let l = LSystem::parse("axiom: F\nF -> F F\n").unwrap();
        assert!(l.derive(40).unwrap_err().contains("modules"));
    }
}
