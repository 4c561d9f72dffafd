"""The deploy scripts need Debian's python3-numpy and python3-matplotlib (deploy/setup.sh). When
the first python3 on PATH lacks them (a pyenv one shadowing Debian's, say), a script re-executes
itself once under /usr/bin/python3; otherwise it stops with what to install."""
import importlib
import os
import sys

DEBIAN = "/usr/bin/python3"


def require(tool, *modules):
    try:
        for m in modules:
            importlib.import_module(m)
    except ImportError as exc:
        if (os.path.exists(DEBIAN) and not os.environ.get("BLF_PLOT_REEXEC")
                and os.path.realpath(sys.executable) != os.path.realpath(DEBIAN)):
            os.environ["BLF_PLOT_REEXEC"] = "1"
            os.execv(DEBIAN, [DEBIAN, *sys.argv])
        sys.exit(f"{tool}: {exc}: install python3-numpy python3-matplotlib (deploy/setup.sh)")
