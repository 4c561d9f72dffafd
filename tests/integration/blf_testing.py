"""What the Python integration tests share: where the binaries are, the loopback DDS environment,
and a fresh DDS domain per launch."""
import csv
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))
sys.path.insert(0, str(ROOT / "idl"))
import gen_bindings  # noqa: E402  (the manifest reader of idl/blf_msgs.idl)

# The topology manifest of idl/blf_msgs.idl: every topic, and the flight's services.
MANIFEST = gen_bindings.topology(ROOT / "idl" / "blf_msgs.idl")
TOPICS = [t["name"] for t in MANIFEST["topics"]]
# The services of a paper-mode flight: every flight node but those that fly only on a scenario
# key (the state estimator).
SERVICES = [n["name"] for n in MANIFEST["nodes"] if n["role"] != "tool" and not n["when"]]
# Topics a paper-mode flight does not write: a grounded writer, or readers that are all grounded
# (SensorReadings, StateEstimate; as Topology::written_among decides).
_GROUNDED = {n["name"] for n in MANIFEST["nodes"] if n["when"]}
PAPER_UNWRITTEN = [t["name"] for t in MANIFEST["topics"]
                   if t["writer"] in _GROUNDED or (t["readers"] and set(t["readers"]) <= _GROUNDED)]

_launches = [0]


def fresh_domain():
    """A DDS domain no earlier launch of this test process, nor (very likely) of the previous
    test process, used: a run must never discover the leftovers of another. In 44..199: 42 and
    43 belong to the bus and executor tests (which may run alongside under ctest -j), 200..230
    to the namespace tests, and 0 to people's own launches."""
    _launches[0] += 1
    return 44 + (os.getpid() * 7 + _launches[0] * 31) % 156


def alive(pid):
    """True while `pid` runs (a zombie of ours does not count)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        return pathlib.Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def end_process(p):
    """SIGTERM a Popen child by PID, then wait (SIGKILL after 10 s); it is gone afterwards."""
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    assert not alive(p.pid)


def last_json(text):
    """The last line of a tool's stdout that is a JSON object, or None. Fast DDS writes its own
    log lines (e.g. a refused DDS-Security handshake) to the same stdout, at any moment."""
    for line in reversed(text.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    return None


def rows(path):
    """A CSV file as a list of dicts."""
    with open(path) as f:
        return list(csv.DictReader(f))


def inprocess_reference(scenario, out, *sets):
    """Flies `scenario` with blf_inprocess into `out` (each of `sets` a --set KEY=VALUE); the
    reference a distributed lockstep flight must equal bit for bit."""
    cmd = [str(BIN / "blf_inprocess"), str(scenario), "--out", str(out)]
    for kv in sets:
        cmd += ["--set", kv]
    subprocess.run(cmd, check=True, capture_output=True)
    return out


def trajectory_tables(out, ref):
    """The trajectory.csv of runs `out` and `ref` as rows of text fields, over the columns of
    `out` (a distributed run writes a subset of the in-process runner's): equal tables mean a
    bitwise equal flight."""
    got = rows(pathlib.Path(out) / "trajectory.csv")
    cols = list(got[0].keys())
    want = rows(pathlib.Path(ref) / "trajectory.csv")
    return [[r[c] for c in cols] for r in got], [[r[c] for c in cols] for r in want]


def dds_env():
    """The environment that pins both vendors to loopback (deploy/dds/)."""
    env = dict(os.environ)
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(ROOT / "deploy/dds/fastdds_loopback.xml")
    env["SKIP_DEFAULT_XML_FILE"] = "1"
    env["CYCLONEDDS_URI"] = "file://" + str(ROOT / "deploy/dds/cyclonedds_loopback.xml")
    return env


# Real-time tests measure timing, so they move S1's obstacle 4 off the straight line to the goal.
# As flown, S1 touches obstacle 4's barrier at t = 1.5 s for about 10 ms with an 11 mm margin
# (12 of 12 real-time runs on the dev VM kept it); one CI run crossed it by 1.1 mm when a 10 ms
# scheduling stall of the position loop hit the contact. Safety under latency is what the fault
# matrix measures (docs/faults.md), not these tests.
REALTIME_S1_OFF_PATH = ("--set", "obstacles[3].initial_position_m=[5, -5, 5]")
