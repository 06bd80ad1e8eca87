"""The peers on dexl's GFO problem set (docs/performance.md).

Reads benches/data/gfo_problems.json and dexl's timings and answers
(target/peers/dexl.json, written by `cargo bench --bench peers`), solves every
problem with each peer, and prints per method the median and p99 time per
solve, the ratio to dexl's `min_normal`, and the agreement: the largest relative
difference of the objective Σ f_n, and how many verdicts (feasible or not)
differ. Each problem is solved PASSES times, in order (never the same problem
twice in a row); a problem's time is the median of its passes.

The problem, in world coordinates (f_i the force of contact i on the object):
minimise Σ n_i·f_i subject to Σ f_i + F = 0, Σ p_i × f_i + M = 0,
‖f_i − (n_i·f_i) n_i‖ ≤ μ_i n_i·f_i and 0 ≤ n_i·f_i ≤ 10 N.
"""

import json
import sys
import time

import clarabel
import cvxpy as cp
import numpy as np
import scipy.sparse as sp

PASSES = 5
F_MAX = 10.0


def cross_matrix(p):
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def tangents(n):
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


class CvxpyDpp:
    """cvxpy with Clarabel, the problem built once with parameters (DPP): a new
    grasp only sets the parameters and re-solves."""

    name = "cvxpy + Clarabel, DPP re-solve"

    def __init__(self, k=3):
        self.f = [cp.Variable(3) for _ in range(k)]
        self.n = [cp.Parameter(3) for _ in range(k)]
        self.mun = [cp.Parameter(3) for _ in range(k)]
        self.proj = [cp.Parameter((3, 3)) for _ in range(k)]
        self.cross = [cp.Parameter((3, 3)) for _ in range(k)]
        self.force = cp.Parameter(3)
        self.moment = cp.Parameter(3)
        cons = [
            sum(self.f) + self.force == 0,
            sum(c @ f for c, f in zip(self.cross, self.f)) + self.moment == 0,
        ]
        for f, n, mun, proj in zip(self.f, self.n, self.mun, self.proj):
            cons += [cp.norm(proj @ f) <= mun @ f, n @ f >= 0, n @ f <= F_MAX]
        self.prob = cp.Problem(cp.Minimize(sum(n @ f for n, f in zip(self.n, self.f))), cons)
        assert self.prob.is_dpp()

    def solve(self, p):
        for i, c in enumerate(p["contacts"]):
            n = np.array(c["normal"])
            self.n[i].value = n
            self.mun[i].value = c["mu"] * n
            self.proj[i].value = np.eye(3) - np.outer(n, n)
            self.cross[i].value = cross_matrix(c["point_m"])
        self.force.value = np.array(p["force_n"])
        self.moment.value = np.array(p["moment_n_m"])
        self.prob.solve(solver=cp.CLARABEL)
        if self.prob.status in ("optimal", "optimal_inaccurate"):
            return self.prob.value
        return None


class ClarabelKept:
    """clarabel's Python API, the solver built once and its data updated in
    place (same sparsity) for each new grasp."""

    name = "clarabel (Python), kept and updated"

    def __init__(self, k=3):
        self.k = k
        self.solver = None
        self.cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(2 * k)] + [
            clarabel.SecondOrderConeT(3) for _ in range(k)
        ]
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False

    def data(self, p):
        k = self.k
        rows = 6 + 2 * k + 3 * k
        a = np.zeros((rows, 3 * k))
        b = np.zeros(rows)
        q = np.zeros(3 * k)
        for i, c in enumerate(p["contacts"]):
            n = np.array(c["normal"])
            t1, t2 = tangents(n)
            cols = slice(3 * i, 3 * i + 3)
            a[0:3, cols] = np.eye(3)
            a[3:6, cols] = cross_matrix(c["point_m"])
            a[6 + 2 * i, cols] = -n
            a[7 + 2 * i, cols] = n
            b[7 + 2 * i] = F_MAX
            r = 6 + 2 * k + 3 * i
            a[r, cols] = -c["mu"] * n
            a[r + 1, cols] = -t1
            a[r + 2, cols] = -t2
            q[cols] = n
        b[0:3] = -np.array(p["force_n"])
        b[3:6] = -np.array(p["moment_n_m"])
        # A fixed sparsity pattern: every entry of every block, zero or not.
        pattern = np.ones_like(a)
        mat = sp.csc_matrix(pattern)
        mat.data = a.T[pattern.T.astype(bool)].copy()
        return q, mat, b

    def solve(self, p):
        q, a, b = self.data(p)
        if self.solver is None:
            pm = sp.csc_matrix((3 * self.k, 3 * self.k))
            self.solver = clarabel.DefaultSolver(pm, q, a, b, self.cones, self.settings)
        else:
            self.solver.update(q=q, A=a, b=b)
        s = self.solver.solve()
        if str(s.status) in ("Solved", "AlmostSolved"):
            return s.obj_val
        return None


def timed(method, problems):
    times = [[] for _ in problems]
    answers = [None] * len(problems)
    for _ in range(PASSES):
        for i, p in enumerate(problems):
            t0 = time.perf_counter()
            answers[i] = method.solve(p)
            times[i].append(time.perf_counter() - t0)
    return [float(np.median(t)) for t in times], answers


def main():
    dexl = json.load(open(sys.argv[1]))
    problems = json.load(open("benches/data/gfo_problems.json"))["problems"]
    reference = dexl["methods"]["min_normal"]
    ref_median = float(np.median(reference["times_s"]))
    rows = []
    for name, m in dexl["methods"].items():
        rows.append((f"dexl {name}", m["times_s"], m["objective"]))
    for method in (ClarabelKept(), CvxpyDpp()):
        t, ans = timed(method, problems)
        rows.append((method.name, t, ans))
    print(f"{len(problems)} problems, {PASSES} passes; times per solve")
    print(f"{'method':42} {'median':>10} {'p99':>10} {'× dexl':>8} {'Δobj (rel)':>11} {'verdicts ≠':>10}")
    for name, t, ans in rows:
        med = float(np.median(t))
        p99 = float(np.percentile(t, 99))
        diff = 0.0
        verdicts = 0
        for a, r in zip(ans, reference["objective"]):
            if (a is None) != (r is None):
                verdicts += 1
            elif a is not None:
                diff = max(diff, abs(a - r) / max(abs(r), 1e-9))
        print(f"{name:42} {med * 1e6:8.1f} µs {p99 * 1e6:8.1f} µs {med / ref_median:8.1f} {diff:11.1e} {verdicts:10d}")
    # The same medians over the feasible and the infeasible problems apart.
    for verdict in (True, False):
        idx = [i for i, p in enumerate(problems) if p["feasible"] == verdict]
        ref = float(np.median([reference["times_s"][i] for i in idx]))
        label = "feasible" if verdict else "infeasible"
        print(f"{len(idx)} {label} problems")
        for name, t, _ in rows:
            med = float(np.median([t[i] for i in idx]))
            print(f"  {name:40} {med * 1e6:8.1f} µs {med / ref:8.1f} × dexl")


if __name__ == "__main__":
    main()
