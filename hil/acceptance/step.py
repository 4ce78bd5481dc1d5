"""Step-response acceptance through the sender path: frames carrying the step -> PLC -> axis.

The seed's Figs 3-9..3-11: each axis alone, 10 -> 70 mm with the Table 3-1 parameters, enters
and stays within 1 mm at 1.4 s, stops short by 0.78 / 0.84 / 0.81 mm, its transient stays inside
1 mm of the nominal profile, and it neither overshoots nor oscillates after MC.

Every axis is judged, not only the stepped one (issue 19 item 5): a partner the program holds
under position control must stay within the 1 mm tolerance of its hold, no driven piston may
reach an end stop, and the body must not roll away from the pose the nominals describe by more
than a stated angle. Beside them, the force each driven leg needs to follow its nominal (from the
platform body model and the run's load case) against what its piston can give at the supply
pressure: when the step asks more of a leg than the cylinder can push, no control law can hold it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

import hil_fixtures

from hil.control.fhpp import S_MC
from hil.control.platform_design import force_range
from hil.bench.lockstep import FRAME_S, BenchRun, RunFaults, run_lockstep, strokes_frame
from hil.cueing.frame import FrameLayout, load_layout
from hil.motion_smoothing import SMOOTH_S
from hil.perception.vestibular import OTO_THRESHOLD_MPS2
from hil.plant.platform_body import LoadCase, gravity_force, leg_jacobian, mass_matrix
from hil.rig.virtual_rig import DEFAULT_RIG, VirtualRig
from hil.acceptance import signals
from hil.acceptance.valve_cost import valve_cost_measurements
from hil.acceptance.measurement import TestResult

APPENDIX_C, THREE_AXIS = hil_fixtures.APPENDIX_C, hil_fixtures.THREE_AXIS
BAND_MM = 1.0
T_IN_S = (1.1, 1.7)
SEED_FINAL_MM = {1: 69.21 - 69.99, 2: 69.15 - 69.99, 3: 69.18 - 69.99}
SRC_T = "seed 3.2, Fig 3-9..3-11: response 1.4 s; the +-0.3 s band is README decision 'step timing'"
SRC_FINAL = "seed Fig 3-9..3-11: final error within 1 mm and short of the target (-0.78/-0.84/-0.81 mm)"
SRC_TRACK = "seed 3.3 / Table 3-1: transient inside the 1.0 mm tolerance of nominal"
SRC_OVER = "seed Table 3-1 band 1 mm; README decision 'no overshoot': never past it after first entry"
SRC_OSC = "README decision 'still after MC': at most one encoder count (0.01 mm) either way"
SRC_PLATFORM = "README decision 'platform steps': inside 1 mm, no overshoot beyond it"
SRC_HOLD = ("seed Table 3-1: position tolerance 1.0 mm, the tolerance of the seed's step test; README decision "
            "'held partner': an axis holding its stroke while another steps stays inside it")
SRC_STOPS = "seed 3.1: DNCI 250 mm stroke; its end stops (piston at 0 or 250 mm) must never be reached"
SRC_ROLL = ("README decision 'step roll': stated, --roll-limit-deg; default 0.99 deg, the tilt whose gravity "
            "component is the otolith threshold 0.17 m/s^2 (seed Table 4-2, sway)")
SRC_FORCE = ("seed 3.1 bore at the Table 3-1 supply: push p_s A1, pull p_s A2 with the other chamber vented (63 mm, "
             "3 bar: 935 / 841 N, REFERENCE 6); the need from the platform body model and the load case")
#: seed Table 4-2: otolith threshold in sway [m/s^2], defined once in hil.perception.vestibular
OTOLITH_SWAY_THRESHOLD_M_S2 = OTO_THRESHOLD_MPS2[1]


def step_frames(layout: FrameLayout, s_from: int, s_to: int, settle_s: float, hold_s: float,
                axis: int | tuple[int, ...] | None = None) -> list:
    """Frames every 10 ms: strokes at s_from for settle_s, then at s_to for hold_s [mm, s].

    With ``axis`` (1..3, or a tuple of them) only those axes step; the others hold s_from.
    """
    n1, n2 = int(round(settle_s / FRAME_S)), int(round(hold_s / FRAME_S))
    stepping = (1, 2, 3) if axis is None else _axes(axis)
    after = tuple(s_to if k in stepping else s_from for k in (1, 2, 3))
    return [strokes_frame(layout, k * FRAME_S, (s_from,) * 3 if k < n1 else after, "step") for k in range(n1 + n2)]


def _axes(axis) -> tuple[int, ...]:
    """The stepping axes as a tuple (an int is one axis)."""
    return (axis,) if isinstance(axis, int) else tuple(axis)


def step_rig(axis: int | tuple[int, ...], rig_yaml: str | Path = DEFAULT_RIG, program: str | Path | None = None,
             load: str = "empty", axis_overrides: dict | None = None, control: str | None = None) -> VirtualRig:
    """A rig for a step on one axis, the platform attached (seed 3.2: the axes "connected
    together onto the vehicle simulator system", "without any simulator driver": load ``empty``).

    Axis 1 runs the as-built Appendix C, which sets up axis 1 only: the rear legs stay unpowered
    on their lower stops. A rear axis runs three_axis.awl: all three axes under position control,
    the other two holding the start stroke while this one steps. Several axes (the rear pair, all
    three) step together through three_axis.awl. ``control``: "cmax", "platform" or None
    (rig.yaml's ``control.mode``). The seed ran these steps from the Festo Configuration Tool as
    positioning jobs (seed 3.2), so every new setpoint is one here (``positioning_jobs`` 1): the
    positioning job's setpoint filter, not the tracking one of a streamed lap, shapes the step.
    """
    default = APPENDIX_C if _axes(axis) == (1,) else THREE_AXIS
    overrides = {"positioning_jobs": 1.0, **(axis_overrides or {})}
    return VirtualRig.from_files(program or default, rig_yaml, load=load, axis_overrides=overrides,
                                 control=control)


def step_measurements(run: BenchRun, axis: int, s_from: int, s_to: int, t_step: float,
                      control: str = "cmax") -> TestResult:
    """Measure a step on one axis commanded at t_step (absolute run time, s) towards s_to mm.

    With ``control="platform"`` the seed's 1.4 s band time and its stopping short are the CMAX's
    figures, not the platform controller's: they are reported, and the step is judged on
    settling inside the 1 mm band (final error within it) without overshoot beyond it (issue 9).
    """
    rec = run.recording
    a = f"a{axis}"
    sel = rec.t >= t_step
    t = rec.t[sel] - t_step
    x, xn = rec[f"{a}.actual_mm"][sel], rec[f"{a}.nominal_mm"][sel]
    res = TestResult(f"step {s_from} -> {s_to} mm, axis {axis}", metadata=dict(run.metadata, counts=run.counts))
    t_in = signals.enter_and_stay_time(t, x, float(s_to), BAND_MM)
    final = float(x[-1] - s_to)
    if control == "platform":
        res.measure(f"{a}.time_in_band_s", t_in, "s", informational=True,
                    description="the seed's 1.4 s (Figs 3-9..3-11) is the CMAX's setpoint filter, not judged here")
        res.measure(f"{a}.final_error_mm", final, "mm", -BAND_MM, BAND_MM, SRC_PLATFORM)
    elif s_to > s_from:
        res.measure(f"{a}.time_in_band_s", t_in, "s", *T_IN_S, SRC_T)
        res.measure(f"{a}.final_error_mm", final, "mm", -BAND_MM, -0.01, SRC_FINAL)
    else:  # the seed shows no reverse step: settling inside the tolerance is the criterion
        res.measure(f"{a}.time_in_band_s", t_in, "s", None, 2.5, "README decision 'reverse step' (no seed figure)")
        res.measure(f"{a}.final_error_mm", final, "mm", -BAND_MM, BAND_MM, SRC_FINAL)
    res.measure(f"{a}.seed_final_error_mm", SEED_FINAL_MM[axis], "mm", informational=True)
    if s_to > s_from:
        res.measure(f"{a}.final_error_minus_seed_mm", final - SEED_FINAL_MM[axis], "mm", informational=True,
                    description="this axis's final error against its Fig 3-9..3-11 value (aim: within 0.15 mm)")
    track = float(np.abs(x - xn).max())
    if s_to > s_from:
        res.measure(f"{a}.tracking_max_mm", track, "mm", None, BAND_MM, SRC_TRACK)
    else:
        res.measure(f"{a}.tracking_max_mm", track, "mm", informational=True)
    res.measure(f"{a}.overshoot_after_entry_mm", signals.overshoot_beyond_band(t, x, float(s_to), BAND_MM), "mm",
                None, 0.0, SRC_OVER)
    mc = (rec[f"{a}.spos"][sel].astype(np.int64) >> (S_MC - 8)) & 1
    after = np.flatnonzero(mc.astype(bool) & (t > 0.05))
    osc = float(np.ptp(x[after[0]:])) if len(after) else float("nan")
    res.measure(f"{a}.oscillation_after_mc_mm", osc, "mm", None, 0.02, SRC_OSC)
    res.measure(f"{a}.nominal_final_mm", float(xn[-1]), "mm", informational=True)
    return res


def default_roll_limit_deg(gravity_m_s2: float = 9.81) -> float:
    """The stated roll limit [deg]: the tilt whose gravity component across the seat is the otolith
    threshold, asin(0.17 m/s^2 / g) = 0.99 deg (Table 4-2, sway): a driver would feel that much roll
    error as a lateral cue that is not in the lap. ``--roll-limit-deg`` states another."""
    return float(np.degrees(np.arcsin(OTOLITH_SWAY_THRESHOLD_M_S2 / gravity_m_s2)))


def leg_forces_needed(t, strokes_mm, load: LoadCase, platform_joints_m, gravity_m_s2: float,
                      moving_mass_kg, smooth_s: float | None = SMOOTH_S) -> np.ndarray:
    """Pneumatic force [N, push > 0] each piston needs to move itself and the body along ``strokes_mm``.

    ``strokes_mm`` is (3, N) on the time base ``t`` [s], e.g. the nominals. The body model of
    hil.plant.platform_body with rigid joints: q = J^-1 d, and the legs' forces on the body f solve
    J^T f = M q'' - Q_g(q), with the top-heavy gravity term m g h [0, roll, pitch] in Q_g; each
    piston adds its own moving mass, m_p (x'' + g). Accelerations by ``signals.derivatives`` after a
    ``smooth_s`` moving average. Seal friction is left out: it comes on top while a leg moves.
    """
    d = np.asarray(strokes_mm, dtype=float) * 1e-3
    acc = np.array([signals.derivatives(t, x, smooth_s)[1] for x in d])
    j = leg_jacobian(np.asarray(platform_joints_m, dtype=float))
    j_inv = np.linalg.inv(j)
    q, qdd = j_inv @ d, j_inv @ acc
    mgh = load.mass_kg * gravity_m_s2 * load.cg_m[2]
    q_g = gravity_force(load, gravity_m_s2)[:, None] + mgh * np.vstack([np.zeros(q.shape[1]), q[1], q[2]])
    f_body = np.linalg.solve(j.T, mass_matrix(load) @ qdd - q_g)
    return f_body + np.asarray(moving_mass_kg, dtype=float)[:, None] * (acc + gravity_m_s2)


def every_axis_measurements(res: TestResult, run: BenchRun, rig: VirtualRig, stepping: tuple[int, ...],
                            s_from: int, s_to: int, t_step: float, roll_limit_deg: float | None = None) -> None:
    """Judge the axes beside the stepped one(s) and the body, from the step (``t_step``) to the end.

    Per axis the program drives: a held partner's largest distance from its hold (the start stroke
    the frames keep commanding) against the 1 mm tolerance; every driven piston against its end
    stops (0 and the stroke); the pneumatic force the leg needs (``leg_forces_needed``, the run's
    load case) to hold the commanded target pose and along its nominal, against
    what the piston gives at the supply with the other chamber vented (p_s A1 push, p_s A2 pull:
    ``hil.control.platform_design.force_range`` at margin 1). For the body: the largest roll error
    against the pose the nominals describe, within ``roll_limit_deg`` (default
    ``default_roll_limit_deg``). Each FAIL among them gets a finding in words in
    ``res.metadata["findings"]``: what happened, then the physical reason.
    An axis the program leaves unpowered (Appendix C's rear pair) is where it is: its actual stands
    in for a nominal and a target, and it is not judged.
    """
    rec, cfg, load = run.recording, rig.cfg, rig.load
    sel = rec.t >= t_step
    t = rec.t[sel] - t_step
    driven = tuple(run.driven_axes)
    held = tuple(k for k in driven if k not in stepping)
    joints = np.asarray(cfg.platform["platform_joints"], dtype=float)
    gravity = cfg.environment["gravity"]
    masses = [cfg.axes[i]["moving_mass"] for i in range(3)]
    pull_range, push_range = force_range(cfg, 1.0)
    actual = np.array([rec[f"a{k}.actual_mm"][sel] for k in (1, 2, 3)])
    nominal = np.array([rec[f"a{k}.nominal_mm"][sel] if k in driven else actual[k - 1] for k in (1, 2, 3)])
    target = np.array([float(s_to) if k in stepping else float(s_from) if k in driven else actual[k - 1][-1]
                       for k in (1, 2, 3)])
    need = leg_forces_needed(t, nominal, load, joints, gravity, masses)
    need_target = leg_forces_needed(np.arange(3.0), np.repeat(target[:, None], 3, axis=1), load, joints, gravity,
                                    masses, smooth_s=None)[:, 0]
    moved = "+".join(map(str, stepping))
    partners, body, reasons = [], [], []
    case = (f"load case {load.name}: {load.mass_kg:g} kg, centre of gravity {load.cg_m[2]:g} m above the joints")
    for k in driven:
        a, ax = f"a{k}", cfg.axes[k - 1]
        push, pull = float(push_range[k - 1]), float(-pull_range[k - 1])
        top, low = float(need[k - 1].max()), float(need[k - 1].min())
        hold = float(need_target[k - 1])
        m_t = res.measure(f"{a}.force_needed_target_n", hold, "N", -pull, push, SRC_FORCE,
                          description=f"pneumatic force to hold the commanded target pose still ({case}; seal "
                          "friction not included)")
        m_hi = res.measure(f"{a}.force_needed_max_n", top, "N", None, push, SRC_FORCE,
                           description="largest push the leg needs on its nominal path")
        m_lo = res.measure(f"{a}.force_needed_min_n", low, "N", -pull, None, SRC_FORCE,
                           description="largest pull (negative) or smallest push the leg needs on its nominal path")
        piston = f"{ax['bore'] * 1e3:g} mm piston gives at {ax['supply_pressure'] / 1e5:g} bar"
        if m_t.outcome == "FAIL":
            reasons.append(
                f"the pose this step commands is beyond axis {k}: to hold it the body model ({case}) needs "
                f"{hold:.0f} N from it, more than the {push if hold > 0 else pull:.0f} N its {piston}; no control "
                f"law can hold that pose, and seal friction ({ax['friction_coulomb']:g} N sliding, "
                f"{ax['friction_static']:g} N breakaway) can stop a sinking leg but not lift it back")
        elif "FAIL" in (m_hi.outcome, m_lo.outcome):
            peak = top if m_hi.outcome == "FAIL" else low
            reasons.append(
                f"on its nominal path axis {k} needs up to {peak:.0f} N ({case}), more than the "
                f"{push if peak > 0 else pull:.0f} N its {piston}; the target pose itself needs {hold:.0f} N: the "
                "nominal moves the body faster than the leg can carry it")
    for k in held:
        a = f"a{k}"
        dev = np.abs(actual[k - 1] - s_from)
        i = int(np.argmax(dev))
        m = res.measure(f"{a}.hold_deviation_max_mm", float(dev[i]), "mm", None, BAND_MM, SRC_HOLD,
                        description=f"held partner: largest |actual - {s_from} mm| (its commanded hold) after the step")
        if m.outcome == "FAIL":
            top, push = float(need[k - 1].max()), float(push_range[k - 1])
            words = (f"held partner axis {k}, holding {s_from} mm while axis {moved} stepped {s_from} -> {s_to} mm, "
                     f"left its hold by up to {dev[i]:.2f} mm ({t[i]:.2f} s after the step; tolerance {BAND_MM:g} mm, "
                     "Table 3-1)")
            on_stop = rec[f"{a}.piston_mm"][sel] <= 0.0
            if on_stop.any():
                end = "and stayed there to the end" if on_stop[-1] else "and left it again"
                words += f"; it reached its lower end stop {t[np.argmax(on_stop)]:.2f} s after the step {end}"
            words += (f"; on its nominal it needed up to {top:.0f} N of the {push:.0f} N it can push "
                      f"({100 * top / push:.0f} %)")
            partners.append(words)
    for k in driven:
        a = f"a{k}"
        piston = rec[f"{a}.piston_mm"][sel]
        lo = res.measure(f"{a}.piston_min_mm", float(piston.min()), "mm", 0.0, None, SRC_STOPS)
        hi = res.measure(f"{a}.piston_max_mm", float(piston.max()), "mm", None, cfg.axes[k - 1]["stroke"] * 1e3,
                         SRC_STOPS)
        if k in stepping and "FAIL" in (lo.outcome, hi.outcome):
            partners.append(f"axis {k} (stepped) reached its {'lower' if lo.outcome == 'FAIL' else 'upper'} end stop")
    if "body.roll_rad" in rec:
        limit = default_roll_limit_deg(gravity) if roll_limit_deg is None else float(roll_limit_deg)
        src = SRC_ROLL if roll_limit_deg is None else f"README decision 'step roll': --roll-limit-deg {limit:g}"
        roll = np.degrees(rec["body.roll_rad"][sel])
        roll_nom = np.degrees(np.linalg.inv(leg_jacobian(joints))[1] @ (nominal * 1e-3))
        err = np.abs(roll - roll_nom)
        i = int(np.argmax(err))
        m = res.measure("body.roll_error_max_deg", float(err[i]), "deg", None, limit, src,
                        description="largest |body roll - roll of the pose the nominals describe| from the step on")
        res.measure("body.roll_max_deg", float(np.abs(roll).max()), "deg", informational=True)
        res.measure("body.roll_nominal_max_deg", float(np.abs(roll_nom).max()), "deg", informational=True)
        if m.outcome == "FAIL":
            body.append(f"the body rolled to {roll[i]:.1f} deg {t[i]:.2f} s after the step, {err[i]:.2f} deg away "
                        f"from the {roll_nom[i]:.1f} deg of the nominal pose (limit {limit:.2f} deg)")
    findings = [*res.metadata.get("findings", []), *partners, *body, *reasons]
    if findings:
        res.metadata["findings"] = findings


def run_step(axis: int | tuple[int, ...] = 1, s_from: int = 10, s_to: int = 70, rig_yaml: str | Path = DEFAULT_RIG,
             program: str | Path | None = None, settle_s: float = 1.5, hold_s: float = 4.0,
             faults: RunFaults = RunFaults(), load: str = "empty",
             axis_overrides: dict | None = None, control: str | None = None,
             roll_limit_deg: float | None = None) -> tuple[BenchRun, TestResult]:
    """Run and measure a step on one axis (or several together, e.g. (2, 3)) through frames, the PLC
    program and the simulated axes; ``control`` as for :func:`step_rig`. Every axis and the body are
    judged too (:func:`every_axis_measurements`, roll limit ``roll_limit_deg``)."""
    layout = load_layout()
    rig = step_rig(axis, rig_yaml, program, load, axis_overrides, control)
    frames = step_frames(layout, s_from, s_to, settle_s, hold_s, axis)
    params = rig.P.copy()      # the valve and cylinder as built: a fault injection may change them
    run = run_lockstep(rig, frames, faults, layout, settle_s=0.0)
    run.metadata["control"] = rig.control
    run.metadata["cmax"] = rig.cfg.cmax_summary()
    t_step = run.lap_start_s + settle_s
    axes = _axes(axis)
    results = [step_measurements(run, k, s_from, s_to, t_step, rig.control) for k in axes]
    res = results[0]
    if len(axes) > 1:
        res = TestResult(f"step {s_from} -> {s_to} mm, axes {'+'.join(map(str, axes))} together",
                         metadata=results[0].metadata)
        for r in results:
            for m in r.measurements:
                res.add(m)
    every_axis_measurements(res, run, rig, axes, s_from, s_to, t_step, roll_limit_deg)
    valve_cost_measurements(res, run, params, supply_changed=faults.supply_drop_at_s is not None)
    return run, res
