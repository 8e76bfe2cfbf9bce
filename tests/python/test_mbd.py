"""tests/python/test_mbd.py -- the Python module mbd (libmbd/bindings/python).

Run by tests/cli/python.sh (make check) with the module of the build tree on
PYTHONPATH.  The numbers are the paper's (Wisse & Schwab 2005: Table 2, the
eigenvalues 0.65, 0.22 +- 0.30i) as libmbd gives them (test_api, mbd-run):
v* = (0.20154469, -1.40516316, -1.12045882), eigenvalues 0.65445,
0.217181 +- 0.303655i.  Then every error path: the library's errors as
mbd.Error with its message, wrong types and shapes as TypeError/ValueError;
the GIL released; Ctrl-C (in a child process: cancel_child.py).
"""
import json
import math
import os
import resource
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import mbd

SRC = os.environ.get("MBD_SRCDIR", os.path.join(os.path.dirname(__file__), "..", ".."))
COMPASS = os.path.join(SRC, "models", "compass.xml")
PENDULUM = os.path.join(SRC, "tests", "models", "lin-pendulum.xml")
VSTAR = np.array([0.20154468886498741, -1.4051631608924215, -1.1204588165535949])
GUESS = [0.15, -1.0, -1.0]


@pytest.fixture
def m():
    return mbd.Model(COMPASS)


def test_module():
    assert mbd.api_version == 2
    assert mbd.__version__ == "0.1.0"
    assert issubclass(mbd.Error, Exception)
    assert mbd.ECANCEL == -17 and mbd.ENOCONV == -11
    assert mbd.CELL_CLASSES[mbd.CELL_CONVERGED] == "converged"
    assert mbd.CELL_CLASSES[mbd.CELL_FELL] == "fell"


def test_docstrings():
    assert "fixedpoint" in mbd.__doc__
    assert "Model(path, **params)" in mbd.Model.__doc__
    for name in ("from_string", "set_option", "initial", "step_map", "jacobian", "fixedpoint",
                 "stability", "simulate", "sweep", "basin"):
        doc = getattr(mbd.Model, name).__doc__
        assert doc and len(doc) > 60, name
    for name in ("params", "coordinates", "section", "contacts", "name", "dim"):
        assert getattr(mbd.Model, name).__doc__, name
    for t in (mbd.FixedPoint, mbd.Step, mbd.Trajectory, mbd.Event, mbd.Sweep, mbd.Params, mbd.Error):
        assert t.__doc__, t


def test_names(m):
    assert m.name == "compass-round-feet" and m.dim == 2
    assert m.coordinates == ("xh", "yh", "phi1", "phi2")
    assert m.section == ("phi1", "phi1'", "phi2'")
    assert m.contacts == ("foot1", "foot2")
    assert "compass-round-feet" in repr(m)


def test_paper_fixed_point(m):
    fp = m.fixedpoint(GUESS)
    assert np.allclose(fp.v, VSTAR, atol=1e-9, rtol=0)
    assert np.round(fp.v, 8).tolist() == [0.20154469, -1.40516316, -1.12045882]
    ev = fp.eigenvalues
    assert ev.dtype == np.complex128 and ev.shape == (3,)
    ev = sorted(ev, key=lambda z: (-abs(z), z.imag))
    assert abs(ev[0] - 0.65444986162052) < 1e-8
    assert abs(ev[1] - complex(0.21718120870606, -0.30365548070077)) < 1e-8
    assert abs(ev[2] - complex(0.21718120870606, 0.30365548070077)) < 1e-8
    assert fp.stable is True and fp.converged and fp.fixed and fp.iterations == 5
    assert abs(fp.step_period - 0.450270) < 1e-6 and abs(fp.step_length - 0.160419) < 1e-6
    assert fp.residual < 1e-10 and abs(fp.max_abs - 0.65444986162052) < 1e-8
    J = fp.jacobian
    assert J.shape == (3, 3)
    assert abs(J[0, 0] + 0.07301477614929) < 1e-7 and abs(J[1, 0] - 3.18618328422144) < 1e-7
    assert np.allclose(np.linalg.eigvals(J), fp.eigenvalues)
    # attributes and tuple unpacking
    v, eig, jac, stable = fp[:4]
    assert stable and np.array_equal(v, fp.v)


def test_fixedpoint_default_guess(m):
    assert np.allclose(m.initial(), [0.2015, -1.4052, -1.1205], atol=0, rtol=0)
    assert np.allclose(m.fixedpoint().v, VSTAR, atol=1e-9)


