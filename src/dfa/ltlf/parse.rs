//! The LTLf formula grammar (docs/AUTOMATA.md), parsed with the column of
//! every token so that an error names where it is and what was expected.
//!
//! ```text
//! formula := imp ( "<->" imp )*                 left-associative
//! imp     := or ( "->" imp )?                   right-associative
//! or      := and ( "|" and )*
//! and     := until ( "&" until )*
//! until   := unary ( ( "U" | "R" ) until )?     right-associative
//! unary   := ( "!" | "X" | "WX" | "F" | "G" ) unary | primary
//! primary := "true" | "false" | LABEL | "(" formula ")"
//! ```
//!
//! Unicode spellings are accepted too: `¬ ∧ ∨ → ↔ ◇ □ ○`; `~`, `&&`, `||`,
//! `=>` and `<=>` are the ASCII alternatives.

use super::LtlfError;

/// A parsed formula; atoms are label indices.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Formula {
    True,
    False,
    Atom(usize),
    Not(Box<Formula>),
    And(Box<Formula>, Box<Formula>),
    Or(Box<Formula>, Box<Formula>),
    Implies(Box<Formula>, Box<Formula>),
    Iff(Box<Formula>, Box<Formula>),
    /// Strong next `X`: there is a next step and the operand holds there.
    Next(Box<Formula>),
    /// Weak next `WX`: there is no next step, or the operand holds there.
    WeakNext(Box<Formula>),
    Finally(Box<Formula>),
    Globally(Box<Formula>),
    Until(Box<Formula>, Box<Formula>),
    Release(Box<Formula>, Box<Formula>),
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Tok {
    Ident(String),
    LParen,
    RParen,
    Not,
    And,
    Or,
    Implies,
    Iff,
    Next,
    WeakNext,
    Finally,
    Globally,
    Until,
    Release,
    True,
    False,
    End,
}

impl Tok {
    fn show(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Not => "`!`".into(),
            Tok::And => "`&`".into(),
            Tok::Or => "`|`".into(),
            Tok::Implies => "`->`".into(),
            Tok::Iff => "`<->`".into(),
            Tok::Next => "`X`".into(),
            Tok::WeakNext => "`WX`".into(),
            Tok::Finally => "`F`".into(),
            Tok::Globally => "`G`".into(),
            Tok::Until => "`U`".into(),
            Tok::Release => "`R`".into(),
            Tok::True => "`true`".into(),
            Tok::False => "`false`".into(),
            Tok::End => "the end of the formula".into(),
        }
    }
}

/// Tokens with their 1-based columns (in characters); the last is `End`.
fn lex(text: &str) -> Result<Vec<(Tok, usize)>, LtlfError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        let starts = |s: &str| {
            let s: Vec<char> = s.chars().collect();
            chars[i..].starts_with(&s)
        };
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let mut j = i;
            while j < chars.len() && (chars[j].is_ascii_alphanumeric() || chars[j] == '_') {
                j += 1;
            }
            let word: String = chars[i..j].iter().collect();
            let tok = match word.as_str() {
                "X" => Tok::Next,
                "WX" => Tok::WeakNext,
                "F" => Tok::Finally,
                "G" => Tok::Globally,
                "U" => Tok::Until,
                "R" => Tok::Release,
                "true" => Tok::True,
                "false" => Tok::False,
                _ => Tok::Ident(word),
            };
            out.push((tok, col));
            i = j;
            continue;
        }
        let (tok, len) = if starts("<->") || starts("<=>") {
            (Tok::Iff, 3)
        } else if starts("->") || starts("=>") {
            (Tok::Implies, 2)
        } else if starts("&&") {
            (Tok::And, 2)
        } else if starts("||") {
            (Tok::Or, 2)
        } else {
            let t = match c {
                '(' => Tok::LParen,
                ')' => Tok::RParen,
                '!' | '~' | '¬' => Tok::Not,
                '&' | '∧' => Tok::And,
                '|' | '∨' => Tok::Or,
                '→' => Tok::Implies,
                '↔' => Tok::Iff,
                '○' => Tok::Next,
                '◇' => Tok::Finally,
                '□' => Tok::Globally,
                _ => {
                    return Err(LtlfError::at(
                        col,
                        format!(
                            "unexpected character `{c}`; expected a label, `true`, `false`, `(`, `)` or an operator (! & | -> <-> X WX F G U R)"
                        ),
                    ))
                }
            };
            (t, 1)
        };
        out.push((tok, col));
        i += len;
    }
    out.push((Tok::End, chars.len() + 1));
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    labels: &'a [String],
}

