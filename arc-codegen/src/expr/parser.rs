//! Recursive-descent parser: tokens to [`Expr`].
//!
//! ```text
//! expr    = term { ( "+" | "-" ) term }          left-associative
//! term    = unary { ( "*" | "/" ) unary }        left-associative
//! unary   = ( "-" | "+" ) unary | power
//! power   = primary [ "^" unary ]                right-associative
//! primary = number | name | function "(" expr ")" | "(" expr ")"
//! ```
//!
//! So `^` binds tightest (`-y^2` is `-(y^2)`, `2^3^2` is `2^(3^2)`, and the
//! exponent may carry a sign: `y^-1`), then the unary signs, then `*` and `/`,
//! then `+` and `-`. A `-` directly before a number that is not the base of a
//! power folds into a negative literal (see the `tree` module).
//!
//! The first mistake in the source is reported, lexical or grammatical, with
//! what was expected there. Nesting (parentheses, signs, exponents, calls) and
//! the height of the tree are limited to [`MAX_DEPTH`] so that neither the
//! parser nor the recursive evaluation and printing can exhaust the stack.

use std::collections::BTreeMap;

use super::error::{line_column, location_text, ExprError, ExprErrorKind as Kind};
use super::lexer::{tokenize, Tok, Token, Tokens};
use super::tree::{BinOp, Expr, Func};

/// The deepest nesting, and the tallest tree, that [`parse`] accepts.
pub const MAX_DEPTH: usize = 256;

/// Parses `src` into an [`Expr`].
///
/// Names are resolved here: `y`, `t` and `pi` are built in, the function
/// names are those of [`Func`], and any other name must be a key of
/// `constants`, whose value is copied into the tree next to the name. Built-in
/// names win over a constant of the same name; callers should reject such
/// constants up front with [`is_reserved_name`](super::is_reserved_name). The
/// map (rather than a look-up function) lets an unknown-name error list the
/// constants that do exist.
///
/// Never panics; on failure the error tells where and what was expected.
pub fn parse(src: &str, constants: &BTreeMap<String, f64>) -> Result<Expr, ExprError> {
    let Tokens { tokens, error } = tokenize(src);
    let mut parser = Parser {
        src,
        tokens,
        lex_error: error,
        pos: 0,
        depth: 0,
        constants,
    };
    parser.parse_all().map_err(|error| *error)
}

/// Errors are boxed inside the parser to keep the recursive frames small.
type PResult<T> = Result<T, Box<ExprError>>;

/// An expression and the height of its tree.
struct Parsed {
    expr: Expr,
    height: usize,
}

struct Parser<'s, 'c> {
    src: &'s str,
    tokens: Vec<Token<'s>>,
    lex_error: Option<ExprError>,
    pos: usize,
    depth: usize,
    constants: &'c BTreeMap<String, f64>,
}