def test_overrides_and_params():
    m = mbd.Model(COMPASS, gamma=0.015)
    assert m.params["gamma"] == 0.015
    assert np.allclose(m.fixedpoint(VSTAR).v, [0.23194846, -1.57924205, -1.15277385], atol=1e-8)
    m = mbd.Model(COMPASS, gamma="1.5 * 0.01")
    assert abs(m.params["gamma"] - 0.015) < 1e-15
    m.params["gamma"] = 0.01
    assert np.allclose(m.fixedpoint(GUESS).v, VSTAR, atol=1e-9)
    assert len(m.params) == 8 and "gamma" in m.params and "nosuch" not in m.params
    assert dict(m.params)["l"] == 0.4 and list(m.params)[1] == "gamma"
    assert m.params.get("nosuch", 7) == 7 and m.params.values().shape == (8,)
    assert "'gamma': 0.01" in repr(m.params)
    m.params = {"gamma": 0.015}
    assert m.params["gamma"] == 0.015
    with pytest.raises(KeyError, match="nosuch"):
        m.params = {"gamma": 0.02, "nosuch": 1.0}
    assert m.params["gamma"] == 0.015   # all or nothing
    with pytest.raises(KeyError, match="no parameter 'nosuch'"):
        m.params["nosuch"]
    with pytest.raises(KeyError):
        m.params["nosuch"] = 1.0
    with pytest.raises(TypeError):
        m.params["gamma"] = "0.02"
    with pytest.raises(TypeError):
        m.params["gamma"] = True
    with pytest.raises(TypeError):
        m.params[3] = 1.0
    with pytest.raises(ValueError, match="finite"):
        m.params["gamma"] = float("nan")
    with pytest.raises(TypeError):
        del m.params["gamma"]
    with pytest.raises(TypeError):
        m.params = 5
    with pytest.raises(TypeError):
        mbd.Model(COMPASS, gamma=[1])
    m.params["gamma"] = np.float64(0.01)
    assert np.allclose(m.fixedpoint(GUESS).v, VSTAR, atol=1e-9)


def test_load_errors(tmp_path):
    with pytest.raises(mbd.Error, match="/nonexistent.xml") as e:
        mbd.Model("/nonexistent.xml")
    assert e.value.code == mbd.EIO and e.value.strerror == "input/output error"
    bad = os.path.join(SRC, "tests", "models", "bad-missing-attr.xml")
    with pytest.raises(mbd.Error, match=r"bad-missing-attr.xml:18: element contact: missing attribute radius") as e:
        mbd.Model(bad)
    assert e.value.code == mbd.ESCHEMA
    with pytest.raises(mbd.Error, match="nosuch") as e:
        mbd.Model(COMPASS, nosuch=1.0)
    assert e.value.code == mbd.ENAME
    with pytest.raises(mbd.Error) as e:
        mbd.Model(COMPASS, gamma="1/")
    assert e.value.code == mbd.ESYNTAX
    with pytest.raises(TypeError):
        mbd.Model(42)
    with pytest.raises(TypeError):
        mbd.Model()


def test_from_string():
    xml = open(COMPASS).read()
    m = mbd.Model.from_string(xml)
    assert np.allclose(m.fixedpoint(GUESS).v, VSTAR, atol=1e-9)
    m = mbd.Model.from_string(xml, gamma=0.015, name="mem.xml")
    assert m.params["gamma"] == 0.015
    with pytest.raises(mbd.Error, match=r"^mem.xml:2: element body: malformed XML") as e:
        mbd.Model.from_string('<model name="x">\n<body name="b">', name="mem.xml")
    assert e.value.code == mbd.EXML
    with pytest.raises(mbd.Error, match=r"<string>:1: element bogus") as e:
        mbd.Model.from_string('<model name="x"><bogus/></model>')
    assert e.value.code == mbd.ESCHEMA
    with pytest.raises(ValueError):
        mbd.Model.from_string("")
    with pytest.raises(TypeError):
        mbd.Model.from_string(None)
    with pytest.raises(TypeError):
        mbd.Model.from_string(xml, name=3)


