"""Cueing modes by name: the modes, the derived mpc-2dof, each shipped fixtures/cueing/<name>.yaml, or
a mode YAML by path; and the platform a mode cues. What every --cueing option takes."""
from __future__ import annotations

from pathlib import Path

from hil.cueing.config import FIXTURES, MODES, MPC_DERIVED, AppendixDConfig
from hil.cueing.modes import CueingMode
from hil.errors import CueingError


class ModeArgumentError(CueingError):
    """A --cueing mode name, or a --platforms / --cueing list, that names no mode or pairs them wrongly."""


def shipped_modes() -> tuple[str, ...]:
    """Every mode name --cueing takes: the modes, the derived mpc-2dof, each fixtures/cueing/<name>.yaml."""
    files = sorted(p.stem for p in FIXTURES.glob("*.yaml"))
    return tuple(dict.fromkeys((*MODES, *MPC_DERIVED, *files)))


def cueing_mode(spec: str | CueingMode) -> CueingMode:
    """The mode named ``spec`` (a mode, ``mpc-2dof``, a shipped ``fixtures/cueing/<name>.yaml`` stem such as
    ``3dof-tuned``) or read from the mode YAML at path ``spec``; a CueingMode is itself."""
    if isinstance(spec, CueingMode):
        return spec
    spec = str(spec)
    if spec in MODES or spec in MPC_DERIVED:
        return CueingMode(spec)
    if spec in shipped_modes():
        return CueingMode(str(FIXTURES / f"{spec}.yaml"))
    if Path(spec).suffix.lower() not in (".yaml", ".yml"):
        raise ModeArgumentError(f"--cueing: unknown mode {spec!r}: use one of {', '.join(shipped_modes())} "
                                    "or a mode YAML file")
    return CueingMode(spec)


def mode_platform(mode: CueingMode) -> str:
    """The platform a mode cues (appendix-d: the 3-DOF rig)."""
    return "3dof" if isinstance(mode.config, AppendixDConfig) else mode.config.platform


def check_rig_pairing(spec: str, mode: CueingMode, platform: str) -> None:
    """Refuse a mode that cues another platform than the rig's ``platform`` (2dof, 3dof): its strokes
    mean other legs. appendix-d, the as-built plugin, runs on either (the as-built rig drove only
    its front actuator with it)."""
    own = mode_platform(mode)
    if own != platform and not isinstance(mode.config, AppendixDConfig):
        raise ModeArgumentError(f"--cueing {spec}: the mode cues the {own} platform, not --platform {platform} "
                                f"(appendix-d, the as-built plugin, runs on either)")
