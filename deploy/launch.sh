#!/usr/bin/env bash
# Launches the distributed system for one scenario; see deploy/launch.sh --help.
exec python3 "$(dirname "$0")/launch.py" "$@"
