"""`just bench-vs-scipy`: evld against benches/scipy_fit.py on million-point maps, one
interleaved run of ROUNDS rounds: each round runs, on each map, evld, the script doing evld's
job (the fit and its loss map written), and the script reading and fitting only. Prints each
run's wall time and peak resident memory, their medians, and the ratios against the targets.
Measures children only (os.wait4): it needs only Python.

Usage: python benches/vs_scipy.py EVLD_BINARY VENV_PYTHON ROUNDS NAME=MAP.csv:ENVELOPE.csv...
(the grid first: `grid=target/map_1m_full.csv:target/map_1m_full_envelope.csv`, then e.g.
`scattered=target/map_1m_scattered.csv:…`)
"""
import os
import statistics
import subprocess
import sys
import tempfile
import time

# Targets: evld at least this many times faster than the script reading and fitting only, per
# map name; and at most this peak resident memory [MB].
READ_FIT_RATIO_TARGET = {"grid": 5.0, "scattered": 4.0}
PEAK_MB_TARGET = 150.0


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


def main(evld, python, rounds, *maps):
    here = os.path.dirname(os.path.abspath(__file__))
    script = os.path.join(here, "scipy_fit.py")
    results = {}
    with tempfile.TemporaryDirectory() as out:
        commands = {}
        for spec in maps:
            name, paths = spec.split("=", 1)
            map_path, envelope = paths.split(":", 1)
            o = os.path.join(out, name)
            commands[(name, "evld")] = [evld, "calibrate", map_path, "--envelope", envelope, "--regions", "2",
                                        "--no-report", "--out", os.path.join(o, "evld")]
            commands[(name, "scipy")] = [python, script, map_path, envelope, os.path.join(o, "scipy")]
            commands[(name, "fit-only")] = [python, script, map_path, envelope, os.path.join(o, "s2"),
                                            "read-fit-only"]
        for k in range(int(rounds)):
            for key, command in commands.items():
                wall, peak = run(command)
                results.setdefault(key, []).append((wall, peak))
                print(f"round {k + 1}: {key[0]:10} {key[1]:8} {wall:6.3f} s, {peak:6.1f} MB peak", flush=True)
    median = {key: (statistics.median(w for w, _ in r), statistics.median(p for _, p in r))
              for key, r in results.items()}
    for (name, who), (wall, peak) in median.items():
        print(f"median {name:10} {who:8} {wall:6.3f} s, {peak:6.1f} MB peak")
    for name in dict.fromkeys(n for n, _ in median):
        wall, peak = median[(name, "evld")]
        job = median[(name, "scipy")][0] / wall
        fit = median[(name, "fit-only")][0] / wall
        target = READ_FIT_RATIO_TARGET.get(name)
        verdict = ""
        if target is not None:
            met = fit >= target and peak <= PEAK_MB_TARGET
            verdict = f" (target >= {target:g}x reading and fitting, <= {PEAK_MB_TARGET:g} MB: " \
                      f"{'met' if met else 'NOT met'})"
        print(f"{name}: evld {wall:.3f} s at {peak:.1f} MB peak; {job:.2f}x the script doing evld's job "
              f"(loss map written), {fit:.2f}x the script reading and fitting only{verdict}")


if __name__ == "__main__":
    main(*sys.argv[1:])
