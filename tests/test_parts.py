"""The element's parts: `TrackSpan` is its own class (composition, not a half-used
`TrackSegment` constructor), the split modules (`exudyn_twt/element/core/`) are reachable
from the public path `exudyn_twt.element.segment` (and the deprecated `exudyn_twt.segment`),
and the span's results are those recorded before the split."""
import numpy as np
import pytest

import exudyn_twt as twt
from exudyn_twt.element import loop as loop_module


def _span():
    track = twt.Track(EA=8e7, mass_per_length=190.0, width=1.27, pitch=0.19)
    q = np.array([[3.1, 0.5, 0.0], [1.0, 0.75, 0.0]])
    return twt.TrackSpan(twt.Wheel(0.32, 3e8), twt.Wheel(0.12, 3e8), track, q, pretension=4e4), q


def test_track_span_is_not_a_track_segment():
    span, _ = _span()
    assert not issubclass(twt.TrackSpan, twt.TrackSegment)
    assert not isinstance(span, twt.TrackSegment)
    # the attributes the loop, the Exudyn adapter and the vehicle model read
    assert span.n_wheels == 2 and span.track.pitch is None and span.track.bending_stiffness == 0.0
    assert span.q_ref.shape == (2, 3) and span.has_ground is False and span.fast is True
    assert span.length_ref == pytest.approx(RECORDED_LENGTH, rel=1e-15)
    assert span.mesh.nodes == 2 and span.mesh.elements == 1           # read by exudyn_twt.adapter.sensors
    assert loop_module.compiled_span(span) is not None        # the compiled five-span call accepts it


# recorded on the inheriting TrackSpan (commit eab8791), printed at 17 significant digits
RECORDED_LENGTH = 2.1042981780537033
RECORDED_TENSION = -7876.4874065322265            # the displaced state below is slack
RECORDED_FORCES = [[7870.852387674801, -2373.4404090099, -2545.594986686073],
                   [-7870.852387674801, -1777.6667718132182, 935.7588575604569]]
RECORDED_JACOBIAN_ROW0 = [-35858.1085925474, 1662.2376823173604, 10929.337143715178, 35858.1085925474,
                          -1662.2376823173604, -4098.501428893192]


def test_track_span_results_as_recorded_before_the_split():
    # bit for bit on this machine; 1e-14 relative leaves room for another CPU's rounding
    # (FMA contraction) while still catching any change of formula
    span, q = _span()
    assert span.length_ref == pytest.approx(RECORDED_LENGTH, rel=1e-15)
    dq = np.array([[0.01, -0.02, 0.3], [0.0, 0.01, -0.2]])
    for sol in (span.solve(q + dq), span._solve_reference(q + dq)):
        assert sol.tension[0] == pytest.approx(RECORDED_TENSION, rel=1e-14)
        assert np.allclose(sol.forces, RECORDED_FORCES, rtol=1e-14, atol=1e-10)
        assert np.allclose(sol.jacobian[0], RECORDED_JACOBIAN_ROW0, rtol=1e-14, atol=1e-8)
        assert not np.any(sol.damping)
        span.commit(sol)


def test_track_span_commit_refuses_a_foreign_solution():
    span, _ = _span()

    class NoState:
        _state = None

    with pytest.raises(ValueError, match="solution of this span"):
        span.commit(NoState())


@pytest.mark.parametrize("kw, match", [({"pretension": -1.0}, "pretension"), ({"gravity": "9.81"}, "gravity"),
                                       ({"length": 0.0}, "length")])
def test_track_span_bad_input(kw, match):
    track = twt.Track(EA=8e7, mass_per_length=190.0, width=1.27)
    q = np.array([[3.1, 0.5, 0.0], [1.0, 0.75, 0.0]])
    with pytest.raises(ValueError, match=match):
        twt.TrackSpan(twt.Wheel(0.32, 3e8), twt.Wheel(0.12, 3e8), track, q, **kw)
    with pytest.raises(ValueError, match="overlap"):
        twt.TrackSpan(twt.Wheel(0.32, 3e8), twt.Wheel(0.12, 3e8), track, np.array([[0.0, 0, 0], [0.3, 0, 0]]))


