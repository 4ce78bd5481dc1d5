"""A second, literal reading of the Appendix D C++ (kept in the tests, independent of hil.cueing).

Globals are a dict named as in the C++; every statement is transcribed in order, including the
outer translational loop whose inner loops reuse (shadow) `i`. Used only by the tests.
"""
from __future__ import annotations

from math import cos, sin, sqrt, tan

EPSILON = 2.220446049250313e-16


def new_globals() -> dict:
    """The plugin's globals at load time."""
    z3 = lambda: [0.0, 0.0, 0.0]  # noqa: E731
    return {"d_rpy_pre_1": z3(), "rotation_angles_pre_1": z3(), "rpy_1_rate_hf_pre_1": z3(),
            "rpy_2_rate_hf_pre_1": z3(), "rpy_3_rate_hf_pre_1": z3(), "rpy_rate_pre_1": z3(),
            "rpy_pre_1": z3(), "a_XYZ_pre_1": z3(), "a_H1_XYZ_pre_1": z3(), "a_H2_XYZ_pre_1": z3(),
            "a_H2_XYZ_pre_2": z3(), "p_XYZ_pre_1": z3(), "p_XYZ_pre_2": z3(), "fl_1_xy_pre_1": [0.0, 0.0],
            "fl_2_xy_pre_1": [0.0, 0.0], "f_xy_pre_1": [0.0, 0.0], "euler_angles_pre_1": z3()}


def cxx_int(x: float) -> int:
    """C++ double -> int conversion: truncation toward zero."""
    return int(x)


