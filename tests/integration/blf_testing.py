"""What the Python integration tests share: where the binaries are, the loopback DDS environment,
and a fresh DDS domain per launch."""
import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("BLF_BIN_DIR", ROOT / "build" / "services"))

_launches = [0]


def fresh_domain():
    """A DDS domain no earlier launch of this test process, nor (very likely) of the previous
    test process, used: a run must never discover the leftovers of another."""
    _launches[0] += 1
    return 1 + (os.getpid() * 7 + _launches[0] * 31) % 200


def dds_env():
    """The environment that pins both vendors to loopback (deploy/dds/)."""
    env = dict(os.environ)
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(ROOT / "deploy/dds/fastdds_loopback.xml")
    env["SKIP_DEFAULT_XML_FILE"] = "1"
    env["CYCLONEDDS_URI"] = "file://" + str(ROOT / "deploy/dds/cyclonedds_loopback.xml")
    return env
