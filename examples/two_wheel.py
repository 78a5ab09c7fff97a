"""The two-wheel study of Ma & Perkins (2005), Sec. 4.1 / Table I / Fig. 7.

Two M1A1-like roadwheels with one track segment between them: (a) hanging under its own
weight (band sag checked against the elastic catenary), (b) pressed 4 cm into LETE sand
over a trapezoid bump, the same wheel positions for every track model. Band tracks of 6,
20 and 100 elements against a multi-pitch track of 6 links (same length and properties).

Run:
    python examples/two_wheel.py                  # writes twt-results/two_wheel_table.csv, two_wheel.png
    python examples/two_wheel.py --out my-folder    # a folder with an earlier study's files: --overwrite
Same as ``twt two-wheel`` or ``python -m exudyn_twt two-wheel``. See docs/two-wheel.md.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

try:
    import exudyn_twt  # noqa: F401
except ImportError:  # running from a source checkout without installing the package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from exudyn_twt.support.errors import InputError
from exudyn_twt.support.folders import check_out_folder, files_in
from exudyn_twt.studies.two_wheel import RESULT_FILES, run_study


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="twt-results", help="output folder (default: twt-results)")
    parser.add_argument("--overwrite", action="store_true", help="replace an earlier study's files in --out")
    args = parser.parse_args()
    try:
        out = check_out_folder(args.out, args.overwrite, earlier=lambda p: files_in(p, RESULT_FILES),
                               what="an earlier two-wheel study")
    except InputError as exc:
        print(f"two_wheel.py: error: {exc}", file=sys.stderr)
        return 2
    result = run_study(out, pin_shifts=(0.25, 0.5, 0.75))
    band = {r.elements: r for r in result["rows"] if r.track == "band"}
    pitch = next(r for r in result["rows"] if r.track == "multi-pitch")
    print(f"\nF_z multi-pitch / band {max(band)}: {pitch.F_z / band[max(band)].F_z:.2f} (paper: about 4)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
