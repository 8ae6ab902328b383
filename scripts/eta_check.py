#!/usr/bin/env python3
"""Reads the log of a `bench run` whose output went to a file and prints each ETA it printed
against the time that actually remained until the last job finished, with their ratio, for
the ETAs printed after the first tenth of the run (issue 31's target: within 30%).

    target/release/bench run suites/atrium.toml 2> run.log; python3 scripts/eta_check.py run.log
"""
import re
import sys

LINE = re.compile(r"^\[(\d+)/(\d+)\] (.*) in ([\d.]+) s; (\d+):(\d\d):(\d\d) elapsed, ETA (\d+):(\d\d):(\d\d)$")


def seconds(h, m, s):
    return int(h) * 3600 + int(m) * 60 + int(s)


def main(path):
    rows = []
    for line in open(path, encoding="utf-8"):
        m = LINE.match(line.strip())
        if m:
            rows.append((m.group(3), seconds(*m.group(5, 6, 7)), seconds(*m.group(8, 9, 10))))
    if not rows:
        sys.exit(f"{path}: no job lines with an ETA")
    end = rows[-1][1]
    print(f"{len(rows)} jobs, {end} s until the last one finished")
    print(f"{'elapsed':>8} {'ETA':>7} {'truth':>7} {'ratio':>6}  job")
    worst = 0.0
    for job, elapsed, eta in rows[:-1]:
        truth = end - elapsed
        ratio = eta / truth if truth > 0 else float("nan")
        late = elapsed >= 0.1 * end
        if late and truth > 0:
            worst = max(worst, abs(ratio - 1.0))
        print(f"{elapsed:>8} {eta:>7} {truth:>7} {ratio:>6.2f}  {'' if late else '(first tenth) '}{job}")
    print(f"largest error after the first tenth: {100 * worst:.0f}%")


if __name__ == "__main__":
    main(sys.argv[1])
