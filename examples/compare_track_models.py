"""Track-model comparison of the paper's Figs. 19-21, one-way and coupled (``twt compare``).

The four track models (adaptive pitch 24 = the reference, band 150 elements, fixed pitch
mesh, stiff 10 x EA), each one-way (the paper's method: the reference run's recorded
roadwheel motion fed to a fresh ground segment of the model) and coupled (a full vehicle
run with that track), over the small-bump window and the whole course. The runs are an
:class:`exudyn_twt.studies.study.Study`, two at a time on local cores::

    python examples/compare_track_models.py --out compare-results            # ~3-4 min on 2 cores
    python examples/compare_track_models.py --mode one-way --reference twt-results --out ow
    mpiexec -n 5 python -m mpi4py.futures examples/compare_track_models.py --mpi --out mpi-results

Outputs (figures, table.csv/json, the coupled runs' folders): see
:mod:`exudyn_twt.studies.compare` and docs/studies.md (the numbers and the paper's conclusions).
The same as ``twt compare``, with the same options.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

try:
    import exudyn_twt  # noqa: F401
except ImportError:  # source checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from exudyn_twt.studies import compare as _compare
from exudyn_twt.support.errors import InputError, RunFailure


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _compare.add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return _compare.main(args)
    except InputError as exc:
        print(f"compare_track_models: error: {exc}", file=sys.stderr)
        return 2
    except RunFailure as exc:
        print(f"compare_track_models: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
