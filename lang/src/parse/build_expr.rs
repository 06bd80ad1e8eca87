//! The AST builder for expressions and units: operator precedence (unary
//! minus, then `* /`, then `+ -`) read from the text between operands, tuples,
//! poses and unit factors.

use super::{ops_between, sp, Builder, Diagnostic, Rule, UnitOp};
use crate::ast::*;
use pest::iterators::Pair;

impl Builder<'_> {
    pub(super) fn unit(&mut self, p: Pair<Rule>) -> UnitExpr {
        let span = sp(&p);
        let mut factors = Vec::new();
        let input = self.text;
        let mut prev_end: Option<usize> = None;
        for q in p.into_inner() {
            let op = match prev_end {
                Some(e) if ops_between(input, e, q.as_span().start()).slash => UnitOp::Div,
                _ => UnitOp::Mul,
            };
            prev_end = Some(q.as_span().end());
            {
                {
                    let qs = sp(&q);
                    let mut it = q.into_inner();
                    let sym = sp(&it.next().expect("grammar: unit symbol"));
                    let pow = match it.next() {
                        Some(pw) => match pw.as_str().parse::<i8>() {
                            Ok(v) if (-9..=9).contains(&v) => v,
                            _ => {
                                self.errors.push(
                                    Diagnostic::new(
                                        "dexl::syntax::number",
                                        "unit power out of range",
                                        self.span(qs),
                                    )
                                    .label("powers go from -9 to 9"),
                                );
                                1
                            }
                        },
                        None => 1,
                    };
                    factors.push((op, sym, pow));
                }
            }
        }
        // Vectors grow to room for four first; most units have one or two factors.
        factors.shrink_to_fit();
        UnitExpr { factors, span }
    }

    pub(super) fn expr(&mut self, p: Pair<Rule>) -> Expr {
        let span = sp(&p);
        match p.as_rule() {
            Rule::expr => {
                let input = self.text;
                let mut prev_end = p.as_span().start();
                let children = p.into_inner();
                let mut probe = children.clone();
                if let (Some(q), None) = (probe.next(), probe.next()) {
                    // One operand (the usual case): what the chain building below
                    // gives for a single term, without its vectors.
                    let negs = ops_between(input, prev_end, q.as_span().start()).minus();
                    let mut e = self.expr(q);
                    if negs % 2 == 1 {
                        let s = Sp {
                            start: e.span.start.saturating_sub(1),
                            end: e.span.end,
                        };
                        e = Expr {
                            kind: ExprKind::Neg(Box::new(e)),
                            span: s,
                        };
                    }
                    if matches!(e.kind, ExprKind::Neg(_)) || e.span.start > span.start {
                        e.span = span;
                    }
                    return e;
                }
                // terms: (additive op, [(multiplicative op, operand)])
                let mut terms: Vec<(BinOp, Vec<(BinOp, Expr)>)> = Vec::new();
                for (i, q) in children.enumerate() {
                    let start = q.as_span().start();
                    let gap = ops_between(input, prev_end, start);
                    prev_end = q.as_span().end();
                    let (op, negs) = if i == 0 {
                        (BinOp::Add, gap.minus())
                    } else {
                        let op = match gap.first {
                            Some(b'+') => BinOp::Add,
                            Some(b'-') => BinOp::Sub,
                            Some(b'*') => BinOp::Mul,
                            _ => BinOp::Div,
                        };
                        (op, gap.minus_after_first)
                    };
                    let mut e = self.expr(q);
                    if negs % 2 == 1 {
                        let s = Sp {
                            start: e.span.start.saturating_sub(1),
                            end: e.span.end,
                        };
                        e = Expr {
                            kind: ExprKind::Neg(Box::new(e)),
                            span: s,
                        };
                    }
                    match op {
                        BinOp::Mul | BinOp::Div if !terms.is_empty() => {
                            if let Some(t) = terms.last_mut() {
                                t.1.push((op, e));
                            }
                        }
                        _ => terms.push((op, vec![(BinOp::Mul, e)])),
                    }
                }
                let mut built: Vec<(BinOp, Expr)> = terms
                    .into_iter()
                    .map(|(op, mut factors)| {
                        let e = if factors.len() == 1 {
                            factors.pop().map(|f| f.1).expect("one factor")
                        } else {
                            let mut it = factors.into_iter();
                            let first = it.next().map(|f| f.1).expect("first factor");
                            let rest: Vec<(BinOp, Expr)> = it.collect();
                            let s = Sp {
                                start: first.span.start,
                                end: rest.last().map(|r| r.1.span.end).unwrap_or(first.span.end),
                            };
                            Expr {
                                kind: ExprKind::Chain(Box::new(first), rest),
                                span: s,
                            }
                        };
                        (op, e)
                    })
                    .collect();
                if built.len() == 1 {
                    let mut e = built.pop().map(|b| b.1).expect("one term");
                    if matches!(e.kind, ExprKind::Neg(_)) || e.span.start > span.start {
                        e.span = span;
                    }
                    e
                } else {
                    let mut it = built.into_iter();
                    let first = it.next().map(|b| b.1).expect("first term");
                    Expr {
                        kind: ExprKind::Chain(Box::new(first), it.collect()),
                        span,
                    }
                }
            }
            Rule::pose_ang => {
                let input = self.text;
                let start = p.as_span().start();
                let q = p.into_inner().next().expect("grammar: unary operand");
                let negs = ops_between(input, start, q.as_span().start()).minus();
                let e = self.expr(q);
                if negs % 2 == 1 {
                    Expr {
                        kind: ExprKind::Neg(Box::new(e)),
                        span,
                    }
                } else {
                    e
                }
            }
            Rule::quantity => {
                let mut it = p.into_inner();
                let n = it.next().expect("grammar: number");
                let value = n.as_str().parse::<f64>().unwrap_or(f64::INFINITY);
                if !value.is_finite() {
                    self.errors.push(
                        Diagnostic::new(
                            "dexl::syntax::number",
                            "this number is too large",
                            self.span(sp(&n)),
                        )
                        .label("not a finite number")
                        .help("numbers must fit a 64-bit float (below 1.8e308)"),
                    );
                }
                let unit = it.next().map(|u| Box::new(self.unit(u)));
                Expr {
                    kind: ExprKind::Quantity { value, unit },
                    span,
                }
            }
            Rule::tuple => {
                let mut elems = Vec::new();
                let mut unit = None;
                for q in p.into_inner() {
                    if q.as_rule() == Rule::unit {
                        unit = Some(Box::new(self.unit(q)));
                    } else {
                        elems.push(self.expr(q));
                    }
                }
                if elems.len() == 1 && unit.is_none() {
                    let mut e = elems.pop().expect("one element");
                    e.span = span;
                    e
                } else {
                    // Room for exactly the elements (mostly three: a vector).
                    elems.shrink_to_fit();
                    Expr {
                        kind: ExprKind::Tuple(elems, unit),
                        span,
                    }
                }
            }
            Rule::word_ref => Expr {
                kind: ExprKind::Word(p.as_str().to_string()),
                span,
            },
            Rule::pose_lit => {
                let mut it = p.into_inner();
                let pos = self.expr(it.next().expect("grammar: position"));
                let mut orients = Vec::new();
                for o in it {
                    let q = o.into_inner().next().expect("grammar: orientation");
                    let os = sp(&q);
                    match q.as_rule() {
                        Rule::rot_axis => {
                            let mut qi = q.into_inner();
                            let ax = qi.next().expect("g").as_str().chars().next().unwrap_or('z');
                            let ang = self.expr(qi.next().expect("g"));
                            orients.push(Orient::Axis(ax, ang, os));
                        }
                        Rule::rot_vec => {
                            let mut qi = q.into_inner();
                            let ax = self.expr(qi.next().expect("g"));
                            let ang = self.expr(qi.next().expect("g"));
                            orients.push(Orient::Vector(ax, ang, os));
                        }
                        _ => {
                            let e = self.expr(q.into_inner().next().expect("g"));
                            orients.push(Orient::Rpy(e, os));
                        }
                    }
                }
                Expr {
                    kind: ExprKind::Pose(Box::new(pos), orients),
                    span,
                }
            }
            _ => {
                // Any other wrapper: descend into its only child.
                let inner = p.into_inner().next().expect("grammar: expression");
                self.expr(inner)
            }
        }
    }
}
