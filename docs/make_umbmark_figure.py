"""Regenerate docs/img/umbmark.png: UMBMark on the epuck-real preset with the default slip.

    .venv/bin/python docs/make_umbmark_figure.py

Same as ``canav calibrate --robot epuck-real --second-pass --figure docs/img/umbmark.png``.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from canav.calibration import umbmark  # noqa: E402
from canav.robot import load_robot  # noqa: E402
from canav.viz.grid_figure import save_figure  # noqa: E402
from canav.viz.umbmark_figure import umbmark_figure  # noqa: E402


def main() -> Path:
    res = umbmark(load_robot("epuck-real"), side=0.5, runs=5, seed=0, second_pass=True)
    out = Path(__file__).resolve().parent / "img" / "umbmark.png"
    out.parent.mkdir(exist_ok=True)
    fig = umbmark_figure(res)
    save_figure(fig, out, dpi=110)
    print(f"{out}: E_max,syst {res.e_max_before_m * 1000:.1f} -> {res.e_max_after_m * 1000:.1f} mm "
          f"({res.improvement:.1f}x, {res.passes} passes)")
    return out


if __name__ == "__main__":
    main()
