//! The checker: resolves names, computes the dimension of every expression,
//! checks ranges and move rules, expands task calls and `repeat`, and builds the
//! SI [`Program`] the runtime executes (docs/design.md §1, §3).
//!
//! It collects every error it can find rather than stopping at the first; a value
//! that failed to check becomes `Value::Unknown`, which is silently accepted
//! downstream so that one mistake gives one diagnostic, not a cascade.
//! Move rules follow the Karlsruhe paper §2: GUARDED_MOVE needs a sensor condition
//! (`until`), COMPLIANT_MOVE an object stiffness; FREE_MOVE takes neither.

mod backend;
mod body;
mod moves;
#[cfg(test)]
mod stream_tests;
mod sweep;
mod value;

use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic};
use crate::program::*;
use crate::stdlib;
use crate::units::Dimension;
use std::sync::Arc;

/// The checker's name tables (scopes, definitions, tasks) hash with FNV-1a:
/// the keys are short names from the script being checked, where SipHash's
/// resistance to chosen keys buys nothing and costs a good share of the check.
type HashMap<K, V> = std::collections::HashMap<K, V, std::hash::BuildHasherDefault<NameHasher>>;
/// See [`HashMap`].
type HashSet<K> = std::collections::HashSet<K, std::hash::BuildHasherDefault<NameHasher>>;

/// FNV-1a, 64 bit.
pub(crate) struct NameHasher(u64);

impl Default for NameHasher {
    fn default() -> Self {
        NameHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl std::hash::Hasher for NameHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}
pub(crate) use value::Value;

/// Largest number of statements an expanded program may have.
pub const MAX_STATEMENTS: usize = 100_000;

/// Deepest nesting of task calls (a task calling a task …), like the parser's
/// bracket nesting: the checker expands calls recursively.
pub const MAX_CALL_DEPTH: usize = 32;

/// What a global name refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Object,
    Fixture,
    Hand,
    Forces,
    Task,
}

impl Kind {
    fn article(self) -> &'static str {
        match self {
            Kind::Object => "an object",
            Kind::Fixture => "a fixture",
            Kind::Hand => "a hand",
            Kind::Forces => "a force area",
            Kind::Task => "a task",
        }
    }

    fn word(self) -> &'static str {
        match self {
            Kind::Object => "object",
            Kind::Fixture => "fixture",
            Kind::Hand => "hand",
            Kind::Forces => "force area",
            Kind::Task => "task",
        }
    }
}

/// A checker over one main script and the stdlib files it uses.
pub(crate) struct Checker {
    pub sources: Vec<(String, Arc<str>)>,
    pub file: u32,
    pub diags: Vec<Diagnostic>,
    pub prog: Program,
    pub names: HashMap<String, (Kind, Span)>,
    pub scopes: Vec<HashMap<String, Value>>,
    pub tasks: HashMap<String, (Arc<TaskDef>, u32)>,
    pub called: HashSet<String>,
    pub used: HashSet<String>,
    pub grasp: Option<GraspId>,
    /// The last grasp of the script had errors: it is still "a grasp" for what
    /// follows (no `move::no_grasp` cascade), but there is no grasp to check
    /// against.
    pub grasp_failed: bool,
    pub call_stack: Vec<CallSite>,
    pub statement_limit_hit: bool,
    /// Task bodies expanded so far (bounded like statements: a task calling
    /// another twice, 40 deep, would otherwise be checked 2⁴⁰ times).
    pub calls_expanded: usize,
    /// Whether `dexl::task::depth` has been reported (once: a chain of calls
    /// would report it at every task of the chain).
    pub depth_limit_hit: bool,
    /// Checking an uncalled task: no statements are kept, no `no_grasp` errors.
    pub dry: bool,
    settings_seen: HashMap<String, Span>,
    /// The `with backend` block being checked, if any (blocks do not nest).
    pub with_open: Option<Sp>,
    /// The backend of the `with backend` block being checked, if it names one.
    pub with_backend: Option<Backend>,
}

/// Source files: (name, text), indexed by `Span::file`.
pub(crate) type Sources = Vec<(String, Arc<str>)>;

