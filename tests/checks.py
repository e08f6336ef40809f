"""The Python tests' verdicts: check() prints each and remembers the failures; finish() exits
with their count's verdict."""
import sys

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def finish():
    print("FAIL" if failures else "PASS")
    sys.exit(1 if failures else 0)
