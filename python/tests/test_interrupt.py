"""A long map runs without the interpreter's lock, and stops on Ctrl-C (SIGINT) or when its
progress callback raises, with what was computed dropped."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

import drmap

# Millions of configurations on the f64 reference: tens of seconds on two cores, so that the
# interrupt lands long before the end.
LONG = {"q2": (1, 179, 2000), "q4": (1, 179, 2000)}
SET = {"q1": "-q2/2", "q3": "-(q2+q4)/2"}
ARM = drmap.Arm.preset("paper")


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
def test_ctrl_c_stops_a_long_map():
    seen, sent = [], []

    def ctrl_c():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    def progress(done, total):
        # once the map is under way, Ctrl-C arrives from another thread while it computes
        if not seen:
            threading.Timer(0.05, ctrl_c).start()
        seen.append((done, total))

    with pytest.raises(KeyboardInterrupt):
        ARM.map(LONG, set=SET, backend="reference", progress=progress)
    stopped = time.monotonic()
    assert sent, "the map ended before the signal"
    done, total = seen[-1]
    assert total == 4_000_000 and done < total / 4, seen[-1]
    assert stopped - sent[0] < 10, f"stopped {stopped - sent[0]:.1f} s after the signal"


def test_ctrl_c_in_a_python_process_ends_it_with_keyboard_interrupt():
    code = (
        "import sys, drmap\n"
        "arm = drmap.Arm.preset('paper')\n"
        "print('started', flush=True)\n"
        f"arm.map({LONG!r}, set={SET!r}, backend='reference', progress=False)\n"
        "print('finished', flush=True)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert child.stdout.readline().strip() == "started"
    time.sleep(0.5)
    child.send_signal(signal.SIGINT)
    try:
        out, err = child.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        child.kill()
        raise AssertionError("still mapping 20 s after SIGINT")
    assert "finished" not in out
    assert child.returncode != 0 and "KeyboardInterrupt" in err, err


def test_an_exception_in_the_progress_callback_stops_the_map():
    calls = []

    def stop(done, total):
        calls.append(done)
        raise RuntimeError(f"enough at {done}")

    with pytest.raises(RuntimeError, match="enough at"):
        ARM.map(LONG, set=SET, backend="reference", progress=stop)
    assert len(calls) == 1 and calls[0] < 4_000_000


def test_the_interpreter_runs_other_threads_while_a_map_computes():
    result = {}
    worker = threading.Thread(
        target=lambda: result.update(m=ARM.map({"q2": (1, 179, 200), "q4": (1, 179, 200)},
                                               set=SET, backend="reference", progress=False))
    )
    worker.start()
    # while the map computes, this thread keeps running Python: the lock is released
    spins = 0
    while worker.is_alive():
        spins += 1
    worker.join()
    assert result["m"].shape == (200, 200)
    assert spins > 10_000, spins