def plugin(G: dict, inputvalue: dict) -> dict:
    """One call of the plugin; inputvalue keyed by the sixdofarray names; returns resultvalue dict."""
    e = G["euler_angles_pre_1"]
    rotation_matrix = [[cos(e[1]) * cos(e[2]),
                        sin(e[0]) * sin(e[1]) * cos(e[2]) - cos(e[0]) * sin(e[2]),
                        cos(e[0]) * sin(e[1]) * cos(e[2]) + sin(e[0]) * sin(e[2])],
                       [cos(e[1]) * sin(e[2]),
                        sin(e[0]) * sin(e[1]) * sin(e[2]) + cos(e[0]) * cos(e[2]),
                        cos(e[0]) * sin(e[1]) * sin(e[2]) - sin(e[0]) * cos(e[2])],
                       [-sin(e[1]), sin(e[0]) * cos(e[1]), cos(e[0]) * cos(e[1])]]
    g = -9.81
    max_longitudinal_acceleration = 2128990
    max_lateral_acceleration = 3454338
    max_vertical_acceleration = 6725081
    a_xyz = [0.0, 0.0, 0.0]
    a_XYZ = [0.0, 0.0, 0.0]
    a_H1_XYZ = [0.0, 0.0, 0.0]
    a_H2_XYZ = [0.0, 0.0, 0.0]
    p_XYZ = [0.0, 0.0, 0.0]
    f_x = 2 * ((inputvalue["longitudenal_acceleration"]) / float(max_longitudinal_acceleration))
    f_y = -2 * ((inputvalue["lateral_acceleration"]) / float(max_lateral_acceleration))
    f_z = -1 * ((inputvalue["vertical_acceleration"]) / float(max_vertical_acceleration))
    if (f_x - 2.0) > EPSILON:
        f_x = 2.0
    elif (f_x + 2.0) < (-EPSILON):
        f_x = -2.0
    if (f_y - 2.0) > EPSILON:
        f_y = 2.0
    elif (f_y + 2.0) < (-EPSILON):
        f_y = -2.0
    if (f_z - 1.0) > EPSILON:
        f_z = 1.0
    elif (f_z + 1.0) < (-EPSILON):
        f_z = -1.0
    f_z = f_z - g
    a_xyz[0] = f_x - g * sin(e[1])
    a_xyz[1] = f_y + g * sin(e[0]) * cos(e[1])
    a_xyz[2] = f_z + g * cos(e[0]) * cos(e[1])
    i = 0
    while i < 3:                       # for (int i = 0; i < 3; ++i) {
        for j in range(3):
            a_XYZ[i] += rotation_matrix[i][j] * a_xyz[j]
        for i_inner in range(3):       # the inner `int i` shadows the outer one
            a_H1_XYZ[i_inner] = (0.9695 * G["a_H1_XYZ_pre_1"][i_inner] - 0.9847 * G["a_XYZ_pre_1"][i_inner]
                                 + 0.9847 * a_XYZ[i_inner])
        for i_inner in range(3):
            a_H2_XYZ[i_inner] = (0.9695 * G["a_H2_XYZ_pre_1"][i_inner] - 0.9847 * G["a_H1_XYZ_pre_1"][i_inner]
                                 + 0.9847 * a_H1_XYZ[i_inner])
        for i_inner in range(3):
            p_XYZ[i_inner] = (-G["p_XYZ_pre_2"][i_inner] + 2 * G["p_XYZ_pre_1"][i_inner]
                              + 0.000025 * G["a_H2_XYZ_pre_2"][i_inner] + 0.00005 * G["a_H2_XYZ_pre_1"][i_inner]
                              + 0.000025 * a_H2_XYZ[i_inner])
        i += 1
    # Tilt coordination codeblock
    f_xy = [f_x, f_y]
    fl_1_xy = [0.0, 0.0]
    fl_2_xy = [0.0, 0.0]
    fl_xy_g = [0.0, 0.0]
    fl_xy_g_pre_1 = [0.0, 0.0]
    euler_angles_l = [0.0, 0.0, 0.0]
    for i in range(2):
        fl_1_xy[i] = 0.99 * G["fl_1_xy_pre_1"][i] + 0.004975 * f_xy[i] + 0.004975 * G["f_xy_pre_1"][i]
    for i in range(2):
        fl_2_xy[i] = 0.99 * G["fl_2_xy_pre_1"][i] + 0.004975 * fl_1_xy[i] + 0.004975 * G["fl_1_xy_pre_1"][i]
    fl_xy_g[0] = fl_2_xy[1] / 9.81
    fl_xy_g[1] = -fl_2_xy[0] / 9.81
    fl_xy_g_pre_1[0] = G["fl_2_xy_pre_1"][1] / 9.81
    fl_xy_g_pre_1[1] = -G["fl_2_xy_pre_1"][0] / 9.81
    if ((fl_xy_g[0] - fl_xy_g_pre_1[0]) / 0.01) > (0.0524):
        fl_xy_g[0] = fl_xy_g_pre_1[0] + 0.0524 * 0.01
    elif ((fl_xy_g[0] - fl_xy_g_pre_1[0]) / 0.01) < (-0.0524):
        fl_xy_g[0] = fl_xy_g_pre_1[0] - 0.0524 * 0.01
    if ((fl_xy_g[1] - fl_xy_g_pre_1[1]) / 0.01) > (0.0628):
        fl_xy_g[1] = fl_xy_g_pre_1[1] + 0.0628 * 0.01
    elif ((fl_xy_g[1] - fl_xy_g_pre_1[1]) / 0.01) < (-0.0628):
        fl_xy_g[1] = fl_xy_g_pre_1[1] - 0.0628 * 0.01
    euler_angles_l[0] = fl_xy_g[0]
    euler_angles_l[1] = fl_xy_g[1]
    # Rotational motion codeblock
    max_roll_angle, max_pitch_angle, max_yaw_angle = 0.262, -0.262, -0.262
    max_roll_value, max_pitch_value, max_yaw_value = 10501891, 906402, 17997544
    scaled_rpy = [0.0] * 3
    d_rpy = [0.0] * 3
    angular_velocity = [0.0] * 3
    rpy_rate = [0.0] * 3
    rpy_1_rate_hf, rpy_2_rate_hf, rpy_3_rate_hf, rpy = [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3
    scaled_rpy[0] = max_roll_angle * ((inputvalue["roll_angle"]) / float(max_roll_value))
    scaled_rpy[1] = max_pitch_angle * ((inputvalue["pitch_angle"]) / float(max_pitch_value))
    scaled_rpy[2] = max_yaw_angle * ((inputvalue["yaw_angle"]) / float(max_yaw_value))
    for i in range(3):
        if (scaled_rpy[i] - 0.262) > EPSILON:
            scaled_rpy[i] = 0.262
        elif (scaled_rpy[i] + 0.262) < (-EPSILON):
            scaled_rpy[i] = -0.262
    ra = G["rotation_angles_pre_1"]
    for i in range(3):
        d_rpy[i] = 0.8824 * G["d_rpy_pre_1"][i] + 11.76 * scaled_rpy[i] - 11.76 * ra[i]
    angular_velocity[0] = d_rpy[0] - d_rpy[2] * sin(ra[1])
    angular_velocity[1] = d_rpy[1] * cos(ra[0]) + d_rpy[2] * sin(ra[0]) * cos(ra[1])
    angular_velocity[2] = -d_rpy[1] * sin(ra[0]) + d_rpy[2] * cos(ra[0]) * cos(ra[1])
    av = angular_velocity
    rpy_rate[0] = av[0] + av[1] * sin(e[0]) * tan(e[1]) + av[2] * cos(e[0]) * tan(e[1])
    rpy_rate[1] = av[1] * cos(e[0]) - av[2] * sin(e[0])
    rpy_rate[2] = av[1] * sin(e[0]) / cos(e[1]) + av[2] * (cos(e[0]) / cos(e[1]))
    for i in range(3):
        rpy_1_rate_hf[i] = 0.99 * G["rpy_1_rate_hf_pre_1"][i] + 0.995 * rpy_rate[i] - 0.995 * G["rpy_rate_pre_1"][i]
    for i in range(3):
        rpy_2_rate_hf[i] = (0.99 * G["rpy_2_rate_hf_pre_1"][i] + 0.995 * rpy_1_rate_hf[i]
                            - 0.995 * G["rpy_1_rate_hf_pre_1"][i])
    for i in range(3):
        rpy_3_rate_hf[i] = (0.9695 * G["rpy_3_rate_hf_pre_1"][i] + 0.01526 * rpy_2_rate_hf[i]
                            + 0.01526 * G["rpy_2_rate_hf_pre_1"][i])
    for i in range(3):
        rpy[i] = G["rpy_pre_1"][i] + 0.005 * rpy_3_rate_hf[i] + 0.005 * G["rpy_3_rate_hf_pre_1"][i]
    euler_angles = [euler_angles_l[0] + rpy[0], euler_angles_l[1] + rpy[1], rpy[2]]
    alpha = euler_angles[0]
    beta = euler_angles[1]
    p_x = 0.5 * cos(beta) - 0.36 * cos(alpha)
    p_y = (-0.0375 / 0.6) * sin(beta) * sin(alpha)
    p_z = p_XYZ[2] + 0.74
    actuator_1_length = sqrt(pow((p_x + 0.5 * cos(beta) - 0.6), 2.0) + pow(p_y, 2.0)
                             + pow((p_z - 0.5 * sin(beta)), 2.0)) - 0.74
    actuator_2_length = sqrt(pow((p_x - 0.5 * cos(beta) + 0.15 * sin(beta) * sin(alpha) + 0.6), 2.0)
                             + pow((p_y + 0.15 * cos(alpha) - 0.25), 2.0)
                             + pow((p_z + 0.5 * sin(beta) + 0.15 * cos(beta) * sin(alpha)), 2.0)) - 0.74
    actuator_3_length = sqrt(pow((p_x - 0.5 * cos(beta) - 0.15 * sin(beta) * sin(alpha) + 0.6), 2.0)
                             + pow((p_y - 0.15 * cos(alpha) + 0.25), 2.0)
                             + pow((p_z + 0.5 * sin(beta) - 0.15 * cos(beta) * sin(alpha)), 2.0)) - 0.74
    actuator_length_1 = cxx_int(actuator_1_length * 1000)
    actuator_length_2 = cxx_int(actuator_2_length * 1000)
    actuator_length_3 = cxx_int(actuator_3_length * 1000)
    if actuator_length_1 < -60:
        actuator_length_1 = -60
    elif actuator_length_1 > 60:
        actuator_length_1 = 60
    if actuator_length_2 < -60:
        actuator_length_2 = -60
    elif actuator_length_2 > 60:
        actuator_length_2 = 60
    if actuator_length_3 < -60:
        actuator_length_3 = -60
    elif actuator_length_3 > 60:
        actuator_length_3 = 60
    result = {"roll_angle": cxx_int(euler_angles[0] * 1000), "pitch_angle": cxx_int(euler_angles[1] * 1000),
              "yaw_angle": cxx_int(p_XYZ[2] * 1000),
              "longitudinal_acceleration": cxx_int(actuator_length_1 + 71),
              "lateral_acceleration": cxx_int(actuator_length_2 + 71),
              "vertical_acceleration": cxx_int(actuator_length_3 + 71)}
    # Translational reset
    for i in range(3):
        G["a_XYZ_pre_1"][i] = a_XYZ[i]
        G["a_H1_XYZ_pre_1"][i] = a_H1_XYZ[i]
        G["a_H2_XYZ_pre_2"][i] = G["a_H2_XYZ_pre_1"][i]
        G["a_H2_XYZ_pre_1"][i] = a_H2_XYZ[i]
        G["p_XYZ_pre_2"][i] = G["p_XYZ_pre_1"][i]
        G["p_XYZ_pre_1"][i] = p_XYZ[i]
    for i in range(2):
        G["f_xy_pre_1"][i] = f_xy[i]
        G["fl_1_xy_pre_1"][i] = fl_1_xy[i]
        G["fl_2_xy_pre_1"][i] = fl_2_xy[i]
    for i in range(3):
        G["d_rpy_pre_1"][i] = d_rpy[i]
        G["rotation_angles_pre_1"][i] = scaled_rpy[i]
        G["rpy_1_rate_hf_pre_1"][i] = rpy_1_rate_hf[i]
        G["rpy_2_rate_hf_pre_1"][i] = rpy_2_rate_hf[i]
        G["rpy_3_rate_hf_pre_1"][i] = rpy_3_rate_hf[i]
        G["rpy_rate_pre_1"][i] = rpy_rate[i]
        G["rpy_pre_1"][i] = rpy[i]
        G["euler_angles_pre_1"][i] = euler_angles[i]
    return result


INPUT_ORDER = ("longitudenal_acceleration", "lateral_acceleration", "vertical_acceleration",
               "roll_angle", "pitch_angle", "yaw_angle")
RESULT_ORDER = ("roll_angle", "pitch_angle", "yaw_angle", "longitudinal_acceleration",
                "lateral_acceleration", "vertical_acceleration")


def run(raw_rows) -> list[tuple[int, ...]]:
    """Run the transcription over rows of six raw values; the six results per row in output order."""
    G = new_globals()
    out = []
    for row in raw_rows:
        r = plugin(G, dict(zip(INPUT_ORDER, row, strict=True)))
        out.append(tuple(r[k] for k in RESULT_ORDER))
    return out
