"""Reproduces the paper's Fig. 4 (1-DOF swing, §IV) and Fig. 5 (3-DOF pick-and-place, §V).

Runs the coupled (reference), decoupled (the paper's) and corrected models of each
scenario in parallel and writes ``fig4_swing_1dof.png`` and ``fig5_pick_place.png``:
lateral displacement, altitude change and roll against time.

Usage: python examples/paper_figures.py [OUTPUT_DIR]   (default ./figures)
Needs: pip install 'aeromanip[plot]'
"""

from __future__ import annotations

import sys
from pathlib import Path

import aeromanip
from aeromanip.plotting import plot_paper_figure

FIGURES = [
    ("fig4_swing_1dof.png", "swing-1dof", "Fig. 4 — 1-DOF arm swing 0° → 65° → 0° under the S1000"),
    ("fig5_pick_place.png", "pick-place", "Fig. 5 — 3-DOF arm pick-and-place under the S1000"),
]


def main(argv: list[str]) -> int:
    out_dir = Path(argv[1]) if len(argv) > 1 else Path("figures")
    out_dir.mkdir(parents=True, exist_ok=True)
    for file_name, scenario, title in FIGURES:
        comparison = aeromanip.compare(scenario)
        path = out_dir / file_name
        plot_paper_figure(comparison, path, title=title)
        coupled = comparison["coupled"].summary
        print(f"{path}: final lateral displacement {coupled['final_lateral_m']:+.4f} m (coupled)")
        for model, error in comparison.errors.items():
            final = comparison[model].summary["final_lateral_m"]
            print(
                f"    {model:<9} {final:+.4f} m "
                f"(final error {error['final_lateral_error_m']:+.4f} m, "
                f"{100 * abs(error['final_lateral_relative_error']):.1f} % of the coupled displacement; "
                f"max |Δy| {error['max_lateral_error_m']:.4f} m, max |Δroll| {error['max_roll_error_deg']:.3f}°)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
