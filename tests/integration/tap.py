"""TAP lines for the Python peers of the integration tests: check(OK, WHAT) prints one, and
finish() exits 0 iff none failed."""
import sys

fails = 0


def check(ok, what):
    global fails
    print(("ok - " if ok else "not ok - ") + what, flush=True)
    fails += not ok


def finish():
    sys.exit(1 if fails else 0)