def test_step_map_and_jacobian(m):
    s = m.step_map(VSTAR)
    assert s.outcome == "completed" and np.allclose(s.v, VSTAR, atol=1e-10)
    assert abs(s.period - 0.450270) < 1e-6 and abs(s.length - 0.160419) < 1e-6
    v, outcome, period, length = s
    fall = m.step_map([0.2015, -3.5, 2.0])
    assert fall.outcome != "completed" and fall.v is None
    J = m.jacobian(VSTAR)
    assert np.allclose(J, m.fixedpoint(GUESS).jacobian, atol=1e-9)
    m.set_option("jacobian", "central")
    assert np.allclose(m.jacobian(VSTAR), J, atol=1e-5)
    m.set_option("jacobian", "exact")
    with pytest.raises(mbd.Error, match="does not complete") as e:
        m.jacobian([0.2015, -3.5, 2.0])
    assert e.value.code == mbd.ENOCONV


def test_stability(m):
    st = m.stability(VSTAR)
    assert st.fixed and st.stable and abs(st.max_abs - 0.65444986162052) < 1e-8
    assert np.array_equal(st.v, VSTAR)
    st = m.stability([0.2, -1.4, -1.1])
    assert not st.fixed and not st.stable


def test_types_and_shapes(m):
    for bad in ("abc", b"abc", None, 3.0, {"a": 1}, [1.0, "a", 3.0], [1j, 0, 0], object()):
        with pytest.raises(TypeError):
            m.step_map(bad)
    with pytest.raises(mbd.Error, match="not finite"):   # NumPy reads None as NaN
        m.step_map([None, 0, 0])
    for bad in ([1.0, 2.0], [[0.2, -1.4, -1.1]], np.zeros((3, 1)), []):
        with pytest.raises(ValueError, match=r"shape \(3,\)"):
            m.fixedpoint(bad)
    with pytest.raises(ValueError):
        m.jacobian(np.zeros(4))
    with pytest.raises(ValueError):
        m.stability([1, 2])
    with pytest.raises(TypeError):
        m.fixedpoint(guess="x")
    with pytest.raises(TypeError):
        m.fixedpoint(GUESS, 1)
    with pytest.raises(TypeError):
        m.fixedpoint(nosuch=1)
    # what converts safely is accepted: float32, a non-contiguous view, ints
    assert m.step_map(np.array([0.2015, -1.4052, -1.1205], dtype=np.float32)).outcome == "completed"
    assert m.step_map(np.array([[0.2015, 0], [-1.4052, 0], [-1.1205, 0]])[:, 0]).outcome == "completed"
    with pytest.raises(mbd.Error, match="constraints cannot be satisfied"):   # ints convert
        m.step_map((0, -1, -1))


def test_library_errors(m):
    with pytest.raises(mbd.Error, match="does not complete") as e:
        m.fixedpoint([1.2, 5.0, 5.0])
    assert e.value.code == mbd.ENOCONV
    with pytest.raises(mbd.Error, match="not finite") as e:
        m.step_map([float("nan"), 0.0, 0.0])
    assert e.value.code == mbd.ENONFINITE
    with pytest.raises(mbd.Error, match="nosuch") as e:
        m.set_option("nosuch", 1)
    assert e.value.code == mbd.ENAME
    with pytest.raises(mbd.Error) as e:
        m.set_option("dt", 0)
    assert e.value.code == mbd.EINVAL
    with pytest.raises(mbd.Error):
        m.set_option("jacobian", "magic")
    with pytest.raises(TypeError):
        m.set_option("dt", [1])
    with pytest.raises(TypeError):
        m.set_option(3, 1)
    # a failed option changes nothing
    assert np.allclose(m.fixedpoint(GUESS).v, VSTAR, atol=1e-9)


def test_model_without_section():
    p = mbd.Model(PENDULUM)
    assert p.section == ()
    for call in (lambda: p.fixedpoint(), lambda: p.step_map([]), lambda: p.initial(),
                 lambda: p.stability([]), lambda: p.sweep("g", 1, 2, 2)):
        with pytest.raises(mbd.Error, match="no <section>") as e:
            call()
        assert e.value.code == mbd.EMODEL
    tr = p.simulate(steps=0, t_end=0.5)
    assert tr.outcome == "completed" and abs(tr.t[-1] - 0.5) < 1e-12
    p.set_option("dt", 1e-4)
    assert len(p.simulate(steps=0, t_end=0.5).t) > 10 * len(tr.t) - 20
    with pytest.raises(mbd.Error, match="no <section>"):
        p.set_option("map_steps", 2)
    with pytest.raises(mbd.Error):
        p.simulate(steps=0, t_end=1.0, v=[0.1])


