import re, json, sys
from decimal import Decimal as Dm, getcontext
getcontext().prec = 90
sys.path.insert(0, __import__('os').path.dirname(__file__))
exec(open(__import__('os').path.join(__import__('os').path.dirname(__file__), 'check.py')).read().split("# order conditions")[0])
def f(x):
    r = repr(float(x))
    return r
def lo(x):
    return repr(float(x - Dm(float(x))))
S = 16
src = open(__import__('os').path.join(__import__('os').path.dirname(__file__), '../../ode/src/erk/verner.rs')).read()
start = src.index("pub const VERN9")
blk = src[start:]
end_a = blk.index("    btilde_low: None,")
# Build new c, a, b, btilde text
def arr(vals, indent):
    pad = " " * indent
    return "&[\n" + "".join(f"{pad}    {v},\n" for v in vals) + f"{pad}]"
c_new = [f(v) for v in c]
a_rows = []
for i in range(S):
    a_rows.append([f(a[i][j]) if a[i][j] != 0 else "Z" for j in range(i)])
b_new = [f(v) if v != 0 else "Z" for v in b]
bt_new = [f(v) if v != 0 else "Z" for v in bt]
txt = "    c: " + arr(c_new, 4) + ",\n    a: &[\n"
for r in a_rows:
    txt += "        " + (arr(r, 8) if r else "&[]") + ",\n"
txt += "    ],\n    b: " + arr(b_new, 4) + ",\n    btilde: Some(" + arr(bt_new, 4) + "),\n"
i0 = blk.index("    c: &[")
new_blk = blk[:i0] + txt + blk[end_a:]
# Low-order parts
lo_c = [lo(v) for v in c]
lo_a = [[lo(a[i][j]) for j in range(i)] for i in range(S)]
lo_b = [lo(v) for v in b]
lo_bt = [lo(v) for v in bt]
def arr1(vals, indent):
    return arr(vals, indent) if vals else "&[]"
ref = "\n/// The remainders `exact − f64` of Vern9's coefficients, from its exact values\n/// (rationals in Q(√6), Verner's tables), so that extended-precision scalars step with\n/// the exact method rather than its f64 rounding.\nconst VERN9_LO: Refinement = Refinement {\n    c: " + arr1(lo_c, 4) + ",\n    a: &[\n"
for r in lo_a:
    ref += "        " + arr1(r, 8) + ",\n"
ref += "    ],\n    b: " + arr1(lo_b, 4) + ",\n    btilde: " + arr1(lo_bt, 4) + ",\n};\n"
out = src[:start] + new_blk + ref
open(__import__('os').path.join(__import__('os').path.dirname(__file__), '../../ode/src/erk/verner.rs'), 'w').write(out)
print("ok")
