"""deploy/generate_scenarios.py and deploy/safety_suite.py: the generator is deterministic, every
file it writes loads, and its fairness rules hold on the files (recomputed here from the YAML,
independently of the generator's code); the suite flies 50 generated scenarios (10 per family,
fixed seed) at a rotor limit of 1213 rad/s with 20 ms of VehicleState latency into
position_control and the safety filter on: at least 49 pass and none violates a barrier.

  cd tests/integration && python3 -m unittest -v test_safety_suite
"""
import csv
import importlib.util
import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
GENERATOR = ROOT / "deploy" / "generate_scenarios.py"
SUITE = ROOT / "deploy" / "safety_suite.py"
S1 = ROOT / "deploy" / "scenarios" / "s1_stationary.yaml"
SEED, PER_FAMILY = 2026, 10
FAMILIES = ["static_path", "moving_intercept", "start_inside", "waypoint_legs", "dense_clutter"]
TOL_M = 0.01  # the generator samples moving spheres every 0.05 s, this test every 0.01 s

_sets = {}


def generate(out, seed=SEED, count=PER_FAMILY):
    r = subprocess.run([sys.executable, str(GENERATOR), "--seed", str(seed), "--count",
                        str(count), "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return pathlib.Path(out)


def the_set():
    """The 50-scenario set, generated once per test process."""
    if "dir" not in _sets:
        _sets["tmp"] = tempfile.TemporaryDirectory(prefix="blf_safety_set_")
        _sets["dir"] = generate(pathlib.Path(_sets["tmp"].name) / "set")
    return _sets["dir"]


def load_yaml(paths):
    """The files parsed, by PyYAML here or, if this Python lacks it, Debian's python3."""
    code = "import json, sys, yaml; print(json.dumps([yaml.safe_load(open(p)) for p in sys.argv[1:]]))"
    exe = sys.executable if importlib.util.find_spec("yaml") else "/usr/bin/python3"
    r = subprocess.run([exe, "-c", code, *map(str, paths)], capture_output=True, text=True,
                       check=True)
    return json.loads(r.stdout)


def motion(o):
    v = o.get("velocity_m_s") or {}
    const = v.get("constant", [0, 0, 0])
    terms = [(t["omega_rad_s"], t.get("sin", [0, 0, 0]), t.get("cos", [0, 0, 0]))
             for t in v.get("terms", [])]
    return const, terms


def position(o, t):
    const, terms = motion(o)
    p = [o["initial_position_m"][i] + const[i] * t for i in range(3)]
    for w, s, c in terms:
        p = [p[i] + (s[i] * (1 - math.cos(w * t)) + c[i] * math.sin(w * t)) / w for i in range(3)]
    return p


def speed_and_accel(o, t):
    const, terms = motion(o)
    v = [const[i] + sum(s[i] * math.sin(w * t) + c[i] * math.cos(w * t) for w, s, c in terms)
         for i in range(3)]
    a = [sum(w * (s[i] * math.cos(w * t) - c[i] * math.sin(w * t)) for w, s, c in terms)
         for i in range(3)]
    return math.hypot(*v), math.hypot(*a)


def is_moving(o):
    const, terms = motion(o)
    return any(const) or bool(terms)


def line_distance(p, a, b):
    ab = [b[i] - a[i] for i in range(3)]
    ap = [p[i] - a[i] for i in range(3)]
    k = sum(x * y for x, y in zip(ap, ab)) / sum(x * x for x in ab)
    k = min(max(k, 0.0), 1.0)
    return math.dist(p, [a[i] + k * ab[i] for i in range(3)])


class Generator(unittest.TestCase):
    def test_same_seed_gives_identical_bytes(self):
        with tempfile.TemporaryDirectory(prefix="blf_safety_again_") as tmp:
            again = generate(pathlib.Path(tmp) / "again")
            first = sorted(p.name for p in the_set().iterdir())
            self.assertEqual(first, sorted(p.name for p in again.iterdir()))
            self.assertEqual(len(first), 5 * PER_FAMILY + 1)  # and manifest.json
            for name in first:
                self.assertEqual((the_set() / name).read_bytes(), (again / name).read_bytes(),
                                 name)
            # A scenario does not depend on --count; another seed gives other files.
            small = generate(pathlib.Path(tmp) / "small", count=1)
            for f in FAMILIES:
                name = next(p.name for p in small.glob(f"{f}_*000.yaml"))
                self.assertEqual((small / name).read_bytes(), (the_set() / name).read_bytes())
            other = generate(pathlib.Path(tmp) / "other", seed=SEED + 1, count=1)
            self.assertNotEqual(sorted(p.read_bytes() for p in other.glob("*.yaml")),
                                sorted(p.read_bytes() for p in small.glob("*.yaml")))

    def test_every_file_loads(self):
        files = sorted(the_set().glob("*.yaml"))
        with tempfile.TemporaryDirectory(prefix="blf_safety_load_") as tmp:
            for f in files:
                r = subprocess.run([str(BIN / "blf_inprocess"), str(f), "--out",
                                    str(pathlib.Path(tmp) / f.stem), "--set", "duration_s=0.01"],
                                   capture_output=True, text=True, timeout=60)
                self.assertEqual(r.returncode, 0, f"{f.name}: {r.stdout}{r.stderr}")

    def test_fairness_holds_on_the_output(self):
        man = json.loads((the_set() / "manifest.json").read_text())
        entries = man["scenarios"]
        self.assertEqual(sorted(e["family"] for e in entries), sorted(FAMILIES * PER_FAMILY))
        files = [the_set() / e["file"] for e in entries]
        s1, *scenarios = load_yaml([S1] + files)
        for e, sc in zip(entries, scenarios):
            with self.subTest(e["file"]):
                self.assertTrue(e["description"] and "\n" not in e["description"])
                self.assertIsInstance(e["seed"], int)
                self.check(e, sc, s1)

    def check(self, e, sc, s1):
        for key in ("rates", "vehicle", "disturbance", "position_control", "attitude_control",
                    "fixes"):
            self.assertEqual(sc[key], s1[key], key)
        self.assertEqual(sc["initial_state"]["velocity_m_s"], [0, 0, 0])
        start, points, obs = sc["initial_state"]["position_m"], sc["goal"]["waypoints_m"], \
            sc["obstacles"]
        self.assertTrue(8 <= math.dist(start, points[-1]) <= 20)
        ts = [k * 0.01 for k in range(int(sc["duration_s"] / 0.01) + 1)]
        inside = [o for o in obs if math.dist(start, o["initial_position_m"]) <= o["safety_radius_m"]]
        for o in obs:
            R = o["safety_radius_m"]
            self.assertTrue(0.5 <= R <= 3.0, o)
            track = [position(o, t) for t in ts] if is_moving(o) else [o["initial_position_m"]]
            if o in inside:
                pass
            elif is_moving(o):
                self.assertGreaterEqual(min(math.dist(start, p) for p in track), R + 1 - TOL_M, o)
            else:
                self.assertGreaterEqual(math.dist(start, track[0]) - R, 0.5, o)
            for w in points:
                self.assertGreaterEqual(min(math.dist(w, p) for p in track) - R, 1.5 - TOL_M, o)
            if is_moving(o):
                sa = [speed_and_accel(o, t) for t in ts]
                self.assertLessEqual(max(a for _, a in sa), 10.0, o)
                if e["family"] == "moving_intercept":
                    self.assertLessEqual(max(s for s, _ in sa), 1.5 + 1e-3, o)
                    self.assertLessEqual(max(a for _, a in sa), 1.5 + 1e-3, o)
        statics = [o for o in obs if not is_moving(o)]
        for i, a in enumerate(statics):
            for b in statics[i + 1:]:
                d = math.dist(a["initial_position_m"], b["initial_position_m"])
                ra, rb = a["safety_radius_m"], b["safety_radius_m"]
                self.assertTrue(d - ra - rb >= 1.5 or d + min(ra, rb) <= max(ra, rb), (a, b))
        fam = e["family"]
        if fam == "start_inside":
            self.assertEqual(len(inside), 1)
            ratio = math.dist(start, inside[0]["initial_position_m"]) / inside[0]["safety_radius_m"]
            self.assertTrue(0.5 <= ratio <= 0.95, ratio)
            self.assertEqual(inside[0].get("exit_time_s", 0.5), 0.5)
            self.assertTrue(2 <= len(obs) <= 4)
        else:
            self.assertEqual(inside, [])
        if fam == "static_path":
            gaps = [line_distance(o["initial_position_m"], start, points[-1]) for o in obs]
            self.assertLess(min(gaps), 2e-3)  # one exactly on the line (to the mm rounding)
            for o, g in zip(obs, gaps):
                self.assertLess(g, o["safety_radius_m"] + 1.0)
                self.assertFalse(is_moving(o))
        if fam == "moving_intercept":
            variant = e["variant"]
            self.assertIn(f"_{variant}_", e["file"])
            for o in obs:
                vz = motion(o)[0][2] / math.hypot(*motion(o)[0])
                {"below": lambda: self.assertGreater(vz, 0.8),
                 "above": lambda: self.assertLess(vz, -0.8),
                 "side": lambda: self.assertLess(abs(vz), 1e-9)}[variant]()
        if fam == "waypoint_legs":
            self.assertTrue(2 <= len(points) <= 4)
        if fam == "dense_clutter":
            self.assertEqual(len(obs), 16)


class Suite(unittest.TestCase):
    def test_filter_on_at_1213_rad_s_and_20_ms(self):
        with tempfile.TemporaryDirectory(prefix="blf_safety_suite_") as tmp:
            out = pathlib.Path(tmp)
            r = subprocess.run([sys.executable, str(SUITE), str(the_set()), "--out", str(out),
                                "--bin", str(BIN / "blf_inprocess"), "--jobs", "2",
                                "--rotor-limit", "1213", "--latency-ms", "20", "--filter", "on",
                                "--min-pass", "0.98"],
                               capture_output=True, text=True, timeout=1200)
            self.assertIn(r.returncode, (0, 1), r.stderr)
            with open(out / "suite.csv") as f:
                rows = list(csv.DictReader(f))
            md = (out / "suite.md").read_text()
        self.assertEqual(len(rows), 5 * PER_FAMILY)
        for fam in FAMILIES + ["overall"]:
            self.assertIn(f"| {fam} |", md)
        failures = [f"{x['file']}: {x['reason']} [{x['failure']}] {x['avoidability']}"
                    for x in rows if x["pass"] != "True"]
        self.assertEqual(r.returncode, 0 if len(failures) <= 1 else 1)
        self.assertEqual(sum(int(x["violations"]) for x in rows), 0, "\n".join(failures))
        self.assertGreaterEqual(len(rows) - len(failures), 49, "\n".join(failures))

    def test_real_vehicle(self):
        """--real-vehicle (docs/real_vehicle.md): motors, sensors and the estimator, 5-7 ms on
        every link, the cascaded law; every scenario of the set safe."""
        with tempfile.TemporaryDirectory(prefix="blf_safety_suite_rv_") as tmp:
            out = pathlib.Path(tmp)
            r = subprocess.run([sys.executable, str(SUITE), str(the_set()), "--out", str(out),
                                "--bin", str(BIN / "blf_inprocess"), "--jobs", "2",
                                "--real-vehicle", "--min-pass", "0.7"],
                               capture_output=True, text=True, timeout=1200)
            self.assertIn(r.returncode, (0, 1), r.stderr)
            with open(out / "suite.csv") as f:
                rows = list(csv.DictReader(f))
            md = (out / "suite.md").read_text()
        self.assertEqual(len(rows), 5 * PER_FAMILY)
        self.assertIn("real vehicle", md)
        failures = [f"{x['file']}: {x['reason']}" for x in rows if x["pass"] != "True"]
        # Safety is the claim: 0 violations and nothing diverged, on every scenario.
        self.assertEqual(sum(int(x["violations"]) for x in rows), 0, "\n".join(failures))
        self.assertEqual([x["file"] for x in rows if x["diverged"] == "True"], [])
        # Goal tracking is not: about a fifth end 0.5-0.6 m from the goal, the BLF's oscillation
        # under f_d = sin t (docs/real_vehicle.md; 80 % and 82 % pass on the 100- and 200-sets).
        self.assertGreaterEqual(len(rows) - len(failures), 0.7 * len(rows), "\n".join(failures))


if __name__ == "__main__":
    unittest.main()
