"""Write models/courses/profile4_like.csv, the synthetic "Profile 4"-like course.

Deterministic (no random numbers): the course is exudyn_twt.terramechanics.courses.profile4_like()
with its default arguments. Run from anywhere:

    python models/courses/generate_profile4_like.py            # writes the CSV here
    python models/courses/generate_profile4_like.py out.csv    # or to another file

The feature table printed at the end is the one in models/courses/README.md.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
try:
    from exudyn_twt.terramechanics import courses
except ImportError:  # run from a source checkout without installing the package
    sys.path.insert(0, str(HERE.parent.parent))
    from exudyn_twt.terramechanics import courses


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else HERE / "profile4_like.csv"
    terrain = courses.profile4_like()
    terrain.to_csv(out)
    print(f"wrote {out}: {terrain.n_points} points, x = {terrain.x[0]:g} .. {terrain.x[-1]:g} m")
    print(f"planning: x_CoM(t) = a t^2 / 2, a = {courses.AVERAGE_ACCELERATION:.4f} m/s^2")
    print("| feature | shape | time [s] | speed [m/s] (mph) | x start - end [m] | centre [m] | height [m] |")
    print("|---|---|---|---|---|---|---|")
    for f in courses.profile4_like_features():
        times = f"{f.time:.2f}" if f.time_end == f.time else f"{f.time:.2f}-{f.time_end:.2f}"
        extra = f" ({f.count} bumps, spacing {f.spacing:g} m)" if f.count > 1 else ""
        print(f"| {f.name}{extra} | {f.shape} | {times} | {f.speed:.2f} ({f.speed / courses.MPH:.1f}) "
              f"| {f.start:.3f} - {f.end:.3f} | {f.centre:.3f} | {f.height:g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
