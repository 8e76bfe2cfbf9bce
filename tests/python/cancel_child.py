"""tests/python/cancel_child.py -- Ctrl-C in every long call of mbd.Model,
run by test_mbd.py in a child process of its own (bounded by a timeout and
an address-space limit there).

A process started in the background by a non-interactive shell inherits
SIGINT ignored, and Python then installs no handler: this script installs
signal.default_int_handler itself.  For each call a timer thread sends SIGINT
to the process after DELAY s while the call runs (at dt = 1e-7 each of them
takes seconds to minutes: at 1e-6 the reduced equations made a step map
0.42 s, which raced the timer); the call must raise KeyboardInterrupt soon after, leave its
arguments alone, and the Model must work afterwards.  Prints one JSON object.
"""
import json
import os
import signal
import sys
import threading
import time

import mbd

DELAY = 0.4
signal.signal(signal.SIGINT, signal.default_int_handler)
model = sys.argv[1]
m = mbd.Model(model)
m.set_option("dt", 1e-7)
vstar = [0.20154469, -1.40516316, -1.12045882]
guess = [0.15, -1.0, -1.0]
calls = {
    "fixedpoint": lambda: m.fixedpoint(guess),
    "stability": lambda: m.stability(vstar),
    "step_map": lambda: m.step_map(vstar),
    "jacobian": lambda: m.jacobian(vstar),
    "simulate": lambda: m.simulate(steps=100, max_samples=10**8),
    "sweep": lambda: m.sweep("gamma", 0.005, 0.015, 50, guess=vstar),
    "basin": lambda: m.basin(vstar, ("phi1", 0.15, 0.25, 20), ("phi1'", -1.6, -1.2, 20)),
}
out = {}
busy = []


def poke():
    """While the main thread is in a call: the Model refuses a second user."""
    try:
        m.params["gamma"] = 0.5
        busy.append("accepted")
    except RuntimeError as e:
        busy.append(str(e))


for name, call in calls.items():
    timer = threading.Timer(DELAY, os.kill, (os.getpid(), signal.SIGINT))
    if name == "fixedpoint":
        threading.Timer(DELAY / 2, poke).start()
    t0 = time.monotonic()
    timer.start()
    try:
        call()
        result = "returned"
    except KeyboardInterrupt:
        result = "KeyboardInterrupt"
    except Exception as e:  # reported, not hidden
        result = "%s: %s" % (type(e).__name__, e)
    out[name] = {"result": result, "seconds": time.monotonic() - t0}
    timer.join()

out["guess"] = guess
out["gamma"] = m.params["gamma"]
out["busy"] = busy
# the Model after seven interrupted calls: the paper's fixed point
m.set_option("dt", 1e-3)
fp = m.fixedpoint(guess)
out["after"] = [float(x) for x in fp.v]
print(json.dumps(out))