def test_simulate(m):
    tr = m.simulate(steps=2)
    n = len(tr.t)
    assert tr.outcome == "completed" and tr.steps == 2
    assert tr.q.shape == (n, 4) and tr.qd.shape == (n, 4) and tr.lam.shape == (n, 4)
    assert tr.t[0] == 0.0 and np.all(np.diff(tr.t) >= 0)
    assert tr.q[0, 2] == 0.2015 and tr.q[0, 3] == -0.2015   # Table 2
    kinds = [e.kind for e in tr.events]
    assert kinds == ["impact-before", "impact-after"] * 2
    first = tr.events[0]
    assert first.contact == "foot2" and abs(first.t - 0.45011738419727582) < 1e-9
    assert tr.t[first.index] == first.t and tr.events[1].index == first.index + 1
    assert abs(tr.lam[1, 0] - 19.6) < 2.0   # the stance foot carries the walker
    # from the fixed point: every step the same
    tr = m.simulate(steps=3, v=VSTAR)
    t = [e.t for e in tr.events if e.kind == "impact-after"]
    assert np.allclose(np.diff([0.0] + t), 0.4502700003844949, atol=1e-9)
    tr = m.simulate(steps=0, t_end=0.1)
    assert tr.steps == 0 and abs(tr.t[-1] - 0.1) < 1e-12
    tr = m.simulate(steps=5, t_end=0.7)
    assert tr.outcome == "time-limit" and tr.steps == 1
    fall = m.simulate(steps=10, v=[0.2015, -3.5, 2.0])
    assert fall.outcome == "lost-contact" and fall.steps == 0   # as step_map's
    m.params["gamma"] = 0.015   # the parameters are the Model's
    assert abs(m.simulate(steps=1).events[0].t - 0.45011738419727582) > 1e-4
    m.params["gamma"] = 0.01
    m.set_option("method", "dopri5")
    tr = m.simulate(steps=1)
    assert tr.steps == 1 and abs(tr.events[0].t - 0.450117) < 1e-5 and len(tr.t) < 200


def test_simulate_errors(m):
    with pytest.raises(ValueError, match="must end"):
        m.simulate(steps=0)
    with pytest.raises(ValueError):
        m.simulate(steps=-1)
    with pytest.raises(ValueError):
        m.simulate(t_end=float("nan"))
    with pytest.raises(ValueError):
        m.simulate(max_samples=0)
    with pytest.raises(TypeError):
        m.simulate(steps="3")
    with pytest.raises(TypeError):
        m.simulate(t_end="1")
    with pytest.raises(ValueError):
        m.simulate(v=[1, 2])
    with pytest.raises(mbd.Error, match="max_samples = 100") as e:
        m.simulate(steps=10, max_samples=100)
    assert e.value.code == mbd.ELIMIT


def test_sweep(m):
    sw = m.sweep("gamma", 0.005, 0.015, 5, guess=VSTAR)
    assert np.allclose(sw.param, [0.005, 0.0075, 0.01, 0.0125, 0.015], atol=1e-15)
    assert sw.ok.all() and sw.stable.all() and sw.v.shape == (5, 3)
    # mbd-run sweep models/compass.xml --param gamma --from 0.005 --to 0.015 --points 5
    assert np.allclose(sw.v[0], [0.15891595, -1.13878719, -0.99627063], atol=1e-8)
    assert np.allclose(sw.v[2], VSTAR, atol=1e-8)
    assert np.allclose(sw.v[4], [0.23194846, -1.57924205, -1.15277385], atol=1e-8)
    radius = np.abs(sw.eigenvalues).max(axis=1)
    assert abs(radius[0] - 0.793454) < 1e-6 and abs(radius[4] - 0.510807) < 1e-6
    assert m.params["gamma"] == 0.01
    assert m.sweep("gamma", 0.01, 0.01, 1).ok.all()
    with pytest.raises(KeyError):
        m.sweep("nosuch", 0, 1, 3)
    with pytest.raises(ValueError):
        m.sweep("gamma", 0, 1, 0)
    with pytest.raises(ValueError):
        m.sweep("gamma", 0, float("inf"), 3)
    with pytest.raises(TypeError):
        m.sweep("gamma", "0", 1, 3)
    with pytest.raises(ValueError):
        m.sweep("gamma", 0, 1, 3, guess=[1])


