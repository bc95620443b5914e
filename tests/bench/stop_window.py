#!/usr/bin/python3
"""How soon after its start a stop reaches motopt's handler: SIGTERM to `motopt solve` at a delay
after Popen returns (the exec has happened), counting exit 130 against death by the signal.
Usage: /usr/bin/python3 tests/bench/stop_window.py [BUILD_DIR] [TRIES]"""
import collections
import os
import signal
import subprocess
import sys
import time

build = sys.argv[1] if len(sys.argv) > 1 else "build"
tries = int(sys.argv[2]) if len(sys.argv) > 2 else 30
source = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
for exe in ("motopt", "motopt-core"):
    for delay in (0.0, 0.001, 0.003, 0.010):
        seen = collections.Counter()
        for _ in range(tries):
            p = subprocess.Popen([os.path.join(os.path.abspath(build), exe), "solve", "studies/kick.toml", "--quiet",
                                  "--out", "/tmp/motopt_stop_window"], cwd=source,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            if delay:
                time.sleep(delay)
            p.send_signal(signal.SIGTERM)
            p.wait()
            seen["exit 130" if p.returncode == 130 else "killed" if p.returncode < 0 else "exit %d" % p.returncode] += 1
        print("%-12s SIGTERM %4.1f ms after exec: %s" % (exe, delay * 1000, dict(seen)))
