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
//! (see the [`expr`](super) docs). A `-` directly before a number that is not
//! the base of a power folds into a negative literal (see the `tree` module).
//!
//! The first mistake in the source is reported, lexical or grammatical, with
//! what was expected there. The height of the tree is limited to
//! [`MAX_DEPTH`] and the nesting of the source (parentheses, signs, exponents,
//! calls) to [`MAX_NESTING`], so that neither the parser nor the recursive
//! evaluation and printing can exhaust the stack.

use core::ops::Range;
use std::collections::BTreeMap;

use super::error::{
    line_column, location_text, unknown_name_message, ExprError, ExprErrorKind as Kind,
};
use super::lexer::{tokenize, Tok, Token, Tokens};
use super::tree::{BinOp, Expr, Func};
use super::{reference_name, ReferenceName, MAX_REFERENCE_ORDER};

/// The tallest tree that [`parse`] accepts (each operator, sign and function
/// call is one level).
pub const MAX_DEPTH: usize = 128;

/// The deepest nesting of the source that [`parse`] accepts (each sign,
/// exponent, function call and parenthesis nests one level). Twice
/// [`MAX_DEPTH`] plus 2: the printed form of a tree (`Display`) may put every
/// unary operand in parentheses, which nests each of the tree's levels at most
/// twice, and must still parse back to the same tree.
pub const MAX_NESTING: usize = 2 * MAX_DEPTH + 2;

