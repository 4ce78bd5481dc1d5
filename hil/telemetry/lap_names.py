"""Short lap names: `dr2` for the shared DiRT Rally 2.0 lap, `default` for the lap a first run uses.

The recorded telemetry is not part of the project (its licence and size); it lives in
``$HIL_TELEMETRY_DIR`` or, beside a checkout, in ``../shared/telemetry``. Commands and tests find
it the same way, through :func:`telemetry_dir`.
"""
from __future__ import annotations

import os
from pathlib import Path

#: the telemetry directory beside a checkout (``<repo>/../shared/telemetry``)
BESIDE_CHECKOUT = Path(__file__).resolve().parents[3] / "shared" / "telemetry"

#: short names of recorded laps, relative to the telemetry directory
NAMED_LAPS = {
    "dr2": Path("dr2_noorinbee") / "raw" / "dr2_r5turbo_noorinbee_final.npz",
    "dr2-default": Path("dr2_noorinbee") / "raw" / "dr2_r5turbo_noorinbee_default.npz",
}

#: what a LAP argument may be, for every command's --help (here, not in hil.telemetry.laps, so a
#: parser does not import the readers and numpy)
LAP_HELP = ("'synthetic' (the project's generated lap), 'dr2' (the shared DiRT Rally 2.0 lap in $HIL_TELEMETRY_DIR "
            "or ../shared/telemetry), 'default' (dr2 when there, else synthetic), 'manoeuvre:NAME' (braking, "
            "lane-change, slalom, bumps), a Codemasters capture (.f32le "
            "raw float32 packets or dr2_logger .npz), live Codemasters UDP 'udp[:PORT[:SECONDS]]' (default 20777, "
            "60 s), a game capture (.hilcap, hil capture; with --game, live UDP or a file of a game's packets), "
            "a physical-units CSV or an X-Sim raw CSV (docs/cueing.md)")


def telemetry_dir(env: dict | None = None) -> Path:
    """Where recorded laps live: ``$HIL_TELEMETRY_DIR`` if set, else ``../shared/telemetry``."""
    value = (os.environ if env is None else env).get("HIL_TELEMETRY_DIR")
    return Path(value) if value else BESIDE_CHECKOUT


def where_looked(env: dict | None = None) -> str:
    """Where :func:`telemetry_dir` looked and why, for a lap that is not there: the variable, the
    directory beside this checkout, or (an installed package, no checkout) that the variable is needed."""
    value = (os.environ if env is None else env).get("HIL_TELEMETRY_DIR")
    if value:
        return f"looked in $HIL_TELEMETRY_DIR ({value}); set HIL_TELEMETRY_DIR to the telemetry directory"
    if _in_checkout():
        return f"looked beside the checkout ({BESIDE_CHECKOUT}); or set HIL_TELEMETRY_DIR"
    return "this is an installed package, not a checkout: set HIL_TELEMETRY_DIR to the telemetry directory"


def _in_checkout() -> bool:
    """True when this package runs from a source checkout (its pyproject.toml beside the package)."""
    return (Path(__file__).resolve().parents[2] / "pyproject.toml").is_file()


def named_lap(name: str, env: dict | None = None) -> Path | None:
    """The file of a short lap name (``dr2``), or None if ``name`` is not one."""
    rel = NAMED_LAPS.get(name)
    return None if rel is None else telemetry_dir(env) / rel


def resolve_lap(lap: str | Path, env: dict | None = None) -> str | Path:
    """A LAP argument with short names resolved: ``default`` is ``dr2`` when its file is there, else
    ``synthetic``; ``dr2`` is its file (a missing file is reported by the loader, naming it); any
    other value is returned unchanged."""
    text = str(lap)
    if text == "default":
        path = named_lap("dr2", env)
        return path if path.exists() else "synthetic"
    return named_lap(text, env) or lap


def named_here(lap: str) -> tuple[str, str | None]:
    """A lap as a campaign or tuning file names it: ``default`` as what it names here and now (``dr2``
    when its file is there, else ``synthetic``), and why it cannot be run (a short name whose shared
    file is absent), else None."""
    if lap == "default":
        lap = "dr2" if str(resolve_lap("default")) != "synthetic" else "synthetic"
    if lap in NAMED_LAPS and not named_lap(lap).exists():
        return lap, f"{lap!r}: the shared telemetry is not at {named_lap(lap)} (set HIL_TELEMETRY_DIR)"
    return lap, None


def is_shared(lap: str | Path, env: dict | None = None) -> bool:
    """Whether ``lap`` is a short name or the file one names (its absence is the shared telemetry's)."""
    text = str(lap)
    return text in NAMED_LAPS or any(text == str(named_lap(n, env)) for n in NAMED_LAPS)


#: the games hil.telemetry.games reads (here so that building the parser imports no numpy)
GAME_NAMES = ("codemasters", "f1", "beamng", "ac", "forza")
GAME_HELP = (f"read LAP as this game's telemetry ({', '.join(GAME_NAMES)}): live with LAP udp[:PORT[:SECONDS]] "
             "(PORT defaults to the game's), or a file of its packets back to back; a .hilcap capture "
             "(hil capture) names its own game")
