//! The REPL's line editing: completion of keywords, the names defined so far,
//! stdlib modules, units and `:` commands, and input that continues while a brace
//! is open (the rustyline helper).

use rustyline::completion::{Completer, Pair};
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use rustyline::{Context, Helper};

/// The reserved words of the grammar (`keyword` in `lang/src/dexl.pest`).
pub const KEYWORDS: &[&str] = &[
    "COMPLIANT_MOVE",
    "FREE_MOVE",
    "GUARDED_MOVE",
    "and",
    "at",
    "circle",
    "damping",
    "expect",
    "final",
    "finger",
    "fixed",
    "fixture",
    "for",
    "force",
    "forces",
    "grasp",
    "hand",
    "in",
    "joint",
    "let",
    "link",
    "load",
    "moment",
    "normal",
    "object",
    "of",
    "or",
    "over",
    "path",
    "point",
    "prismatic",
    "profile",
    "repeat",
    "report",
    "revolute",
    "rolls",
    "rot",
    "rotate",
    "rpy",
    "screw",
    "set",
    "slips",
    "stiffness",
    "surface",
    "task",
    "timeout",
    "tip",
    "to",
    "translate",
    "until",
    "use",
    "with",
    "within",
];

/// The REPL's commands with their one-line help, in the order `:help` lists them.
pub const COMMANDS: &[(&str, &str)] = &[
    (":load FILE", "check and run a script in the session"),
    (":check", "prove every move so far physically feasible"),
    (":grasp", "report the active grasp (`report grasp`)"),
    (
        ":forces [SPEC]",
        "report the grasp forces (`report forces with SPEC`)",
    ),
    (":pose [BODY]", "the pose of one body, or of every object"),
    (":joints", "the hands' joint positions (`report joints`)"),
    (
        ":step [N] [MOVE]",
        "advance the paused move N steps (default 1), or start MOVE paused",
    ),
    (":run", "run the paused move and what follows to the end"),
    (":undo", "go back to the state before the last statement"),
    (
        ":trace FILE|off",
        "stream the steps of what follows to FILE (.jsonl, .csv)",
    ),
    (
        ":plot WHAT [-o FILE]",
        "plot the trace: forces, margins, pose, joints or slip",
    ),
    (
        ":replay FILE",
        "the traced moves as a 3-D replay page (HTML)",
    ),
    (
        ":backend NAME",
        "run the moves to come on kinematic or styx",
    ),
    (":reset", "forget every definition and the world"),
    (":help", "this list"),
    (":quit", "leave (Ctrl-D does too)"),
];

/// Completion and continuation for the REPL; `names` are the words the session
/// has defined so far.
pub struct DexlHelper {
    /// Names defined so far (objects, fixtures, hands, contacts, tasks, lets).
    pub names: Vec<String>,
}

impl DexlHelper {
    /// Every completion of the word before `pos` in `line`: its start and the
    /// candidates, sorted.
    pub fn candidates(&self, line: &str, pos: usize) -> (usize, Vec<String>) {
        let before = &line[..pos];
        let start = before
            .char_indices()
            .rev()
            .find(|(_, c)| !(c.is_alphanumeric() || *c == '_' || *c == ':' || *c == '*'))
            .map_or(0, |(i, c)| i + c.len_utf8());
        let word = &before[start..];
        let mut out: Vec<String> = if word.starts_with(':') && start == 0 {
            COMMANDS
                .iter()
                .filter_map(|(c, _)| c.split(' ').next())
                .map(str::to_string)
                .collect()
        } else {
            let after_number = before[..start]
                .trim_end()
                .ends_with(|c: char| c.is_ascii_digit() || c == ')');
            let mut v: Vec<String> = KEYWORDS.iter().map(|k| k.to_string()).collect();
            v.extend(self.names.iter().cloned());
            for dir in ["hands", "shapes"] {
                v.extend(dexl_lang::stdlib::names(dir).iter().map(|n| n.to_string()));
            }
            if after_number || word.is_empty() {
                v.extend(dexl_lang::units::UNITS.iter().map(|u| u.symbol.to_string()));
            }
            v
        };
        out.retain(|c| c.starts_with(word) && c != word);
        out.sort();
        out.dedup();
        (start, out)
    }
}

/// Whether `input` leaves a brace or parenthesis open (comments ignored).
pub fn open_braces(input: &str) -> bool {
    let mut depth = 0i64;
    for line in input.lines() {
        let code = line.split("//").next().unwrap_or("");
        for c in code.chars() {
            match c {
                '{' | '(' | '[' => depth += 1,
                '}' | ')' | ']' => depth -= 1,
                _ => {}
            }
        }
    }
    depth > 0
}

impl Completer for DexlHelper {
    type Candidate = Pair;

    fn complete(
        &self,
        line: &str,
        pos: usize,
        _ctx: &Context<'_>,
    ) -> rustyline::Result<(usize, Vec<Pair>)> {
        let (start, words) = self.candidates(line, pos);
        Ok((
            start,
            words
                .into_iter()
                .map(|w| Pair {
                    display: w.clone(),
                    replacement: w,
                })
                .collect(),
        ))
    }
}

impl Hinter for DexlHelper {
    type Hint = String;
}

impl Highlighter for DexlHelper {}

impl Validator for DexlHelper {
    fn validate(&self, ctx: &mut ValidationContext) -> rustyline::Result<ValidationResult> {
        Ok(if open_braces(ctx.input()) {
            ValidationResult::Incomplete
        } else {
            ValidationResult::Valid(None)
        })
    }
}

impl Helper for DexlHelper {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn completes_keywords_names_modules_units_and_commands() {
        let h = DexlHelper {
            names: vec!["peg".into(), "pegboard".into()],
        };
        assert_eq!(
            h.candidates("GUA", 3),
            (0, vec!["GUARDED_MOVE".to_string()])
        );
        assert_eq!(
            h.candidates("report pose(pe", 14).1,
            vec!["peg".to_string(), "pegboard".to_string()]
        );
        assert_eq!(h.candidates("use hand karl", 13).1, vec!["karlsruhe"]);
        assert!(h
            .candidates("set timestep = 1 m", 18)
            .1
            .contains(&"ms".into()));
        assert_eq!(h.candidates(":und", 4), (0, vec![":undo".to_string()]));
    }

    #[test]
    fn input_continues_while_a_brace_is_open() {
        assert!(open_braces("object peg = sphere(radius = 1 cm) {"));
        assert!(!open_braces(
            "object peg = sphere(radius = 1 cm) {\n mass = 1 g\n}"
        ));
        assert!(!open_braces("report grasp // {"));
    }
}