/// Parses `src` into an [`Expr`].
///
/// Names are resolved here: `y`, `t`, `yr`, `yr1`, `yr2` and `pi` are built in, the function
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

    fn error(&self, kind: Kind, span: Range<usize>, message: impl Into<String>) -> Box<ExprError> {
        Box::new(ExprError::new(kind, self.src, span, message))
    }

    /// The empty span at the end of the input.
    fn end(&self) -> Range<usize> {
        self.src.len()..self.src.len()
    }

    fn parse_all(&mut self) -> PResult<Expr> {
        if self.tokens.is_empty() && self.lex_error.is_none() {
            let message = "the expression is empty: expected a number, y, t, yr, yr1, yr2, pi, \
                           a constant or a function call";
            return Err(self.error(Kind::Empty, self.end(), message));
        }
        let parsed = self.parse_expr()?;
        match self.peek() {
            None => self.lex_error_at(None).map_or(Ok(parsed.expr), Err),
            Some(token) if token.tok == Tok::RParen => {
                let message = "unbalanced parenthesis: `)` has no matching `(`";
                Err(self.error(Kind::UnmatchedParen, token.span(), message))
            }
            Some(token) => Err(self.unexpected_after_operand(token, None)),
        }
    }

    fn parse_expr(&mut self) -> PResult<Parsed> {
        self.parse_chain(true)
    }

    /// A left-associative chain: of terms joined by `+ -` (`sums`), or else of
    /// unary operands joined by `* /`.
    fn parse_chain(&mut self, sums: bool) -> PResult<Parsed> {
        let operand = |p: &mut Self| {
            if sums {
                p.parse_chain(false)
            } else {
                p.parse_unary()
            }
        };
        let mut lhs = operand(self)?;
        let mut terms = 1;
        while let Some(token) = self.peek() {
            let op = match (token.tok, sums) {
                (Tok::Plus, true) => BinOp::Add,
                (Tok::Minus, true) => BinOp::Sub,
                (Tok::Star, false) => BinOp::Mul,
                (Tok::Slash, false) => BinOp::Div,
                _ => break,
            };
            self.pos += 1;
            let rhs = operand(self)?;
            terms += 1;
            let rhs_height = rhs.height;
            lhs = self.binary(op, lhs, rhs, token).map_err(|e| {
                // A long flat chain, not nesting, reached the limit: say so.
                if rhs_height < terms {
                    self.too_many_terms(token, sums)
                } else {
                    e
                }
            })?;
        }
        Ok(lhs)
    }

    /// Every recursion of the parser passes through here, so the depth is counted here.
    fn parse_unary(&mut self) -> PResult<Parsed> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.too_deep_here());
        }
        let parsed = match self.peek() {
            Some(token) if token.tok == Tok::Minus => {
                self.pos += 1;
                let caret_follows = self
                    .tokens
                    .get(self.pos + 1)
                    .is_some_and(|t| t.tok == Tok::Caret);
                match self.peek().map(|t| t.tok) {
                    Some(Tok::Num(v)) if !caret_follows => {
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
        match reference_name(name) {
            Some(ReferenceName::Order(k)) => return Ok(leaf(Expr::Yr(k))),
            Some(ReferenceName::TooHigh(digits)) => {
                return Err(self.reference_too_high(token, name, digits))
            }
            Some(ReferenceName::Malformed) | None => {}
        }
        let Some(func) = Func::from_name(name) else {
            return match self.constants.get(name) {
                Some(&value) => Ok(leaf(Expr::Const {
                    name: name.to_string(),
                    value,
                })),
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
    fn too_many_terms(&self, at: Token<'_>, sums: bool) -> Box<ExprError> {
        let (what, ops, example) = if sums {
            ("sum", "`+` or `-`", "(a + b + …) + (c + d + …)")
        } else {
            ("product", "`*` or `/`", "(a*b*…)*(c*d*…)")
        };
        let message = format!(
            "this {what} has too many terms: each {ops} of a chain adds one level to the \
             expression's tree, which may be at most {MAX_DEPTH} levels tall; group the terms \
             in parentheses, as in {example}"
        );
        self.error(Kind::TooDeep, at.span(), message)
    }

    #[cold]
    #[inline(never)]
    fn too_deep_here(&self) -> Box<ExprError> {
        let span = self.peek().map_or(self.end(), Token::span);
        let message = format!(
            "the expression is nested too deeply: at most {MAX_NESTING} levels of \
             parentheses, signs, exponents and function calls are allowed"
        );
        self.error(Kind::TooDeep, span, message)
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
            return self.error(Kind::UnexpectedEnd, self.end(), message);
        };
        let mut message = format!(
            "unexpected `{}`: expected an operand{after}",
            self.text(token)
        );
        if token.tok == Tok::Star && prev.is_some_and(|p| p.tok == Tok::Star) {
            message.push_str(" (powers are written `^`)");
        }
        self.error(Kind::UnexpectedToken, token.span(), message)
    }

    #[cold]
    #[inline(never)]
    fn call_paren_missing(&self, token: Token<'_>, name: &str) -> Box<ExprError> {
        if let Some(error) = self.lex_error_at(self.peek()) {
            return error;
        }
        let message =
            format!("`{name}` is a function: write its argument in parentheses, as in `{name}(y)`");
        self.error(Kind::MissingCallParen, token.span(), message)
    }

    #[cold]
    #[inline(never)]
    fn argument_count(&self, token: Token<'_>, name: &str, found: &str) -> Box<ExprError> {
        let message = format!("`{name}` takes exactly one argument, but {found}");
        self.error(Kind::ArgumentCount, token.span(), message)
    }

    /// The error for `found` (or the end) where the `)` closing `open` was due.
    #[cold]
    #[inline(never)]
    fn close_expected(
        &self,
        open: Token<'_>,
        func: Option<&str>,
        found: Option<Token<'_>>,
    ) -> Box<ExprError> {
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
                self.error(Kind::UnclosedParen, self.end(), message)
            }
        }
    }

    /// The error for `token` found where an operator, a `)` (inside `open`) or the end was due.
    fn unexpected_after_operand(
        &self,
        token: Token<'_>,
        open: Option<Token<'_>>,
    ) -> Box<ExprError> {
        let text = self.text(token);
        let prev = self.pos.checked_sub(1).and_then(|i| self.tokens.get(i));
        if let (Tok::LParen, Some(Tok::Name(name))) = (token.tok, prev.map(|t| t.tok)) {
            let message = format!(
                "unexpected `(` after `{name}`: `{name}` is not a function (write `{name}*(…)` for a product)"
            );
            return self.error(Kind::UnexpectedToken, token.span(), message);
        }
        let closing = match open {
            Some(open) => {
                let (line, column) = line_column(self.src, open.start);
                format!("`)` to close the `(` at {}", location_text(line, column))
            }
            None => "the end of the expression".to_string(),
        };
        let mut message =
            format!("unexpected `{text}`: expected an operator (+ - * / ^) or {closing}");
        if matches!(token.tok, Tok::Num(_) | Tok::Name(_) | Tok::LParen) {
            message.push_str("; a product needs an explicit `*`");
        }
        self.error(Kind::UnexpectedToken, token.span(), message)
    }

    #[cold]
    #[inline(never)]
    fn reference_too_high(&self, token: Token<'_>, name: &str, digits: &str) -> Box<ExprError> {
        let message = format!(
            "`{name}` is the reference's derivative of order {digits}, which a basis function \
             cannot use: the controller receives y_r … y_r^(ρ), and a basis term in y_r^(j) \
             needs y_r^(j+ρ−2), so j ≤ {MAX_REFERENCE_ORDER} (yr, yr1, yr2)"
        );
        self.error(Kind::ReferenceOrder, token.span(), message)
    }

    #[cold]
    #[inline(never)]
    fn unknown_name(&self, token: Token<'_>, name: &str) -> Box<ExprError> {
        let message = unknown_name_message(name, self.constants);
        self.error(Kind::UnknownName, token.span(), message)
    }

    fn binary(&self, op: BinOp, lhs: Parsed, rhs: Parsed, at: Token<'_>) -> PResult<Parsed> {
        let height = lhs.height.max(rhs.height);
        self.grow(Expr::binary(op, lhs.expr, rhs.expr), height, at)
    }

    /// `expr` over children at most `height` tall, unless that makes the tree too tall.
    fn grow(&self, expr: Expr, height: usize, at: Token<'_>) -> PResult<Parsed> {
        if height >= MAX_DEPTH {
            return Err(self.error(Kind::TooDeep, at.span(), too_deep()));
        }
        Ok(Parsed {
            expr,
            height: height + 1,
        })
    }
}

fn leaf(expr: Expr) -> Parsed {
    Parsed { expr, height: 1 }
}

fn too_deep() -> String {
    format!(
        "the expression is nested too deeply: at most {MAX_DEPTH} levels are allowed \
         (each operator, sign and function call nests one level)"
    )
}
