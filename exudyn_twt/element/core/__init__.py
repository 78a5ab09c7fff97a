"""The physics core of the track-wheel-terrain super-element, in parts (no Exudyn import).

`segment.TrackSegment` composes the parts of the ground segment (`laws`, `soil`, `newton`,
`condensation`, `history`, `compiled`); `span.TrackSpan` is a free span in closed form;
`records` holds the solutions, errors and state records, `inputs` the checks and reference
geometry both share. The public import path is `exudyn_twt.element.segment` (or `exudyn_twt`).
"""