impl<'s> Parser<'s, '_> {
    /// The next token; `None` at the end of the tokens, which is the end of the
    /// input or the place of the lexical error that stopped the lexer. Every
    /// error path checks for the latter first (see [`Parser::lex_error_at`]).
    fn peek(&self) -> Option<Token<'s>> {
        self.tokens.get(self.pos).copied()
    }

    /// The lexical error, when `found` is the end of the tokens and the lexer stopped early.
    fn lex_error_at(&self, found: Option<Token<'_>>) -> Option<Box<ExprError>> {
        match (found, &self.lex_error) {
            (None, Some(error)) => Some(Box::new(error.clone())),
            _ => None,
        }
    }

    fn text(&self, token: Token<'_>) -> &'s str {
        &self.src[token.start..token.end]
    }

    fn error(&self, kind: Kind, token: Token<'_>, message: String) -> Box<ExprError> {
        Box::new(ExprError::new(kind, self.src, token.start..token.end, message))
    }

    fn error_at_end(&self, kind: Kind, message: String) -> Box<ExprError> {
        Box::new(ExprError::new(kind, self.src, self.src.len()..self.src.len(), message))
    }

    fn parse_all(&mut self) -> PResult<Expr> {
        if self.tokens.is_empty() && self.lex_error.is_none() {
            return Err(self.error_at_end(
                Kind::Empty,
                "the expression is empty: expected a number, y, t, pi, a constant or a \
                 function call"
                    .into(),
            ));
        }
        let parsed = self.parse_expr()?;
        match self.peek() {
            None => self.lex_error_at(None).map_or(Ok(parsed.expr), Err),
            Some(token) if token.tok == Tok::RParen => Err(self.error(
                Kind::UnmatchedParen,
                token,
                "unbalanced parenthesis: `)` has no matching `(`".into(),
            )),
            Some(token) => Err(self.unexpected_after_operand(token, None)),
        }
    }

    fn parse_expr(&mut self) -> PResult<Parsed> {
        let mut lhs = self.parse_term()?;
        while let Some(token) = self.peek() {
            let op = match token.tok {
                Tok::Plus => BinOp::Add,
                Tok::Minus => BinOp::Sub,
                _ => break,
            };
            self.pos += 1;
            let rhs = self.parse_term()?;
            lhs = self.binary(op, lhs, rhs, token)?;
        }
        Ok(lhs)
    }

    fn parse_term(&mut self) -> PResult<Parsed> {
        let mut lhs = self.parse_unary()?;
        while let Some(token) = self.peek() {
            let op = match token.tok {
                Tok::Star => BinOp::Mul,
                Tok::Slash => BinOp::Div,
                _ => break,
            };
            self.pos += 1;
            let rhs = self.parse_unary()?;
            lhs = self.binary(op, lhs, rhs, token)?;
        }
        Ok(lhs)
    }

    /// Every recursion of the parser passes through here, so the depth is counted here.
    fn parse_unary(&mut self) -> PResult<Parsed> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.too_deep_here());
        }
        let parsed = match self.peek() {
            Some(token) if token.tok == Tok::Minus => {
                self.pos += 1;
                match (self.peek(), self.tokens.get(self.pos + 1)) {
                    (Some(Token { tok: Tok::Num(v), .. }), next)
                        if next.map_or(true, |t| t.tok != Tok::Caret) =>
                    {
                        self.pos += 1;
                        leaf(Expr::Num(-v))
                    }
                    _ => {
                        let operand = self.parse_unary()?;
                        self.grow(Expr::Neg(Box::new(operand.expr)), operand.height, token)?
                    }
                }
            }
            Some(token) if token.tok == Tok::Plus => {
                self.pos += 1;
                self.parse_unary()?
            }
            _ => self.parse_power()?,
        };
        self.depth -= 1;
        Ok(parsed)
    }

    fn parse_power(&mut self) -> PResult<Parsed> {
        let base = self.parse_primary()?;
        match self.peek() {
            Some(token) if token.tok == Tok::Caret => {
                self.pos += 1;
                let exponent = self.parse_unary()?;
                self.binary(BinOp::Pow, base, exponent, token)
            }
            _ => Ok(base),
        }
    }

    fn parse_primary(&mut self) -> PResult<Parsed> {
        let Some(token) = self.peek() else {
            return Err(self.operand_expected(None));
        };
        match token.tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(leaf(Expr::Num(v)))
            }
            Tok::Name(name) => {
                self.pos += 1;
                self.parse_name(name, token)
            }
            Tok::LParen => {
                self.pos += 1;
                let inner = self.parse_expr()?;
                self.expect_close(token, None)?;
                Ok(inner)
            }
            _ => Err(self.operand_expected(Some(token))),
        }
    }

    fn parse_name(&mut self, name: &'s str, token: Token<'s>) -> PResult<Parsed> {
        match name {
            "y" => return Ok(leaf(Expr::Y)),
            "t" => return Ok(leaf(Expr::T)),
            "pi" => return Ok(leaf(Expr::Pi)),
            _ => {}
        }
        let Some(func) = Func::from_name(name) else {
            return match self.constants.get(name) {
                Some(&value) => Ok(leaf(Expr::Const { name: name.to_string(), value })),
                None => Err(self.unknown_name(token, name)),
            };
        };
        let open = match self.peek() {
            Some(open) if open.tok == Tok::LParen => open,
            _ => return Err(self.call_paren_missing(token, name)),
        };
        self.pos += 1;
        if let Some(close) = self.peek().filter(|t| t.tok == Tok::RParen) {
            return Err(self.argument_count(close, name, "none was given"));
        }
        let arg = self.parse_expr()?;
        self.expect_close(open, Some(name))?;
        self.grow(Expr::call(func, arg.expr), arg.height, token)
    }

    /// Consumes the `)` closing `open`; `func` names the function whose argument list it closes.
    fn expect_close(&mut self, open: Token<'_>, func: Option<&str>) -> PResult<()> {
        match self.peek() {
            Some(token) if token.tok == Tok::RParen => {
                self.pos += 1;
                Ok(())
            }
            found => Err(self.close_expected(open, func, found)),
        }
    }

    // The errors are built out of line, so that the frames of the recursive
    // functions above stay small (this matters in unoptimized builds).

    #[cold]
    #[inline(never)]
    fn too_deep_here(&self) -> Box<ExprError> {
        let span = match self.tokens.get(self.pos) {
            Some(t) => t.start..t.end,
            None => self.src.len()..self.src.len(),
        };
        Box::new(ExprError::new(Kind::TooDeep, self.src, span, too_deep()))
    }

    /// The error for `found` (or the end) where an operand was due.
    #[cold]
    #[inline(never)]
    fn operand_expected(&self, found: Option<Token<'_>>) -> Box<ExprError> {
        if let Some(error) = self.lex_error_at(found) {
            return error;
        }
        let prev = self.pos.checked_sub(1).and_then(|i| self.tokens.get(i));
        let after = prev.map_or(String::new(), |p| format!(" after `{}`", self.text(*p)));
        let Some(token) = found else {
            let message = format!("unexpected end of input: expected an operand{after}");
            return self.error_at_end(Kind::UnexpectedEnd, message);
        };
        let mut message = format!("unexpected `{}`: expected an operand{after}", self.text(token));
        if token.tok == Tok::Star && prev.is_some_and(|p| p.tok == Tok::Star) {
            message.push_str(" (powers are written `^`)");
        }
        self.error(Kind::UnexpectedToken, token, message)
    }

    #[cold]
    #[inline(never)]
    fn call_paren_missing(&self, token: Token<'_>, name: &str) -> Box<ExprError> {
        if let Some(error) = self.lex_error_at(self.peek()) {
            return error;
        }
        let message =
            format!("`{name}` is a function: write its argument in parentheses, as in `{name}(y)`");
        self.error(Kind::MissingCallParen, token, message)
    }

    #[cold]
    #[inline(never)]
    fn argument_count(&self, token: Token<'_>, name: &str, found: &str) -> Box<ExprError> {
        let message = format!("`{name}` takes exactly one argument, but {found}");
        self.error(Kind::ArgumentCount, token, message)
    }

    /// The error for `found` (or the end) where the `)` closing `open` was due.
    #[cold]
    #[inline(never)]
    fn close_expected(&self, open: Token<'_>, func: Option<&str>, found: Option<Token<'_>>) -> Box<ExprError> {
        if let Some(error) = self.lex_error_at(found) {
            return error;
        }
        match (found, func) {
            (Some(token), Some(name)) if token.tok == Tok::Comma => {
                self.argument_count(token, name, "more than one was given")
            }
            (Some(token), _) => self.unexpected_after_operand(token, Some(open)),
            (None, _) => {
                let (line, column) = line_column(self.src, open.start);
                let message = format!(
                    "unbalanced parenthesis: `(` at {} is never closed",
                    location_text(line, column)
                );
                self.error_at_end(Kind::UnclosedParen, message)
            }
        }
    }

    /// The error for `token` found where an operator, a `)` (inside `open`) or the end was due.
    fn unexpected_after_operand(&self, token: Token<'_>, open: Option<Token<'_>>) -> Box<ExprError> {
        let text = self.text(token);
        let prev = self.pos.checked_sub(1).and_then(|i| self.tokens.get(i));
        if let (Tok::LParen, Some(&Token { tok: Tok::Name(name), .. })) = (token.tok, prev) {
            let message = format!(
                "unexpected `(` after `{name}`: `{name}` is not a function (write `{name}*(…)` for a product)"
            );
            return self.error(Kind::UnexpectedToken, token, message);
        }
        let closing = match open {
            Some(open) => {
                let (line, column) = line_column(self.src, open.start);
                format!("`)` to close the `(` at {}", location_text(line, column))
            }
            None => "the end of the expression".to_string(),
        };
        let mut message = format!("unexpected `{text}`: expected an operator (+ - * / ^) or {closing}");
        if matches!(token.tok, Tok::Num(_) | Tok::Name(_) | Tok::LParen) {
            message.push_str("; a product needs an explicit `*`");
        }
        self.error(Kind::UnexpectedToken, token, message)
    }

    #[cold]
    #[inline(never)]
    fn unknown_name(&self, token: Token<'_>, name: &str) -> Box<ExprError> {
        let shown: Vec<&str> = self
            .constants
            .keys()
            .map(String::as_str)
            .filter(|c| !super::is_reserved_name(c))
            .collect();
        let mut constants = shown.iter().take(8).copied().collect::<Vec<_>>().join(", ");
        if shown.len() > 8 {
            constants.push_str(", …");
        }
        let functions: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
        let expected = if shown.is_empty() {
            "y, t, pi".to_string()
        } else {
            format!("y, t, pi, a constant ({constants})")
        };
        let mut message = format!(
            "unknown name `{name}`: expected {expected} or a function ({})",
            functions.join(", ")
        );
        let mut known = ["y", "t", "pi"].into_iter().chain(functions).chain(shown);
        let alias = match name {
            "log" => Some("ln"),
            "arctan" => Some("atan"),
            _ => known.find(|k| k.eq_ignore_ascii_case(name)),
        };
        if let Some(alias) = alias {
            message.push_str(&format!("; did you mean `{alias}`?"));
        } else if name == "e" {
            message.push_str("; Euler's number is written `exp(1)`");
        }
        self.error(Kind::UnknownName, token, message)
    }

    fn binary(&self, op: BinOp, lhs: Parsed, rhs: Parsed, at: Token<'_>) -> PResult<Parsed> {
        let height = lhs.height.max(rhs.height);
        self.grow(Expr::binary(op, lhs.expr, rhs.expr), height, at)
    }

    /// `expr` over children at most `height` tall, unless that makes the tree too tall.
    fn grow(&self, expr: Expr, height: usize, at: Token<'_>) -> PResult<Parsed> {
        if height >= MAX_DEPTH {
            return Err(self.error(Kind::TooDeep, at, too_deep()));
        }
        Ok(Parsed { expr, height: height + 1 })
    }
}

fn leaf(expr: Expr) -> Parsed {
    Parsed { expr, height: 1 }
}

fn too_deep() -> String {
    format!("the expression is nested too deeply: at most {MAX_DEPTH} levels are allowed")
}
