//! `dexl fmt`: the canonical layout of a script, keeping every comment.
//!
//! The formatter works line by line on tokens (the grammar ignores newlines, so
//! the user's line breaks are kept): indentation is 4 spaces per open brace,
//! move clauses on their own line (`force …`, `until …`, `stiffness …`) are
//! indented one more level under their move, spacing between tokens is
//! normalised (`a, b`, `x = 1`, `f1: PF`), and runs of blank lines shrink to
//! one. `*`, `/` and `-` keep whether they were written tight (`N*mm`, `-3`) or
//! spaced (`a * b`, `a - b`), so units and arithmetic both survive. The output
//! is a fixed point: formatting it again changes nothing.

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Punct(String),
    Comment(String),
}

struct LexTok {
    tok: Tok,
    space_before: bool,
    space_after: bool,
}

fn lex_line(line: &str) -> Vec<LexTok> {
    let chars: Vec<char> = line.chars().collect();
    let mut out: Vec<LexTok> = Vec::new();
    let mut i = 0;
    let mut space = false;
    while i < chars.len() {
        let c = chars[i];
        if c == ' ' || c == '\t' || c == '\r' || c == '\u{FEFF}' {
            space = true;
            if let Some(last) = out.last_mut() {
                last.space_after = true;
            }
            i += 1;
            continue;
        }
        let start = i;
        let tok = if c == '/' && chars.get(i + 1) == Some(&'/') {
            let s: String = chars[i..].iter().collect();
            i = chars.len();
            Tok::Comment(s.trim_end().to_string())
        } else if c.is_alphanumeric()
            || c == '_'
            || (c == '.'
                && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit())
                && !out
                    .last()
                    .is_some_and(|t| matches!(t.tok, Tok::Word(_)) && !space))
        {
            let number = c.is_ascii_digit() || c == '.';
            i += 1;
            while i < chars.len() {
                let d = chars[i];
                let exp_sign = number
                    && (d == '+' || d == '-')
                    && matches!(chars[i - 1], 'e' | 'E')
                    && chars[start..i - 1]
                        .iter()
                        .all(|x| x.is_ascii_digit() || *x == '.');
                if d.is_alphanumeric() || d == '_' || (number && d == '.') || exp_sign {
                    i += 1;
                } else {
                    break;
                }
            }
            Tok::Word(chars[start..i].iter().collect())
        } else {
            let two: String = chars[i..(i + 2).min(chars.len())].iter().collect();
            if two == "<=" || two == ">=" {
                i += 2;
                Tok::Punct(two)
            } else {
                i += 1;
                Tok::Punct(c.to_string())
            }
        };
        let _ = start;
        out.push(LexTok {
            tok,
            space_before: space,
            space_after: false,
        });
        space = false;
    }
    out
}

const CLAUSE_WORDS: &[&str] = &[
    "force",
    "until",
    "stiffness",
    "damping",
    "profile",
    "in",
    "at",
    "or",
    "and",
    "load",
    "moment",
];
const MOVE_WORDS: &[&str] = &["FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE"];

fn is_word(t: &Tok) -> bool {
    matches!(t, Tok::Word(_))
}

fn punct(t: &Tok) -> Option<&str> {
    match t {
        Tok::Punct(p) => Some(p.as_str()),
        _ => None,
    }
}

/// Formats one line's tokens.
fn render_line(toks: &[LexTok]) -> String {
    let mut s = String::new();
    let mut prev: Option<&LexTok> = None;
    for (k, t) in toks.iter().enumerate() {
        let space = match prev {
            None => false,
            Some(p) => space_between(p, t, toks.get(k + 1)),
        };
        if space {
            s.push(' ');
        }
        match &t.tok {
            Tok::Word(w) | Tok::Punct(w) | Tok::Comment(w) => s.push_str(w),
        }
        prev = Some(t);
    }
    s
}

