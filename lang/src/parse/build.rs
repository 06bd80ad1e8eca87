//! The AST builder for items and statements: objects, hands, grasps, force
//! areas, tasks, moves with their clauses and conditions, reports and
//! expectations, from the fast grammar's pairs.

use super::{cmp_op, name, sp, Builder, Rule, Span};
use crate::ast::*;
use pest::iterators::Pair;

impl Builder<'_> {
    pub(super) fn span(&self, s: Sp) -> Span {
        Span {
            file: self.file,
            start: s.start,
            end: s.end,
        }
    }

    pub(super) fn item(&mut self, p: Pair<Rule>) -> Item {
        let span = sp(&p);
        match p.as_rule() {
            Rule::use_item => {
                let mut it = p.into_inner();
                let kind = name(it.next().expect("grammar: use kind"));
                let n = name(it.next().expect("grammar: use name"));
                let (opts, opts_span) = match it.next() {
                    Some(o) => {
                        let osp = sp(&o);
                        (self.use_opts(o), Some(osp))
                    }
                    None => (Vec::new(), None),
                };
                Item::Use(Box::new(UseDef {
                    kind,
                    name: n,
                    opts,
                    opts_span,
                    span,
                }))
            }
            Rule::set_item => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: set name"));
                let value = self.expr(it.next().expect("grammar: set value"));
                Item::Set {
                    name: n,
                    value,
                    span,
                }
            }
            Rule::object_item | Rule::fixture_item => {
                let fixture = p.as_rule() == Rule::fixture_item;
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: body name"));
                let call = it.next().expect("grammar: shape call");
                let mut ci = call.into_inner();
                let shape = name(ci.next().expect("grammar: shape name"));
                let args_pair = ci.next().expect("grammar: shape args");
                let args_span = sp(&args_pair);
                let args = self.args(args_pair);
                let mut fields = Vec::new();
                if let Some(block) = it.next() {
                    for f in block.into_inner() {
                        fields.push(self.field(f));
                    }
                }
                Item::Body(Box::new(BodyDef {
                    fixture,
                    name: n,
                    shape,
                    args,
                    args_span,
                    fields,
                    span,
                }))
            }
            Rule::hand_item => Item::Hand(self.hand(p)),
            Rule::grasp_item => Item::Grasp(self.grasp(p)),
            Rule::forces_item => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: forces name"));
                let mut ranges = Vec::new();
                let mut sweep = None;
                for r in it {
                    if r.as_rule() == Rule::forces_sweep {
                        sweep = Some(Box::new(self.sweep(r)));
                        continue;
                    }
                    let mut ri = r.into_inner();
                    let c = name(ri.next().expect("grammar: component"));
                    let iv = self.interval(ri.next().expect("grammar: interval"));
                    ranges.push((c, iv));
                }
                Item::Forces(ForcesDef {
                    name: n,
                    ranges,
                    sweep,
                    span,
                })
            }
            Rule::task_item => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: task name"));
                let mut params = Vec::new();
                for prm in it.next().expect("grammar: params").into_inner() {
                    let mut pi = prm.into_inner();
                    let pn = name(pi.next().expect("grammar: param name"));
                    let default = pi.next().map(|e| self.expr(e));
                    params.push((pn, default));
                }
                let body = self.block(it.next().expect("grammar: task body"));
                Item::Task(std::sync::Arc::new(TaskDef {
                    name: n,
                    params,
                    body,
                    span,
                }))
            }
            _ => Item::Stmt(self.stmt(p)),
        }
    }

    fn block(&mut self, p: Pair<Rule>) -> Vec<Stmt> {
        p.into_inner().map(|s| self.stmt(s)).collect()
    }

    fn stmt(&mut self, p: Pair<Rule>) -> Stmt {
        let span = sp(&p);
        match p.as_rule() {
            Rule::let_stmt => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: let name"));
                let value = self.expr(it.next().expect("grammar: let value"));
                Stmt::Let {
                    name: n,
                    value,
                    span,
                }
            }
            Rule::call_stmt => {
                let mut it = p.into_inner();
                let n = name(it.next().expect("grammar: call name"));
                let args = self.args(it.next().expect("grammar: call args"));
                Stmt::Call {
                    name: n,
                    args,
                    span,
                }
            }
            Rule::repeat_stmt => {
                let mut it = p.into_inner();
                let count = self.expr(it.next().expect("grammar: repeat count"));
                let body = self.block(it.next().expect("grammar: repeat body"));
                Stmt::Repeat { count, body, span }
            }
            Rule::with_stmt => {
                let mut it = p.into_inner();
                let backend = name(it.next().expect("grammar: with backend"));
                let mut next = it.next().expect("grammar: with body");
                let (opts, opts_span) = if next.as_rule() == Rule::use_opts {
                    let osp = sp(&next);
                    let opts = self.use_opts(next);
                    next = it.next().expect("grammar: with body");
                    (opts, Some(osp))
                } else {
                    (Vec::new(), None)
                };
                let body = self.block(next);
                Stmt::With(Box::new(WithDef {
                    backend,
                    opts,
                    opts_span,
                    body,
                    span,
                }))
            }
            Rule::move_stmt => Stmt::Move(Box::new(self.move_stmt(p))),
            Rule::report_stmt => {
                let inner = p.into_inner().next().expect("grammar: report kind");
                let kind = match inner.as_rule() {
                    Rule::r_grasp => ReportKindDef::Grasp,
                    Rule::r_joints => ReportKindDef::Joints,
                    Rule::r_tracking => ReportKindDef::Tracking,
                    Rule::r_pose => {
                        ReportKindDef::Pose(name(inner.into_inner().next().expect("grammar")))
                    }
                    _ => {
                        ReportKindDef::Forces(inner.into_inner().next().map(|f| self.force_spec(f)))
                    }
                };
                Stmt::Report(ReportDef { kind, span })
            }
            Rule::expect_stmt => {
                let mut at_end = false;
                let mut kind = None;
                for q in p.into_inner() {
                    match q.as_rule() {
                        Rule::expect_final => at_end = true,
                        Rule::e_word => kind = Some(ExpectKindDef::Word(name(q))),
                        Rule::e_within => {
                            let mut it = q.into_inner();
                            let m = self.measured(it.next().expect("grammar"));
                            let tol = self.expr(it.next().expect("grammar"));
                            let target = self.expr(it.next().expect("grammar"));
                            kind = Some(ExpectKindDef::Within(m, tol, target));
                        }
                        _ => {
                            let mut it = q.into_inner();
                            let m = self.measured(it.next().expect("grammar"));
                            let op = cmp_op(&it.next().expect("grammar"));
                            let v = self.expr(it.next().expect("grammar"));
                            kind = Some(ExpectKindDef::Compare(m, op, v));
                        }
                    }
                }
                Stmt::Expect(Box::new(ExpectDef {
                    at_end,
                    // The grammar always has one of the three forms.
                    kind: kind.expect("grammar: expect kind"),
                    span,
                }))
            }
            _ => {
                // load_stmt
                let mut it = p.into_inner();
                let object = name(it.next().expect("grammar: load object"));
                let wrench = Box::new(self.wrench(it.next().expect("grammar: load wrench")));
                Stmt::Load {
                    object,
                    wrench,
                    span,
                }
            }
        }
    }

    fn wrench(&mut self, p: Pair<Rule>) -> WrenchDef {
        let mut w = WrenchDef::default();
        for q in p.into_inner() {
            let e = self.expr(
                q.clone()
                    .into_inner()
                    .next()
                    .expect("grammar: wrench value"),
            );
            if q.as_rule() == Rule::wrench_force {
                w.force = Some(e);
            } else {
                w.moment = Some(e);
            }
        }
        w
    }

    fn field(&mut self, p: Pair<Rule>) -> Field {
        let span = sp(&p);
        let mut it = p.into_inner();
        let n = name(it.next().expect("grammar: field name"));
        let value = self.expr(it.next().expect("grammar: field value"));
        Field {
            name: n,
            value,
            span,
        }
    }

    fn hand(&mut self, p: Pair<Rule>) -> HandDef {
        let span = sp(&p);
        let mut it = p.into_inner();
        let n = name(it.next().expect("grammar: hand name"));
        let mut fields = Vec::new();
        let mut fingers = Vec::new();
        for q in it {
            if q.as_rule() == Rule::hand_field {
                fields.push(self.field(q));
                continue;
            }
            let fspan = sp(&q);
            let mut fi = q.into_inner();
            let fname = name(fi.next().expect("grammar: finger name"));
            let mut parts = Vec::new();
            for part in fi {
                let pspan = sp(&part);
                parts.push(match part.as_rule() {
                    Rule::finger_field => FingerPart::Field(self.field(part)),
                    Rule::link_def => FingerPart::Link {
                        value: self.expr(part.into_inner().next().expect("grammar: link")),
                        span: pspan,
                    },
                    Rule::tip_def => {
                        let t = part.into_inner().next().expect("grammar: tip");
                        let shape = if t.as_rule() == Rule::tip_shape {
                            let mut ti = t.into_inner();
                            let sn = name(ti.next().expect("grammar: tip shape"));
                            let a = self.args(ti.next().expect("grammar: tip args"));
                            Some((sn, a))
                        } else {
                            None
                        };
                        FingerPart::Tip { shape, span: pspan }
                    }
                    _ => {
                        let mut ji = part.into_inner();
                        let jn = name(ji.next().expect("grammar: joint name"));
                        let kind = name(ji.next().expect("grammar: joint kind"));
                        let mut j = JointDef {
                            name: jn,
                            kind,
                            axis: None,
                            limits: None,
                            effort: None,
                            home: None,
                            span: pspan,
                        };
                        for opt in ji {
                            match opt.as_rule() {
                                Rule::joint_axis => {
                                    j.axis = Some(self.expr(opt.into_inner().next().expect("g")))
                                }
                                Rule::joint_limits => {
                                    j.limits =
                                        Some(self.interval(opt.into_inner().next().expect("g")))
                                }
                                Rule::joint_effort => {
                                    j.effort = Some(self.expr(opt.into_inner().next().expect("g")))
                                }
                                _ => j.home = Some(self.expr(opt.into_inner().next().expect("g"))),
                            }
                        }
                        FingerPart::Joint(Box::new(j))
                    }
                });
            }
            fingers.push(FingerDef {
                name: fname,
                parts,
                span: fspan,
            });
        }
        HandDef {
            name: n,
            fields,
            fingers,
            span,
        }
    }

    fn grasp(&mut self, p: Pair<Rule>) -> GraspDef {
        let span = sp(&p);
        let mut it = p.into_inner().peekable();
        let object = name(it.next().expect("grammar: grasp object"));
        let hand = if it.peek().is_some_and(|q| q.as_rule() == Rule::ident) {
            it.next().map(name)
        } else {
            None
        };
        let mut contacts = Vec::new();
        let mut bounds = Vec::new();
        for q in it {
            if q.as_rule() == Rule::normal_bound {
                bounds.push(self.normal_bound(q));
                continue;
            }
            let cspan = sp(&q);
            let mut ci = q.into_inner();
            let cname = name(ci.next().expect("grammar: contact name"));
            let model = name(ci.next().expect("grammar: contact model"));
            let loc = ci.next().expect("grammar: location");
            let location = if loc.as_rule() == Rule::loc_surface {
                let a = loc.into_inner().next().expect("grammar: surface args");
                let s = sp(&a);
                LocationDef::Surface {
                    args: self.args(a),
                    span: s,
                }
            } else {
                let mut li = loc.into_inner();
                LocationDef::PointNormal {
                    point: self.expr(li.next().expect("grammar: point")),
                    normal: self.expr(li.next().expect("grammar: normal")),
                }
            };
            let mut mus = Vec::new();
            let mut modes = Vec::new();
            let mut tips = Vec::new();
            let mut slides = Vec::new();
            for opt in ci {
                if opt.as_rule() == Rule::tip_def {
                    let tspan = sp(&opt);
                    let t = opt.into_inner().next().expect("grammar: tip");
                    let shape = (t.as_rule() == Rule::tip_shape).then(|| {
                        let mut ti = t.into_inner();
                        let sn = name(ti.next().expect("grammar: tip shape"));
                        (sn, self.args(ti.next().expect("grammar: tip args")))
                    });
                    tips.push(TipDef { shape, span: tspan });
                } else if opt.as_rule() == Rule::contact_mu {
                    let mut oi = opt.into_inner();
                    let n = name(oi.next().expect("grammar: mu"));
                    let e = self.expr(oi.next().expect("grammar: mu value"));
                    mus.push((n, e));
                } else if opt.as_rule() == Rule::contact_slide {
                    let sspan = sp(&opt);
                    let mut si = opt.into_inner();
                    modes.push(name(si.next().expect("grammar: slips")));
                    slides.push((sspan, self.args(si.next().expect("grammar: slide args"))));
                } else {
                    modes.push(name(opt));
                }
            }
            contacts.push(ContactDef {
                name: cname,
                model,
                location,
                mus,
                modes,
                slides,
                tips,
                span: cspan,
            });
        }
        GraspDef {
            object,
            hand,
            contacts,
            bounds,
            span,
        }
    }

    fn normal_bound(&mut self, p: Pair<Rule>) -> NormalBound {
        let q = p.into_inner().next().expect("grammar: bound");
        let span = sp(&q);
        if q.as_rule() == Rule::bound_in {
            NormalBound::In(self.interval(q.into_inner().next().expect("grammar: interval")))
        } else {
            let mut it = q.into_inner();
            let op = cmp_op(&it.next().expect("grammar: op"));
            let value = self.expr(it.next().expect("grammar: value"));
            NormalBound::Cmp { op, value, span }
        }
    }

    fn move_stmt(&mut self, p: Pair<Rule>) -> MoveDef {
        let span = sp(&p);
        let mut it = p.into_inner();
        let kind = name(it.next().expect("grammar: move kind"));
        let m = it.next().expect("grammar: motion");
        let mspan = sp(&m);
        let motion = match m.as_rule() {
            Rule::m_translate => MotionDef::Translate(self.expr(m.into_inner().next().expect("g"))),
            Rule::m_to => MotionDef::To(self.expr(m.into_inner().next().expect("g"))),
            Rule::m_rotate => {
                MotionDef::Rotate(self.args(m.into_inner().next().expect("g")), mspan)
            }
            Rule::m_screw => MotionDef::Screw(self.args(m.into_inner().next().expect("g")), mspan),
            Rule::m_circle => {
                MotionDef::Circle(self.args(m.into_inner().next().expect("g")), mspan)
            }
            _ => MotionDef::Path(m.into_inner().map(|e| self.expr(e)).collect()),
        };
        let mut clauses = Vec::new();
        for c in it {
            let cs = sp(&c);
            clauses.push(match c.as_rule() {
                Rule::timing_in => Clause::In(self.expr(c.into_inner().next().expect("g")), cs),
                Rule::timing_at => Clause::At(self.expr(c.into_inner().next().expect("g")), cs),
                Rule::profile_cl => Clause::Profile(name(c.into_inner().next().expect("g")), cs),
                Rule::force_cl => {
                    let mut ci = c.into_inner();
                    let f = self.force_spec(ci.next().expect("grammar: force spec"));
                    let load = ci.next().map(|l| {
                        Box::new(self.wrench(l.into_inner().next().expect("grammar: wrench")))
                    });
                    Clause::Force(f, load, cs)
                }
                Rule::until_cl => Clause::Until(self.cond(c.into_inner().next().expect("g")), cs),
                Rule::stiffness_cl => {
                    let s = c.into_inner().next().expect("grammar: stiffness");
                    let ss = sp(&s);
                    if s.as_rule() == Rule::stiff_full {
                        Clause::Stiffness(
                            Box::new(StiffDef::Full(
                                s.into_inner().map(|e| self.expr(e)).collect(),
                                ss,
                            )),
                            cs,
                        )
                    } else {
                        let (linear, angular) = self.lin_ang(s);
                        Clause::Stiffness(Box::new(StiffDef::Diag { linear, angular }), cs)
                    }
                }
                _ => {
                    let s = c.into_inner().next().expect("grammar: damping");
                    if s.as_rule() == Rule::damp_ratio {
                        Clause::Damping(
                            Box::new(DampDef::Ratio(self.expr(s.into_inner().next().expect("g")))),
                            cs,
                        )
                    } else {
                        let (linear, angular) = self.lin_ang(s);
                        Clause::Damping(Box::new(DampDef::Diag { linear, angular }), cs)
                    }
                }
            });
        }
        // A move has one or two clauses, its vector's first growth room for four.
        clauses.shrink_to_fit();
        MoveDef {
            kind,
            motion,
            clauses,
            span,
        }
    }

    fn lin_ang(&mut self, p: Pair<Rule>) -> (Option<Expr>, Option<Expr>) {
        let mut lin = None;
        let mut ang = None;
        for q in p.into_inner() {
            let e = self.expr(q.clone().into_inner().next().expect("grammar: value"));
            if q.as_rule() == Rule::stiff_linear {
                lin = Some(e);
            } else {
                ang = Some(e);
            }
        }
        (lin, ang)
    }

    fn sweep(&mut self, p: Pair<Rule>) -> SweepDef {
        let span = sp(&p);
        let mut it = p.into_inner();
        let call = it.next().expect("grammar: sweep call");
        let call_span = sp(&call);
        let mut ci = call.into_inner();
        let task = name(ci.next().expect("grammar: sweep task"));
        let args = self.args(ci.next().expect("grammar: sweep args"));
        let backend = name(it.next().expect("grammar: sweep backend"));
        let mut lines = Vec::new();
        for l in it {
            let lsp = sp(&l);
            let rule = l.as_rule();
            let mut li = l.into_inner();
            let first = li.next().expect("grammar: sweep line");
            lines.push(match rule {
                Rule::sweep_offset => SweepLine::Offset(name(first)),
                Rule::sweep_force => SweepLine::Force(self.force_spec(first), lsp),
                Rule::sweep_axis => SweepLine::Axis(
                    name(first),
                    self.interval(li.next().expect("grammar: axis interval")),
                ),
                _ => SweepLine::Set(
                    name(first),
                    self.expr(li.next().expect("grammar: setting value")),
                    lsp,
                ),
            });
        }
        SweepDef {
            task,
            args,
            call_span,
            backend,
            lines,
            span,
        }
    }

    fn force_spec(&mut self, p: Pair<Rule>) -> ForceSpecDef {
        let s = sp(&p);
        match p.as_rule() {
            Rule::fs_internal => {
                ForceSpecDef::Internal(self.expr(p.into_inner().next().expect("grammar")))
            }
            Rule::fs_min_normal => ForceSpecDef::MinNormal,
            Rule::fs_max_margin => ForceSpecDef::MaxMargin(self.opt_args(p)),
            Rule::fs_stable => ForceSpecDef::Stable(self.opt_args(p), s),
            Rule::fs_secure => ForceSpecDef::Secure(self.opt_args(p), s),
            Rule::fs_barkat => ForceSpecDef::Barkat(self.opt_args(p)),
            _ => {
                let mut it = p.into_inner();
                let area = name(it.next().expect("grammar: area"));
                let args = it.next().map(|a| self.args(a)).unwrap_or_default();
                ForceSpecDef::Optimal(area, args)
            }
        }
    }

    fn opt_args(&mut self, p: Pair<Rule>) -> Vec<Arg> {
        p.into_inner()
            .next()
            .map(|a| self.args(a))
            .unwrap_or_default()
    }

    fn cond(&mut self, p: Pair<Rule>) -> CondDef {
        let s = sp(&p);
        match p.as_rule() {
            Rule::cond | Rule::cond_and => {
                let or = p.as_rule() == Rule::cond;
                let children = p.into_inner();
                let mut probe = children.clone();
                if let (Some(q), None) = (probe.next(), probe.next()) {
                    // A single operand is the condition itself (no vector).
                    return self.cond(q);
                }
                let v: Vec<CondDef> = children.map(|q| self.cond(q)).collect();
                if or {
                    CondDef::Or(v, s)
                } else {
                    CondDef::And(v, s)
                }
            }
            Rule::cond_group => self.cond(p.into_inner().next().expect("grammar")),
            Rule::c_contact => {
                let mut it = p.into_inner();
                let a = name(it.next().expect("grammar"));
                let b = name(it.next().expect("grammar"));
                CondDef::Contact(a, b, s)
            }
            Rule::c_slip => CondDef::Slip(name(p.into_inner().next().expect("grammar")), s),
            Rule::c_timeout => CondDef::Timeout(self.expr(p.into_inner().next().expect("g")), s),
            _ => {
                let mut it = p.into_inner();
                let m = self.measured(it.next().expect("grammar"));
                let op = cmp_op(&it.next().expect("grammar"));
                let v = self.expr(it.next().expect("grammar"));
                CondDef::Compare(m, op, v, s)
            }
        }
    }

    fn measured(&mut self, p: Pair<Rule>) -> MeasuredDef {
        let s = sp(&p);
        let rule = p.as_rule();
        let mut it = p.into_inner();
        match rule {
            Rule::q_wrench => MeasuredDef::Wrench(name(it.next().expect("grammar"))),
            _ => {
                let a = name(it.next().expect("grammar"));
                let b = name(it.next().expect("grammar"));
                match rule {
                    Rule::q_distance => MeasuredDef::Distance(a, b, s),
                    Rule::q_depth => MeasuredDef::Depth(a, b, s),
                    Rule::q_joint => MeasuredDef::Joint(a, b, s),
                    Rule::q_pose => MeasuredDef::Pose(a, b, s),
                    _ => MeasuredDef::Finger(a, b, s),
                }
            }
        }
    }

    fn args(&mut self, p: Pair<Rule>) -> Vec<Arg> {
        p.into_inner()
            .map(|a| {
                let span = sp(&a);
                let mut inner = a.into_inner();
                let first = inner.next().expect("grammar: arg value");
                // `arg = { (arg_name ~ "=")? ~ expr }`: a second pair means a name.
                let (n, e) = match inner.next() {
                    Some(value) => (Some(name(first)), value),
                    None => (None, first),
                };
                Arg {
                    name: n,
                    value: self.expr(e),
                    span,
                }
            })
            .collect()
    }

    /// `(name = value, …)` of `use backend`: a bare word (`opt_word`) becomes a word
    /// expression.
    fn use_opts(&mut self, p: Pair<Rule>) -> Vec<Arg> {
        p.into_inner()
            .map(|a| {
                let span = sp(&a);
                let mut inner = a.into_inner();
                let n = name(inner.next().expect("grammar: option name"));
                let v = inner.next().expect("grammar: option value");
                let value = if v.as_rule() == Rule::opt_word {
                    Expr {
                        kind: ExprKind::Word(v.as_str().to_string()),
                        span: sp(&v),
                    }
                } else {
                    self.expr(v)
                };
                Arg {
                    name: Some(n),
                    value,
                    span,
                }
            })
            .collect()
    }

    fn interval(&mut self, p: Pair<Rule>) -> Interval {
        let span = sp(&p);
        let mut it = p.into_inner();
        let lo = self.expr(it.next().expect("grammar: lo"));
        let hi = self.expr(it.next().expect("grammar: hi"));
        let unit = it.next().map(|u| self.unit(u));
        Interval { lo, hi, unit, span }
    }
}
