import re, sys
from decimal import Decimal as Dm, getcontext
getcontext().prec = 90
sys.path.insert(0, __import__('os').path.dirname(__file__))
from data import A, B, BT
r6 = Dm(6).sqrt()
def val(s):
    parts = s.split('|')
    def fr(x):
        n, d = x.split('/')
        return Dm(int(n)) / Dm(int(d))
    v = fr(parts[0])
    if len(parts) > 1:
        v += fr(parts[1]) * r6
    return v
S = 16
a = [[Dm(0)] * S for _ in range(S)]
for (i, j), s in A.items():
    a[i - 1][j - 1] = val(s)
b = [Dm(0)] * S
for i, s in B.items(): b[i - 1] = val(s)
bt = [Dm(0)] * S
for i, s in BT.items(): bt[i - 1] = val(s)
c = [sum(row) for row in a]
# c9..c13 published values as a check of the rows
pub = {2: "1731/50000", 5: "561/1000", 8: "129/200", 9: "387/800", 10: "6757/100000", 11: "1/4", 12: "1427971650951258372/2166662646162554701", 13: "4103/5000", 14: "2253/2500", 15: "1/1", 16: "1/1",
       3: "7630049/53810000|-983539/53810000", 4: "22890147/107620000|-2950617/107620000", 6: "387/1000|-129/2000", 7: "387/1000|129/2000"}
for i, s in pub.items():
    d = abs(c[i - 1] - val(s))
    if d > Dm(10) ** -60: print("row sum mismatch stage", i, d)
# order conditions through 10 by trees
def trees(n, memo={1: [()]}):
    if n in memo: return memo[n]
    out = set()
    def forests(left, maxk, maxt, cur):
        if left == 0:
            out.add(tuple(sorted(cur))); return
        for k in range(min(left, maxk), 0, -1):
            for t in trees(k):
                if k == maxk and maxt is not None and t > maxt: continue
                forests(left - k, k, t, cur + [t])
    forests(n - 1, n - 1, None, [])
    memo[n] = sorted(out)
    return memo[n]
def order(t): return 1 + sum(order(ch) for ch in t)
def gamma(t):
    g = Dm(order(t))
    for ch in t: g *= gamma(ch)
    return g
cache = {}
def phi(t):
    if t in cache: return cache[t]
    p = [Dm(1)] * S
    for ch in t:
        g = phi(ch)
        for i in range(S):
            p[i] *= sum(a[i][j] * g[j] for j in range(S))
    cache[t] = p
    return p
bh = [b[i] - bt[i] for i in range(S)]
for n in range(1, 11):
    db = max(abs(sum(b[i] * phi(t)[i] for i in range(S)) - 1 / gamma(t)) for t in trees(n))
    dh = max(abs(sum(bh[i] * phi(t)[i] for i in range(S)) - 1 / gamma(t)) for t in trees(n))
    print(n, "b defect %.1e" % db, "bhat defect %.1e" % dh)
# compare with the f64 tableau in verner.rs
src = open(__import__('os').path.join(__import__('os').path.dirname(__file__), '../../ode/src/erk/verner.rs')).read()
blk = src[src.index("pub const VERN9"):]
def nums(s):
    s = s.replace("Z", "0.0")
    return [float(x) for x in re.findall(r'-?\d+\.\d*(?:e-?\d+)?', s)]
a_txt = blk[blk.index("    a: &["):blk.index("    b: &[")]
rows = a_txt.split("&[")[2:]
bad = 0
lo_a = []
for i, row in enumerate(rows):
    vs = nums(row.split("]")[0])
    lo_row = []
    for j, v in enumerate(vs):
        ex = a[i][j]
        if float(ex) != v:
            print("A", i, j, "f64", v, "exact", float(ex)); bad += 1
        lo_row.append(float(ex - Dm(v)))
    lo_a.append(lo_row)
b_txt = blk[blk.index("    b: &["):blk.index("    btilde: Some(&[")]
bv = nums(b_txt.split("&[")[1].split("]")[0])
bt_txt = blk[blk.index("    btilde: Some(&["):blk.index("    btilde_low")]
btv = nums(bt_txt.split("&[")[1].split("]")[0])
c_txt = blk[blk.index("    c: &["):blk.index("    a: &[")]
cv = nums(c_txt.split("&[")[1].split("]")[0])
for name, f, e in [("b", bv, b), ("btilde", btv, bt), ("c", cv, c)]:
    for j, v in enumerate(f):
        if float(e[j]) != v: print(name, j, "f64", v, "exact", float(e[j])); bad += 1
print("mismatches", bad, "rows", len(rows), len(bv), len(btv), len(cv))
import json
json.dump({"a": lo_a, "b": [float(b[j] - Dm(bv[j])) for j in range(S)], "btilde": [float(bt[j] - Dm(btv[j])) for j in range(S)], "c": [float(c[j] - Dm(cv[j])) for j in range(S)]}, open(__import__('os').devnull, "w"))