def test_public_path_re_exports_the_parts():
    """Every name `exudyn_twt.element.segment` held before the split is still there, and is the
    core module's object (not a copy)."""
    from exudyn_twt.element import segment
    from exudyn_twt.element.core import compiled, laws, records, span
    from exudyn_twt.element.core import segment as core_segment
    for name in ("TrackSegment", "TrackSpan", "TrackSolveError", "GroundSamples", "SegmentSolution",
                 "FastPathStats", "FAST_PATH", "_POOL_SIZE", "_node_lengths", "_free_buffer", "_FastSolution",
                 "_Committed", "_Context", "_KL", "_KL_BEND", "_GAUSS_WHEEL", "_GAUSS_GROUND", "_SPAN_VIEWS"):
        assert hasattr(segment, name), name
    assert segment.TrackSegment is core_segment.TrackSegment and segment.TrackSpan is span.TrackSpan
    assert twt.TrackSegment is segment.TrackSegment and twt.TrackSpan is segment.TrackSpan
    assert segment.SegmentSolution is records.SegmentSolution and segment._POOL_SIZE == compiled._POOL_SIZE
    assert segment._node_lengths is laws._node_lengths


def test_physics_core_does_not_import_exudyn():
    """Importing every module of the element, the terramechanics and the support folders
    (the parts of the segment included) leaves Exudyn unimported."""
    import subprocess
    import sys
    from pathlib import Path
    package = Path(twt.__file__).resolve().parent
    modules = sorted(".".join(p.relative_to(package.parent).with_suffix("").parts)
                     for folder in ("element", "terramechanics", "support") for p in (package / folder).rglob("*.py")
                     if p.name != "__init__.py")
    assert "exudyn_twt.element.core.span" in modules and "exudyn_twt.terramechanics.soils" in modules
    code = f"import sys, {', '.join(modules)}; print('exudyn' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_module_switch_on_the_public_path_reaches_segments_and_spans(monkeypatch):
    from exudyn_twt.element import segment
    monkeypatch.setattr(segment, "FAST_PATH", False)
    span, q = _span()
    assert span.fast is False
    assert loop_module.compiled_span(span) is None              # the loop then solves it one by one
    sol = span.solve(q)
    assert np.allclose(sol.tension, [4e4], rtol=1e-12)
    seg = twt.TrackSegment([twt.Wheel(0.3, 1e8), twt.Wheel(0.3, 1e8)], span.track,
                           np.array([[0.0, 0.3, 0.0], [1.0, 0.3, 0.0]]))
    assert seg.fast is False


def test_each_part_is_in_its_module_and_headed_with_its_theory_section():
    import importlib
    owners = {"laws": ("_evaluate", "_sensitivities", "_kink_stiffness", "_inertia", "_bending_sensitivity",
                       "_end_spring_torques"),
              "soil": ("_ground", "_ground_points", "_ground_sensitivities", "_advanced_shear", "_commit_memory"),
              "newton": ("_newton", "_continuation", "_stable", "_stiffness_band"),
              "condensation": ("_finish",),
              "history": ("_base", "_initial_nodes", "commit"),
              "compiled": ("_solve_fast", "_setup_fast"),
              "segment": ("__init__", "_context", "solve")}
    for module, methods in owners.items():
        for name in methods:
            assert getattr(twt.TrackSegment, name).__module__ == f"exudyn_twt.element.core.{module}", name
    for module in ("laws", "soil", "newton", "condensation", "history", "compiled", "segment", "span", "records",
                   "inputs"):
        doc = importlib.import_module(f"exudyn_twt.element.core.{module}").__doc__
        assert doc and "theory.md Sec." in doc, module
