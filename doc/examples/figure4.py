#!/usr/bin/env python3
"""doc/examples/figure4.py -- the paper's Figure 4 (wse_fig.m) from Python.

    python3 figure4.py [MODEL [OUT]]     (default models/compass.xml, figure4.png)

Four steps of the compass walker from its initial state (Table 2), drawn
with matplotlib as the paper's result figures: the leg angles, their rates,
the hip position and the contact forces against time, heel strikes dashed.
Prints the fixed point and the eigenvalues of the step map first (the
paper's section 3).  The figure is written to a temporary file and renamed,
so OUT is never half-written; its format follows the extension (png, pdf,
svg).  doc/python.md explains each line.
"""
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt

import mbd

model = sys.argv[1] if len(sys.argv) > 1 else "models/compass.xml"
out = sys.argv[2] if len(sys.argv) > 2 else "figure4.png"

m = mbd.Model(model)
fp = m.fixedpoint([0.15, -1.0, -1.0])
print("fixed point v* = (%s), %s" % (", ".join("%.8f" % x for x in fp.v),
                                      "stable" if fp.stable else "unstable"))
print("eigenvalues", ", ".join("%.6f%+.6fi" % (z.real, z.imag) for z in fp.eigenvalues))

tr = m.simulate(steps=4)
print("%s: %s after %d steps, t = %.6f s (%d samples)" % (m.name, tr.outcome, tr.steps,
                                                         tr.t[-1], len(tr.t)))
col = {name: i for i, name in enumerate(m.coordinates)}
strikes = [e.t for e in tr.events if e.kind == "impact-after"]

fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
panels = [
    (ax[0, 0], "leg angles (rad)", [(tr.q[:, col["phi1"]], "phi1"), (tr.q[:, col["phi2"]], "phi2")]),
    (ax[0, 1], "angular rates (rad/s)", [(tr.qd[:, col["phi1"]], "phi1'"),
                                         (tr.qd[:, col["phi2"]], "phi2'")]),
    (ax[1, 0], "hip position (m)", [(tr.q[:, col["xh"]], "xh"), (tr.q[:, col["yh"]], "yh")]),
]
# contact forces: per contact its normal force, then the tangential one
# (two components each in a planar model)
forces = []
if tr.lam.shape[1] == 2 * len(m.contacts):
    for k, c in enumerate(m.contacts):
        forces += [(tr.lam[:, 2 * k], c + " normal"), (tr.lam[:, 2 * k + 1], c + " tangential")]
else:
    forces = [(tr.lam[:, k], "lambda%d" % (k + 1)) for k in range(tr.lam.shape[1])]
panels.append((ax[1, 1], "contact forces (N)", forces))
for a, title, curves in panels:
    for y, label in curves:
        a.plot(tr.t, y, label=label)
    for t in strikes:
        a.axvline(t, color="grey", linestyle="--", linewidth=0.8)
    a.set_title(title)
    a.legend(fontsize="small")
    a.grid(True, alpha=0.3)
for a in ax[1]:
    a.set_xlabel("time (s)")
fig.suptitle("%s: 4 steps (Wisse & Schwab, Figure 4)" % m.name)
fig.tight_layout()

d = os.path.dirname(os.path.abspath(out))
fd, tmp = tempfile.mkstemp(prefix=os.path.basename(out) + ".", suffix=".tmp" + os.path.splitext(out)[1],
                           dir=d)
try:
    with os.fdopen(fd, "wb") as f:
        fig.savefig(f, format=os.path.splitext(out)[1][1:] or "png", dpi=100)
    os.replace(tmp, out)
except BaseException:
    os.unlink(tmp)
    raise
print("wrote", out)
