"""majppo.process: the one parent-death signal of the rollout workers and the study's runs."""

import subprocess
import sys
import time

import pytest

PARENT = """
import signal, subprocess, sys
from majppo.process import set_parent_death_signal
child = subprocess.Popen(
    [sys.executable, "-c", {child!r}], preexec_fn=lambda: set_parent_death_signal(signal.SIGTERM)
)
print(child.pid, flush=True)
sys.stdin.readline()  # the child has installed its handler: the parent dies
"""
CHILD = """
import signal, sys, time
signal.signal(signal.SIGTERM, lambda *a: (open({out!r}, "w").write("SIGTERM"), sys.exit(0)))
print("ready", flush=True)
time.sleep(30)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl(PR_SET_PDEATHSIG) is Linux's")
def test_a_child_gets_its_signal_when_its_parent_dies(tmp_path):
    out = tmp_path / "signalled"
    code = PARENT.format(child=CHILD.format(out=str(out)))
    parent = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    lines = {parent.stdout.readline().strip() for _ in range(2)}  # the child's pid, and its "ready"
    assert "ready" in lines  # its handler is installed
    parent.stdin.write("\n")
    parent.stdin.flush()
    parent.wait(timeout=30)
    for _ in range(100):
        if out.exists():
            break
        time.sleep(0.05)
    assert out.read_text() == "SIGTERM"


def test_the_signal_is_refused_elsewhere_or_set_here():
    from majppo.process import set_parent_death_signal

    assert set_parent_death_signal(0) is sys.platform.startswith("linux")  # 0: clear it, always allowed on Linux
