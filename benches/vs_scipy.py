"""`just bench-vs-scipy`: evld against benches/scipy_fit.py on the same million-point map,
interleaved ROUNDS times: the script doing evld's job (the fit and its loss map written), and
the script reading and fitting only. Prints each run's wall time and peak resident memory,
their medians, and both ratios. Measures children only (os.wait4): it needs only Python.

Usage: python benches/vs_scipy.py EVLD_BINARY VENV_PYTHON MAP.csv ENVELOPE.csv [ROUNDS]
"""
import os
import statistics
import subprocess
import sys
import tempfile
import time


def run(command):
    """Wall time [s] and peak resident memory [MB] of one child process."""
    start = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    stderr = child.stderr.read().decode(errors="replace")
    child.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"failed: {' '.join(command)}\n{stderr}")
    return wall, usage.ru_maxrss / 1000.0  # ru_maxrss is in KB on Linux


def main(evld, python, map_path, envelope, rounds=3):
    here = os.path.dirname(os.path.abspath(__file__))
    results = {"evld": [], "scipy": [], "fit-only": []}
    with tempfile.TemporaryDirectory() as out:
        commands = {
            "evld": [evld, "calibrate", map_path, "--envelope", envelope, "--regions", "2", "--no-report",
                     "--out", os.path.join(out, "evld")],
            "scipy": [python, os.path.join(here, "scipy_fit.py"), map_path, envelope, os.path.join(out, "scipy")],
            "fit-only": [python, os.path.join(here, "scipy_fit.py"), map_path, envelope, os.path.join(out, "s2"),
                         "read-fit-only"],
        }
        for k in range(int(rounds)):
            for name, command in commands.items():
                wall, peak = run(command)
                results[name].append((wall, peak))
                print(f"round {k + 1}: {name:8} {wall:6.3f} s, {peak:6.1f} MB peak")
    median = {n: (statistics.median(w for w, _ in r), statistics.median(p for _, p in r)) for n, r in results.items()}
    for name, (wall, peak) in median.items():
        print(f"median {name:8} {wall:6.3f} s, {peak:6.1f} MB peak")
    for script, what in (("scipy", "doing evld's job (loss map written)"), ("fit-only", "reading and fitting only")):
        ratio = median[script][0] / median["evld"][0]
        met = ratio >= 7.0 and median["evld"][1] <= 150.0
        print(f"evld is {ratio:.2f}x the scipy script {what}, at {median['evld'][1]:.1f} MB peak "
              f"(target >= 7x and <= 150 MB: {'met' if met else 'NOT met'})")


if __name__ == "__main__":
    main(*sys.argv[1:])