const EXPECT_FORMULA: &str =
    "a formula (a label, `true`, `false`, `(`, or one of the unary operators ! X WX F G)";

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }

    fn col(&self) -> usize {
        self.toks[self.pos].1
    }

    fn bump(&mut self) -> (Tok, usize) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }

    fn iff(&mut self) -> Result<Formula, LtlfError> {
        let mut f = self.imp()?;
        while *self.peek() == Tok::Iff {
            self.bump();
            f = Formula::Iff(Box::new(f), Box::new(self.imp()?));
        }
        Ok(f)
    }

    fn imp(&mut self) -> Result<Formula, LtlfError> {
        let f = self.or()?;
        if *self.peek() == Tok::Implies {
            self.bump();
            return Ok(Formula::Implies(Box::new(f), Box::new(self.imp()?)));
        }
        Ok(f)
    }

    fn or(&mut self) -> Result<Formula, LtlfError> {
        let mut f = self.and()?;
        while *self.peek() == Tok::Or {
            self.bump();
            f = Formula::Or(Box::new(f), Box::new(self.and()?));
        }
        Ok(f)
    }

    fn and(&mut self) -> Result<Formula, LtlfError> {
        let mut f = self.until()?;
        while *self.peek() == Tok::And {
            self.bump();
            f = Formula::And(Box::new(f), Box::new(self.until()?));
        }
        Ok(f)
    }

    fn until(&mut self) -> Result<Formula, LtlfError> {
        let f = self.unary()?;
        match self.peek() {
            Tok::Until => {
                self.bump();
                Ok(Formula::Until(Box::new(f), Box::new(self.until()?)))
            }
            Tok::Release => {
                self.bump();
                Ok(Formula::Release(Box::new(f), Box::new(self.until()?)))
            }
            _ => Ok(f),
        }
    }

    fn unary(&mut self) -> Result<Formula, LtlfError> {
        let wrap: fn(Box<Formula>) -> Formula = match self.peek() {
            Tok::Not => Formula::Not,
            Tok::Next => Formula::Next,
            Tok::WeakNext => Formula::WeakNext,
            Tok::Finally => Formula::Finally,
            Tok::Globally => Formula::Globally,
            _ => return self.primary(),
        };
        self.bump();
        Ok(wrap(Box::new(self.unary()?)))
    }

    fn primary(&mut self) -> Result<Formula, LtlfError> {
        let (tok, col) = self.bump();
        match tok {
            Tok::True => Ok(Formula::True),
            Tok::False => Ok(Formula::False),
            Tok::Ident(name) => match self.labels.iter().position(|l| *l == name) {
                Some(i) => Ok(Formula::Atom(i)),
                None => Err(LtlfError::at(
                    col,
                    format!(
                        "unknown label `{name}`; the labels of this environment are: {}",
                        self.labels.join(", ")
                    ),
                )),
            },
            Tok::LParen => {
                let f = self.iff()?;
                if *self.peek() != Tok::RParen {
                    return Err(LtlfError::at(
                        self.col(),
                        format!(
                            "expected `)` to close the `(` at column {col}, or an operator (& | -> <-> U R); found {}",
                            self.peek().show()
                        ),
                    ));
                }
                self.bump();
                Ok(f)
            }
            t => Err(LtlfError::at(
                col,
                format!("expected {EXPECT_FORMULA}; found {}", t.show()),
            )),
        }
    }
}

/// Parses `text` over `labels` (atoms are label names).
pub fn parse(text: &str, labels: &[String]) -> Result<Formula, LtlfError> {
    let mut p = Parser {
        toks: lex(text)?,
        pos: 0,
        labels,
    };
    let f = p.iff()?;
    if *p.peek() != Tok::End {
        return Err(LtlfError::at(
            p.col(),
            format!(
                "expected an operator (& | -> <-> U R) or the end of the formula; found {}",
                p.peek().show()
            ),
        ));
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels() -> Vec<String> {
        ["a", "b", "c"].iter().map(|s| s.to_string()).collect()
    }

    fn atom(i: usize) -> Box<Formula> {
        Box::new(Formula::Atom(i))
    }

    #[test]
    fn precedence_unary_then_until_then_and_or_implies() {
        use Formula::*;
        assert_eq!(
            parse("!a & b U c | F a -> X b", &labels()).unwrap(),
            Implies(
                Box::new(Or(
                    Box::new(And(
                        Box::new(Not(atom(0))),
                        Box::new(Until(atom(1), atom(2)))
                    )),
                    Box::new(Finally(atom(0)))
                )),
                Box::new(Next(atom(1)))
            )
        );
        // Right-associative U and ->; Unicode spellings.
        assert_eq!(
            parse("a U b U c", &labels()).unwrap(),
            Until(atom(0), Box::new(Until(atom(1), atom(2))))
        );
        assert_eq!(
            parse("◇(a ∧ ¬b) → □c", &labels()).unwrap(),
            parse("F (a & !b) -> G c", &labels()).unwrap()
        );
    }

    #[test]
    fn errors_name_the_column_and_what_was_expected() {
        let e = parse("F (a & )", &labels()).unwrap_err();
        assert_eq!(e.column, Some(8));
        assert!(e.message.contains("expected a formula"), "{e:?}");
        let e = parse("F (a & b", &labels()).unwrap_err();
        assert_eq!(e.column, Some(9));
        assert!(e.message.contains("close the `(` at column 3"), "{e:?}");
        let e = parse("F kye", &labels()).unwrap_err();
        assert_eq!(e.column, Some(3));
        assert!(
            e.message.contains("unknown label `kye`") && e.message.contains("a, b, c"),
            "{e:?}"
        );
        let e = parse("a b", &labels()).unwrap_err();
        assert_eq!(e.column, Some(3));
        let e = parse("a $ b", &labels()).unwrap_err();
        assert_eq!(e.column, Some(3));
        assert!(e.message.contains("unexpected character `$`"), "{e:?}");
        assert_eq!(parse("", &labels()).unwrap_err().column, Some(1));
    }
}
