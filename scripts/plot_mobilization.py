#!/usr/bin/python3
"""Histogram of friction mobilization |FT| / (mu FN), one curve per state.

    scripts/plot_mobilization.py MOBILIZATION.json OUT.png

MOBILIZATION.json is what `quasigran indeterminacy STATE... --mobilization FILE` writes.
The PNG is written atomically (temporary file, then rename). Needs matplotlib (/usr/bin/python3)."""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src, out):
    with open(src) as f:
        entries = json.load(f)
    fig, ax = plt.subplots(figsize=(6, 4))
    for e in entries:
        h = e["histogram"]
        n = h["contacts"]
        if not n:
            continue
        edges, counts = h["bin_edges"], h["counts"]
        width = edges[1] - edges[0]
        density = [c / (n * width) for c in counts]
        ax.step(edges[:-1] + [edges[-1]], density + [density[-1]], where="post",
                label=f"{os.path.basename(e['state'])} (mean {h['mean']:.2f})")
    ax.set_xlabel(r"$|F_T| / (\mu F_N)$")
    ax.set_ylabel("probability density")
    ax.set_xlim(0, 1)
    ax.legend(fontsize=7)
    fig.tight_layout()
    tmp = f"{out}.tmp.{os.getpid()}.png"
    try:
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
