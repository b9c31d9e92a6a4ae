"""A long logged drive for `just bench-long-run`: a bundled cycle repeated REPEATS times and
resampled to HZ samples a second (linear between the cycle's points), written as a cycle CSV
(time_s, speed_kmh). US06 × 50 at 10 Hz is 299 951 steps, 8.3 hours.

Usage: python3 benches/long_cycle.py CYCLE.csv REPEATS HZ OUT.csv
"""
import csv
import sys


def main(cycle, repeats, hz, out):
    repeats, hz = int(repeats), int(hz)
    with open(cycle, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    header, points = rows[0], [(float(t), float(v)) for t, v in rows[1:]]
    period = points[-1][0]
    count = 0
    with open(out, "w") as f:
        f.write(",".join(header) + "\n")
        for rep in range(repeats):
            for (t0, v0), (t1, v1) in zip(points, points[1:]):
                for j in range(hz):
                    if rep > 0 and t0 == points[0][0] and j == 0:
                        continue  # the repeat's start is the previous one's end
                    frac = j / hz
                    f.write(f"{rep * period + t0 + frac * (t1 - t0):.1f},{v0 + frac * (v1 - v0):.4f}\n")
                    count += 1
    print(f"{out}: {count} steps")


if __name__ == "__main__":
    main(*sys.argv[1:])
