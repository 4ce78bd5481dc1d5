"""The PLC program's stroke window, defined once: P4 STEP 1 of the as-built programs passes a frame's
stroke byte (``AND V255``) to its axis only if ``10 <= byte <= 130`` (seed 6.2, Fig 6-14: the
software end positions 10..130 mm). The sender clamps to it, the cueing constraints keep inside it,
the step test may use only strokes inside it, and the reports judge the actual strokes against it.
The reference zero point in the middle of it is here too."""
from __future__ import annotations

STROKE_WINDOW_MM = (10, 130)
#: the reference zero point of the strokes (seed 6.2, Fig 6-14): the platform's neutral pose; Table 5-1
#: position is measured about it [mm]
STROKE_REF_MM = 70.0

