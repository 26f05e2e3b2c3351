#!/usr/bin/env python3
"""Writes the small figures of docs/TEST1.md and docs/TEST2.md (docs/img/*.png) from full runs.

Test 1 runs at decimation 1 (every 20 µs sample), Test 2 with its default 1 ms trace; each figure
goes through ``figures.save_small`` (60 dpi, 64-colour palette). Needs the ``evtraction_rs``
package. Usage: scripts/docs_figures.py [test1] [test2]
"""

import sys
from pathlib import Path

import evtraction_rs as ev
from evtraction_rs import figures

IMG = Path(__file__).resolve().parents[1] / "docs" / "img"


def main(argv):
    which = argv or ["test1", "test2"]
    if "test1" in which:
        r = ev.run("test1", output={"decimation": 1})
        figs = {p.stem: f for p, f in figures.plot_test1(r.trace, subtitle="paper configuration").items()}
        print(figures.save_small(figs["fig11_test1"], IMG / "test1-fig11.png"))
    if "test2" in which:
        r = ev.run("test2")
        for p, f in figures.plot_test2(r.trace).items():
            print(figures.save_small(f, IMG / f"test2-{p.stem.split('_')[0]}.png", dpi=50))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