fn space_between(p: &LexTok, t: &LexTok, _next: Option<&LexTok>) -> bool {
    if let Tok::Comment(_) = t.tok {
        return true;
    }
    let pp = punct(&p.tok);
    let tp = punct(&t.tok);
    // Tight operators keep their written spacing.
    if let Some(op) = pp {
        match op {
            "(" | "[" | "." | "^" => return false,
            "*" | "/" => return p.space_after,
            "-" => return p.space_after,
            "," | ":" | "=" | "<" | ">" | "<=" | ">=" | "+" | "{" | "}" => return true,
            ")" | "]" => {
                return match tp {
                    Some(")" | "]" | "," | "." | ":" | "^") => false,
                    Some("*" | "/" | "(") => t.space_before,
                    _ => true,
                }
            }
            _ => {}
        }
    }
    match tp {
        Some(")" | "]" | "," | "." | ":" | "^") => false,
        Some("*" | "/" | "-") => t.space_before,
        Some("(") => {
            // `name(args)` stays tight; `translate (…)` keeps its space.
            t.space_before || !is_word(&p.tok)
        }
        _ => true,
    }
}

/// Formats a whole script (which the caller has checked parses).
pub fn format(text: &str) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut depth: usize = 0;
    let mut paren: usize = 0;
    let mut in_move = false;
    let mut blank_pending = false;
    for raw in text.lines() {
        let toks = lex_line(raw);
        if toks.is_empty() {
            blank_pending = !out.is_empty();
            continue;
        }
        let first = &toks[0].tok;
        let closes = matches!(first, Tok::Punct(p) if p == "}");
        let first_word = match first {
            Tok::Word(w) => w.as_str(),
            _ => "",
        };
        let is_comment_line = matches!(first, Tok::Comment(_));
        let mut level = depth;
        if closes {
            level = level.saturating_sub(1);
        }
        let continuation =
            paren > 0 || (in_move && !is_comment_line && CLAUSE_WORDS.contains(&first_word));
        if continuation {
            level += 1;
        }
        if MOVE_WORDS.contains(&first_word) {
            in_move = true;
        } else if !continuation && !is_comment_line {
            in_move = false;
        }
        // Blank lines: at most one, none right after `{` or before `}`.
        if blank_pending {
            let after_open = out.last().is_some_and(|l| l.trim_end().ends_with('{'));
            if !after_open && !closes {
                out.push(String::new());
            }
        }
        blank_pending = false;
        let body = render_line(&toks);
        out.push(format!("{}{}", "    ".repeat(level), body));
        for t in &toks {
            if let Tok::Punct(p) = &t.tok {
                match p.as_str() {
                    "{" => {
                        depth += 1;
                        in_move = false;
                    }
                    "}" => depth = depth.saturating_sub(1),
                    "(" | "[" => paren += 1,
                    ")" | "]" => paren = paren.saturating_sub(1),
                    _ => {}
                }
            }
        }
    }
    let mut s = out.join("\n");
    s.push('\n');
    if s.trim().is_empty() {
        return String::new();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::format;

    #[test]
    fn spacing_and_indentation() {
        let src = "object  peg=cylinder(radius=6 mm,height=60 mm){\nmass=40 g   // light\n}\n\n\n\nFREE_MOVE translate (0,0,-50) mm in 2 s\nforce stable(min_security=0.3)\n";
        let want = "object peg = cylinder(radius = 6 mm, height = 60 mm) {\n    mass = 40 g // light\n}\n\nFREE_MOVE translate (0, 0, -50) mm in 2 s\n    force stable(min_security = 0.3)\n";
        assert_eq!(format(src), want);
        assert_eq!(format(want), want);
    }

    #[test]
    fn units_stay_tight_and_arithmetic_spaced() {
        let src = "let k = 2 * x - 3 N*mm/rad\nlet y = -3 mm\n";
        assert_eq!(format(src), src);
    }
}