/// One fragment to check: its syntax tree, or (a long fragment) only its
/// text, `sources[i]`, parsed batch by batch while it is checked, so that its
/// whole tree is never held (see [`Checker::stream`]).
#[derive(Clone, Copy)]
pub(crate) enum Input<'a> {
    /// The parsed fragment.
    Tree(&'a Script),
    /// The fragment's text, not parsed yet.
    Text,
}

impl<'a> From<Option<&'a Script>> for Input<'a> {
    /// The tree if there is one (see [`crate::parse::parse_short`]), else the text.
    fn from(tree: Option<&'a Script>) -> Self {
        tree.map_or(Input::Text, Input::Tree)
    }
}

/// How a streamed fragment ended (see [`Checker::stream`]).
enum Streamed {
    /// Every batch parsed and was checked.
    Checked,
    /// The fragment has syntax errors (these).
    Syntax(Vec<Diagnostic>),
    /// A batch did not parse: the fragment must be parsed whole and the check redone.
    Redo,
}

/// Checks a script given as fragments, fragment `i` being file `i` of `sources`,
/// each in the context of the ones before it (a session's input, line by line).
/// A fragment given as text that does not parse gives its syntax errors and no
/// program.
pub(crate) fn check_fragments(
    sources: Vec<(String, Arc<str>)>,
    inputs: &[Input<'_>],
) -> (Program, Vec<Diagnostic>, Sources) {
    let mut c = Checker {
        prog: Program {
            files: sources.iter().map(|(n, _)| n.clone()).collect(),
            ..Program::default()
        },
        sources: sources.clone(),
        file: 0,
        diags: Vec::new(),
        names: HashMap::default(),
        scopes: vec![HashMap::default()],
        tasks: HashMap::default(),
        called: HashSet::default(),
        used: HashSet::default(),
        grasp: None,
        grasp_failed: false,
        call_stack: Vec::new(),
        statement_limit_hit: false,
        calls_expanded: 0,
        depth_limit_hit: false,
        dry: false,
        settings_seen: HashMap::default(),
        with_open: None,
        with_backend: None,
    };
    for (i, input) in inputs.iter().enumerate() {
        c.file = i as u32;
        match input {
            Input::Tree(script) => c.items(&script.items),
            Input::Text => {
                let text = Arc::clone(&sources[i].1);
                match c.stream(&text) {
                    Streamed::Checked => {}
                    Streamed::Syntax(d) => return (Program::default(), d, sources),
                    Streamed::Redo => {
                        // Checked again from the start, this fragment parsed whole.
                        let script = match crate::parse::parse_whole(&text, i as u32) {
                            Ok(s) => s,
                            Err(d) => return (Program::default(), d, sources),
                        };
                        let mut redo = inputs.to_vec();
                        redo[i] = Input::Tree(&script);
                        return check_fragments(sources, &redo);
                    }
                }
            }
        }
    }
    c.file = 0;
    c.check_uncalled_tasks();
    c.prog.files = c.sources.iter().map(|(n, _)| n.clone()).collect();
    (c.prog, c.diags, c.sources)
}

impl Checker {
    /// A program span in the current file.
    pub fn sp(&self, s: Sp) -> Span {
        Span {
            file: self.file,
            start: s.start,
            end: s.end,
        }
    }

    /// The source text of a span of the current file.
    pub fn text(&self, s: Sp) -> &str {
        self.sources
            .get(self.file as usize)
            .and_then(|(_, t)| t.get(s.start..s.end))
            .unwrap_or("")
    }

    pub fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn items(&mut self, items: &[Item]) {
        // Tasks may be called before they are defined: register them first.
        for it in items {
            if let Item::Task(t) = it {
                self.register_task(t);
            }
        }
        self.items_after_tasks(items);
    }

    /// Checks a fragment's text batch by batch (see [`crate::parse::Stream`]):
    /// its tasks first, each parsed alone, then every batch, whose tree is
    /// dropped once it is checked. Memory holds one batch's tree, not the
    /// fragment's (docs/running.md, "Memory").
    fn stream(&mut self, text: &str) -> Streamed {
        let mut s = match crate::parse::Stream::new(text, self.file) {
            Ok(s) => s,
            Err(d) => return Streamed::Syntax(vec![*d]),
        };
        let Some(tasks) = s.tasks() else {
            return Streamed::Redo;
        };
        for it in &tasks {
            if let Item::Task(t) = it {
                self.register_task(t);
            }
        }
        while let Some(batch) = s.next_batch() {
            let Some(items) = batch else {
                return Streamed::Redo;
            };
            // A tree with builder errors is not checked: its errors are the answer.
            if !s.has_errors() {
                self.items_after_tasks(&items);
            }
        }
        match s.into_errors() {
            e if e.is_empty() => Streamed::Checked,
            e => Streamed::Syntax(e),
        }
    }

    /// The items of a fragment whose tasks are registered (tasks are skipped).
    fn items_after_tasks(&mut self, items: &[Item]) {
        for it in items {
            match it {
                Item::Use(u) => self.use_item(&u.kind, &u.name, &u.opts, u.opts_span, u.span),
                Item::Set { name, value, span } => self.set_item(name, value, *span),
                Item::Body(b) => self.body(b),
                Item::Hand(h) => self.hand(h),
                Item::Grasp(g) => self.grasp_def(g),
                Item::Forces(f) => self.forces(f),
                Item::Task(_) => {}
                Item::Stmt(s) => {
                    let out = self.stmt(s);
                    self.push_statements(out, s_span(s));
                }
            }
        }
    }

    pub fn push_statements(&mut self, out: Vec<Statement>, span: Sp) {
        if self.dry {
            return;
        }
        if self.prog.statements.len() + out.len() > MAX_STATEMENTS {
            if !self.statement_limit_hit {
                self.statement_limit_hit = true;
                let d = Diagnostic::new(
                    "dexl::range::limit",
                    format!("the expanded program has more than {MAX_STATEMENTS} statements"),
                    self.sp(span),
                )
                .label("expanding this goes over the limit")
                .help("lower the `repeat` counts");
                self.err(d);
            }
            return;
        }
        self.prog.statements.extend(out);
    }

    /// Defines a global name, reporting duplicates.
    pub fn define(&mut self, name: &Name, kind: Kind) -> bool {
        let span = self.sp(name.span);
        if let Some((k, prev)) = self.names.get(&name.text).copied() {
            let mut d = Diagnostic::new(
                "dexl::name::duplicate",
                format!("`{}` is already defined (as {})", name.text, k.article()),
                span,
            )
            .label(format!("second definition of `{}`", name.text))
            .help("choose another name");
            if prev.file == span.file {
                d = d.note(prev, "first defined here");
            }
            self.err(d);
            return false;
        }
        self.names.insert(name.text.clone(), (kind, span));
        true
    }

    /// Resolves a global name of one of the `kinds`, reporting unknown and wrong-kind names.
    pub fn resolve(&mut self, name: &Name, kinds: &[Kind], what: &str) -> Option<Kind> {
        let noun = what.trim_start_matches("an ").trim_start_matches("a ");
        match self.names.get(&name.text).copied() {
            Some((k, _)) if kinds.contains(&k) => Some(k),
            Some((k, _)) => {
                let d = Diagnostic::new(
                    "dexl::name::kind",
                    format!("`{}` is {}, not {what}", name.text, k.article()),
                    self.sp(name.span),
                )
                .label(format!("expected {what}"));
                let cands: Vec<String> = self
                    .names
                    .iter()
                    .filter(|(_, (k, _))| kinds.contains(k))
                    .map(|(n, _)| n.clone())
                    .collect();
                let d = match cands.len() {
                    0 => d,
                    1 => d.help(format!("the only {noun} here is `{}`", cands[0])),
                    _ => {
                        let mut c = cands;
                        c.sort();
                        d.help(format!("{noun}s here: {}", c.join(", ")))
                    }
                };
                self.err(d);
                None
            }
            None => {
                let cands: Vec<String> = self
                    .names
                    .iter()
                    .filter(|(_, (k, _))| kinds.contains(k))
                    .map(|(n, _)| n.clone())
                    .collect();
                let help = did_you_mean(&name.text, cands.iter().map(|s| s.as_str()));
                let d = Diagnostic::new(
                    "dexl::name::unknown",
                    format!("unknown {noun} `{}`", name.text),
                    self.sp(name.span),
                )
                .label(format!("no {noun} of this name"))
                .maybe_help(help.or_else(|| {
                    if cands.is_empty() {
                        Some(format!("define it first, e.g. `{}`", example_def(kinds[0])))
                    } else {
                        None
                    }
                }));
                self.err(d);
                None
            }
        }
    }

    fn use_item(
        &mut self,
        kind: &Name,
        name: &Name,
        opts: &[Arg],
        opts_span: Option<Sp>,
        span: Sp,
    ) {
        match kind.text.as_str() {
            "backend" => {
                let Some(b) = self.backend_named(name) else {
                    return;
                };
                if let Some((styx, rapier)) = self.backend_options(b, name, opts, opts_span) {
                    self.prog.settings.backend = b;
                    self.prog.settings.styx = styx;
                    self.prog.settings.rapier = rapier;
                }
            }
            k => {
                if let Some(osp) = opts_span {
                    let d = Diagnostic::new(
                        "dexl::arg::unknown",
                        format!("`use {k}` takes no options"),
                        self.sp(osp),
                    )
                    .label("no options here")
                    .help(format!(
                        "write `use {k} {}`; only `use backend styx(…)` takes options",
                        name.text
                    ));
                    self.err(d);
                }
                let dir = if k == "hand" { "hands" } else { "shapes" };
                let key = format!("{dir}/{}", name.text);
                let Some(text) = stdlib::file(dir, &name.text) else {
                    let avail = stdlib::names(dir);
                    let d = Diagnostic::new(
                        "dexl::use::unknown",
                        format!("the stdlib has no {k} `{}`", name.text),
                        self.sp(name.span),
                    )
                    .label("not in the stdlib")
                    .help(
                        did_you_mean(&name.text, avail.iter().copied())
                            .unwrap_or_else(|| format!("available: {}", avail.join(", "))),
                    );
                    self.err(d);
                    return;
                };
                if !self.used.insert(key.clone()) {
                    return;
                }
                let file_name = format!("<stdlib>/{key}.dex");
                let id = self.sources.len() as u32;
                self.sources.push((file_name, Arc::from(text)));
                match crate::parse::parse(text, id) {
                    Ok(script) => {
                        let saved = self.file;
                        self.file = id;
                        self.items(&script.items);
                        self.file = saved;
                    }
                    Err(mut e) => {
                        self.diags.append(&mut e);
                        let d = Diagnostic::new(
                            "dexl::use::unknown",
                            format!("the stdlib file for `{}` does not parse", name.text),
                            self.sp(span),
                        );
                        self.err(d);
                    }
                }
            }
        }
    }

    fn set_item(&mut self, name: &Name, value: &Expr, span: Sp) {
        let s = self.sp(span);
        if let Some(prev) = self.settings_seen.insert(name.text.clone(), s) {
            let d = Diagnostic::new(
                "dexl::arg::duplicate",
                format!("`{}` is set twice", name.text),
                self.sp(name.span),
            )
            .label("second setting")
            .note(prev, "first set here");
            self.err(d);
        }
        match name.text.as_str() {
            "timestep" => {
                if let Some(v) = self.num(value, Dimension::TIME, "the timestep") {
                    if self.positive(v, value.span, "the timestep") {
                        self.prog.settings.timestep_s = v;
                    }
                }
            }
            "gravity" => {
                if let Some(v) = self.vec3(value, Dimension::ACCELERATION, "gravity") {
                    self.prog.settings.gravity_m_s2 = v;
                }
            }
            other => {
                let d = Diagnostic::new(
                    "dexl::arg::unknown",
                    format!("unknown setting `{other}`"),
                    self.sp(name.span),
                )
                .label("not a setting")
                .help(
                    did_you_mean(other, ["timestep", "gravity"])
                        .unwrap_or_else(|| "settings are `timestep` and `gravity`".into()),
                );
                self.err(d);
            }
        }
    }

    fn forces(&mut self, f: &ForcesDef) {
        self.define(&f.name, Kind::Forces);
        let mut area = ForceArea {
            name: f.name.text.clone(),
            force_n: [[0.0; 2]; 3],
            moment_n_m: [[0.0; 2]; 3],
            span: self.sp(f.span),
            sweep: None,
        };
        let mut seen: HashMap<String, Sp> = HashMap::default();
        for (c, iv) in &f.ranges {
            if let Some(prev) = seen.insert(c.text.clone(), c.span) {
                let d = Diagnostic::new(
                    "dexl::arg::duplicate",
                    format!(
                        "`{}` is given twice in force area `{}`",
                        c.text, f.name.text
                    ),
                    self.sp(c.span),
                )
                .label("second range")
                .note(self.sp(prev), "first range");
                self.err(d);
                continue;
            }
            let (dim, what) = if c.text.starts_with('f') {
                (Dimension::FORCE, format!("the range of {}", c.text))
            } else {
                (Dimension::MOMENT, format!("the range of {}", c.text))
            };
            if let Some([lo, hi]) = self.interval(iv, dim, &what) {
                let idx = match &c.text[1..] {
                    "x" => 0,
                    "y" => 1,
                    _ => 2,
                };
                if c.text.starts_with('f') {
                    area.force_n[idx] = [lo, hi];
                } else {
                    area.moment_n_m[idx] = [lo, hi];
                }
            }
        }
        let id = ForceAreaId::of(self.prog.force_areas.len());
        self.prog.force_areas.push(area);
        if let Some(sw) = &f.sweep {
            // Checked after the area is known: the swept task may plan over it.
            let sweep = self.sweep_clause(sw, id).map(Box::new);
            self.prog.force_areas[id.index()].sweep = sweep;
        }
    }

    fn register_task(&mut self, t: &Arc<TaskDef>) {
        if self.define(&t.name, Kind::Task) {
            let mut seen: HashMap<&str, Sp> = HashMap::default();
            for (p, _) in &t.params {
                if let Some(prev) = seen.insert(&p.text, p.span) {
                    let d = Diagnostic::new(
                        "dexl::name::duplicate",
                        format!("parameter `{}` is declared twice", p.text),
                        self.sp(p.span),
                    )
                    .label("second declaration")
                    .note(self.sp(prev), "first declaration");
                    self.err(d);
                }
            }
            self.tasks
                .insert(t.name.text.clone(), (Arc::clone(t), self.file));
        }
    }

    fn check_uncalled_tasks(&mut self) {
        let mut names: Vec<String> = self
            .tasks
            .keys()
            .filter(|n| !self.called.contains(*n))
            .cloned()
            .collect();
        names.sort();
        for n in names {
            let (t, file) = self.tasks[&n].clone();
            let saved_file = self.file;
            let saved_dry = self.dry;
            self.file = file;
            self.dry = true;
            if self.grasp.is_none() && !self.prog.grasps.is_empty() {
                self.grasp = Some(GraspId::of(self.prog.grasps.len() - 1));
            }
            let mut scope = HashMap::default();
            for (p, default) in &t.params {
                let v = match default {
                    Some(e) => self.eval(e),
                    None => Value::Unknown,
                };
                scope.insert(p.text.clone(), v);
            }
            self.scopes.push(scope);
            self.call_stack.push(CallSite {
                task: n.clone(),
                span: self.sp(t.name.span),
            });
            for s in &t.body {
                self.stmt(s);
            }
            self.call_stack.pop();
            self.scopes.pop();
            self.file = saved_file;
            self.dry = saved_dry;
        }
    }

    /// Checks a statement; returns the program statements it expands to.
    pub fn stmt(&mut self, s: &Stmt) -> Vec<Statement> {
        match s {
            Stmt::Let { name, value, .. } => {
                let mut v = self.eval(value);
                if let Value::Word(w) = &v {
                    let w = w.clone();
                    self.unknown_word(&w, value.span);
                    v = Value::Unknown;
                }
                if let Some(scope) = self.scopes.last_mut() {
                    scope.insert(name.text.clone(), v);
                }
                Vec::new()
            }
            Stmt::Move(m) => self
                .move_stmt(m)
                .map(|m| Statement::Move(Box::new(m)))
                .into_iter()
                .collect(),
            Stmt::Call { name, args, span } => self.call(name, args, *span),
            Stmt::Repeat { count, body, span } => {
                let n = self.count(count);
                self.scopes.push(HashMap::default());
                let mut once = Vec::new();
                for st in body {
                    once.extend(self.stmt(st));
                }
                self.scopes.pop();
                let n = n.unwrap_or(0);
                if once.len().saturating_mul(n) > MAX_STATEMENTS {
                    if !self.statement_limit_hit && !self.dry {
                        self.statement_limit_hit = true;
                        let d = Diagnostic::new(
                            "dexl::range::limit",
                            format!("this repeat expands to more than {MAX_STATEMENTS} statements"),
                            self.sp(*span),
                        )
                        .label(format!("{n} × {} statements", once.len()))
                        .help("lower the repeat count");
                        self.err(d);
                    }
                    return Vec::new();
                }
                let mut out = Vec::with_capacity(once.len() * n);
                for _ in 0..n {
                    out.extend(once.iter().cloned());
                }
                out
            }
            Stmt::With(w) => self.with_block(&w.backend, &w.opts, w.opts_span, &w.body, w.span),
            Stmt::Report(r) => self
                .report(r)
                .map(|r| Statement::Report(Box::new(r)))
                .into_iter()
                .collect(),
            Stmt::Expect(e) => self
                .expect(e)
                .map(|e| Statement::Expect(Box::new(e)))
                .into_iter()
                .collect(),
            Stmt::Load {
                object,
                wrench,
                span,
            } => {
                let ok = self
                    .resolve(object, &[Kind::Object], "an object")
                    .and_then(|_| self.prog.object_id(&object.text));
                let w = self.wrench(wrench);
                match (ok, w) {
                    (Some(id), Some(w)) => vec![Statement::Load(Box::new(Load {
                        object: id,
                        wrench: w,
                        span: self.sp(*span),
                    }))],
                    _ => Vec::new(),
                }
            }
        }
    }

    fn count(&mut self, e: &Expr) -> Option<usize> {
        let v = self.num(e, Dimension::DIMENSIONLESS, "the repeat count")?;
        if v < 0.0 || v.fract() != 0.0 || v > MAX_STATEMENTS as f64 {
            let d = Diagnostic::new(
                "dexl::range::count",
                format!(
                    "the repeat count must be a whole number from 0 to {MAX_STATEMENTS}, found {v}"
                ),
                self.sp(e.span),
            )
            .label("not a valid count");
            self.err(d);
            return None;
        }
        Some(v as usize)
    }

    pub(super) fn call(&mut self, name: &Name, args: &[Arg], span: Sp) -> Vec<Statement> {
        if self.resolve(name, &[Kind::Task], "a task").is_none() {
            for a in args {
                self.eval(&a.value);
            }
            return Vec::new();
        }
        let Some((task, file)) = self.tasks.get(&name.text).cloned() else {
            return Vec::new();
        };
        if self.call_stack.iter().any(|c| c.task == name.text) {
            let d = Diagnostic::new(
                "dexl::task::recursion",
                format!("task `{}` calls itself", name.text),
                self.sp(name.span),
            )
            .label("recursive call")
            .help("tasks are expanded at check time; use `repeat n { … }` to repeat moves");
            self.err(d);
            return Vec::new();
        }
        if self.call_stack.len() >= MAX_CALL_DEPTH {
            if std::mem::replace(&mut self.depth_limit_hit, true) {
                return Vec::new();
            }
            let d = Diagnostic::new(
                "dexl::task::depth",
                format!("task calls are nested more than {MAX_CALL_DEPTH} deep here"),
                self.sp(name.span),
            )
            .label(format!("call number {}", self.call_stack.len() + 1))
            .help("call fewer tasks inside tasks; `repeat n { … }` repeats without nesting");
            self.err(d);
            return Vec::new();
        }
        self.calls_expanded += 1;
        if self.calls_expanded > MAX_STATEMENTS {
            if !self.statement_limit_hit {
                self.statement_limit_hit = true;
                let d = Diagnostic::new(
                    "dexl::range::limit",
                    format!("the script expands more than {MAX_STATEMENTS} task calls"),
                    self.sp(span),
                )
                .label("one call too many")
                .help("call tasks fewer times");
                self.err(d);
            }
            return Vec::new();
        }
        if !self.dry {
            self.called.insert(name.text.clone());
        }
        // Bind arguments in the caller's scope.
        let mut bound: HashMap<String, Value> = HashMap::default();
        let mut positional = 0usize;
        for a in args {
            let v = self.eval(&a.value);
            let pname = match &a.name {
                Some(n) => {
                    if !task.params.iter().any(|(p, _)| p.text == n.text) {
                        let help =
                            did_you_mean(&n.text, task.params.iter().map(|(p, _)| p.text.as_str()));
                        let d = Diagnostic::new(
                            "dexl::arg::unknown",
                            format!("task `{}` has no parameter `{}`", name.text, n.text),
                            self.sp(n.span),
                        )
                        .label("unknown parameter")
                        .maybe_help(help.or_else(|| Some(param_list(&task))));
                        self.err(d);
                        continue;
                    }
                    n.text.clone()
                }
                None => {
                    let Some((p, _)) = task.params.get(positional) else {
                        let d = Diagnostic::new(
                            "dexl::type::arity",
                            format!(
                                "task `{}` takes {} argument(s), found more",
                                name.text,
                                task.params.len()
                            ),
                            self.sp(a.span),
                        )
                        .label("extra argument")
                        .help(param_list(&task));
                        self.err(d);
                        continue;
                    };
                    positional += 1;
                    p.text.clone()
                }
            };
            if bound.insert(pname.clone(), v).is_some() {
                let d = Diagnostic::new(
                    "dexl::arg::duplicate",
                    format!("parameter `{pname}` is given twice"),
                    self.sp(a.span),
                )
                .label("second value");
                self.err(d);
            }
        }
        let saved_file = self.file;
        self.file = file;
        let mut scope = HashMap::default();
        let mut missing = Vec::new();
        for (p, default) in &task.params {
            let v = match bound.remove(&p.text) {
                Some(v) => v,
                None => match default {
                    Some(e) => self.eval(e),
                    None => {
                        missing.push(p.text.clone());
                        Value::Unknown
                    }
                },
            };
            scope.insert(p.text.clone(), v);
        }
        self.file = saved_file;
        if !missing.is_empty() {
            let d = Diagnostic::new(
                "dexl::arg::missing",
                format!(
                    "task `{}` needs a value for {}",
                    name.text,
                    missing
                        .iter()
                        .map(|m| format!("`{m}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                self.sp(span),
            )
            .label("missing argument")
            .help(format!("write `{}({} = …)`", name.text, missing[0]));
            self.err(d);
        }
        self.call_stack.push(CallSite {
            task: name.text.clone(),
            span: self.sp(span),
        });
        let globals = self.scopes[0].clone();
        let saved_scopes = std::mem::replace(&mut self.scopes, vec![globals, scope]);
        self.file = file;
        let mut out = Vec::new();
        for s in &task.body {
            out.extend(self.stmt(s));
            if out.len() > MAX_STATEMENTS {
                break;
            }
        }
        self.file = saved_file;
        self.scopes = saved_scopes;
        self.call_stack.pop();
        out
    }

    /// The active grasp, or a `no_grasp` error at `span`.
    pub fn active_grasp(&mut self, span: Sp, what: &str) -> Option<GraspId> {
        if self.grasp.is_none() && !self.dry && !self.grasp_failed {
            let d = Diagnostic::new(
                "dexl::move::no_grasp",
                format!("{what} needs a grasp, but no grasp is defined before it"),
                self.sp(span),
            )
            .label("no object is held here")
            .help("define `grasp OBJECT with HAND { … }` before this line");
            self.err(d);
        }
        self.grasp
    }
}

fn s_span(s: &Stmt) -> Sp {
    match s {
        Stmt::Let { span, .. }
        | Stmt::Call { span, .. }
        | Stmt::Repeat { span, .. }
        | Stmt::Load { span, .. } => *span,
        Stmt::With(w) => w.span,
        Stmt::Move(m) => m.span,
        Stmt::Report(r) => r.span,
        Stmt::Expect(e) => e.span,
    }
}

fn param_list(t: &TaskDef) -> String {
    if t.params.is_empty() {
        format!("`{}` takes no parameters", t.name.text)
    } else {
        format!(
            "parameters: {}",
            t.params
                .iter()
                .map(|(p, _)| p.text.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

fn example_def(k: Kind) -> &'static str {
    match k {
        Kind::Object => "object ball = sphere(radius = 20 mm) { mass = 50 g }",
        Kind::Fixture => "fixture table = plane()",
        Kind::Hand => "use hand karlsruhe",
        Kind::Forces => "forces area { fz in [0, 1] N }",
        Kind::Task => "task name() { … }",
    }
}
