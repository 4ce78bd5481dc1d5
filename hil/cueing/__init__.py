"""The cueing sender: telemetry -> washout -> pose -> strokes -> USO frames -> UDP.

Axis frames and signs (stated once, used everywhere in hil.cueing), after the seed (2.3.1, 4.2):
frame A at the base centroid, frame B at the platform centroid, x forward, y left, z up.
Roll (alpha) is about x (right side down +), pitch (beta) about y (nose down +), yaw (gamma)
about z (nose left +). Specific force is in body axes, +9.81 m/s^2 on z at rest.
"""