def test_basin(m):
    x = ("phi1", VSTAR[0] - 0.003, VSTAR[0] + 0.003, 3)
    y = ("phi1'", VSTAR[1] - 0.03, VSTAR[1] + 0.03, 3)
    cls = m.basin(VSTAR, x, y)
    assert cls.shape == (3, 3) and (cls == mbd.CELL_CONVERGED).all()
    cls, maps = m.basin(VSTAR, (0, 0.1, 0.3, 4), (2, -1.3, -0.9, 2), steps=30, tol=1e-6, maps=True)
    assert cls.shape == (2, 4) and maps.shape == (2, 4)
    assert set(cls.ravel()) <= {mbd.CELL_CONVERGED, mbd.CELL_FELL, mbd.CELL_OTHER_CYCLE,
                                mbd.CELL_UNDECIDED}
    assert (maps[cls == mbd.CELL_CONVERGED] <= 30).all()
    with pytest.raises(ValueError, match="not a section variable"):
        m.basin(VSTAR, ("xh", 0, 1, 2), y)
    with pytest.raises(ValueError, match="same"):
        m.basin(VSTAR, x, x)
    with pytest.raises(ValueError):
        m.basin(VSTAR, (5, 0, 1, 2), y)
    with pytest.raises(ValueError):
        m.basin(VSTAR, ("phi1", 0, 1, 0), y)
    with pytest.raises(ValueError):
        m.basin(VSTAR, ("phi1", 1, 1, 2), y)
    with pytest.raises(TypeError):
        m.basin(VSTAR, ("phi1", 0, 1), y)
    with pytest.raises(TypeError):
        m.basin(VSTAR, ("phi1", 0, 1, 2.5), y)
    with pytest.raises(ValueError):
        m.basin(VSTAR, x, y, steps=0)
    with pytest.raises(ValueError):
        m.basin(VSTAR, ("phi1", 0, 1, 10000), ("phi2'", 0, 1, 10000))
    with pytest.raises(ValueError):
        m.basin([0, 0], x, y)


def test_gil_released():
    """Another Python thread runs while a Model computes."""
    m = mbd.Model(COMPASS)
    m.set_option("dt", 2e-5)   # a fixed point of about a second
    t = threading.Thread(target=m.fixedpoint, args=(GUESS,))
    ticks = 0
    t0 = time.monotonic()
    t.start()
    while t.is_alive():
        ticks += 1
        time.sleep(0.001)
    assert time.monotonic() - t0 > 0.1 and ticks > 20, (ticks, time.monotonic() - t0)


def test_two_models_in_threads():
    """A Model per thread: the same numbers as one after the other."""
    res = {}

    def run(g):
        res[g] = mbd.Model(COMPASS, gamma=g).fixedpoint(VSTAR).v

    ts = [threading.Thread(target=run, args=(g,)) for g in (0.01, 0.015)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert np.allclose(res[0.01], VSTAR, atol=1e-9)
    assert np.allclose(res[0.015], [0.23194846, -1.57924205, -1.15277385], atol=1e-8)


def _limit():
    # the child may not take more than 2 GB (last time an unbounded run ran out of memory in CI)
    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))


def test_ctrl_c():
    """SIGINT during each long call: KeyboardInterrupt soon, nothing half-done."""
    child = os.path.join(os.path.dirname(os.path.abspath(__file__)), "cancel_child.py")
    p = subprocess.run([sys.executable, child, COMPASS], capture_output=True, text=True,
                       timeout=300, preexec_fn=_limit)
    assert p.returncode == 0, p.stderr[-3000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    for name in ("fixedpoint", "stability", "step_map", "jacobian", "simulate", "sweep", "basin"):
        r = out[name]
        assert r["result"] == "KeyboardInterrupt", (name, r)
        # the signal comes at 0.4 s; the call stops within ~20 ms of it (a loaded machine: 3 s)
        assert r["seconds"] < 3.4, (name, r)
    assert out["guess"] == GUESS and out["gamma"] == 0.01
    assert out["busy"] and "busy" in out["busy"][0], out["busy"]
    assert np.allclose(out["after"], VSTAR, atol=1e-9)


def test_figure4_example(tmp_path):
    """doc/examples/figure4.py draws the paper's Figure 4."""
    pytest.importorskip("matplotlib")
    script = os.path.join(SRC, "doc", "examples", "figure4.py")
    out = tmp_path / "figure4.png"
    p = subprocess.run([sys.executable, script, COMPASS, str(out)], capture_output=True, text=True,
                       timeout=300, preexec_fn=_limit)
    assert p.returncode == 0, p.stderr[-3000:]
    assert out.stat().st_size > 20000
    assert "fixed point v* = (0.20154469, -1.40516316, -1.12045882)" in p.stdout
    assert "4 steps" in p.stdout
    assert not list(tmp_path.glob("*.tmp*"))
