"""Where CFM 2 puts a datagram: the receive part of fixtures/protocol/uso_frame.yaml, validated."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from .config_errors import yaml_error
from .stl.operands import AREA_WORDS

#: the frame layout shared by the sender and the PLC emulator
DEFAULT_FRAME_YAML = Path(__file__).resolve().parent.parent / "fixtures" / "protocol" / "uso_frame.yaml"


class ConfigError(ValueError):
    """A configuration file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class ReceiveConfig:
    """UDP port, first flag word and size of the CFM 2 receive area."""

    udp_port: int = 1024
    receive_base_flag_word: int = 13
    receive_area_bytes: int = 128


def _int(doc: dict, key: str, lo: int, hi: int, file: str, default: int | None = None) -> int:
    if key not in doc:
        if default is not None and lo <= default <= hi:
            return default
        if default is not None:
            raise ConfigError(f"{file}: key '{key}' is missing and its default {default} does not fit "
                              f"(allowed {lo}..{hi} here): give it")
        raise ConfigError(f"{file}: missing key '{key}' (integer {lo}..{hi})")
    v = doc[key]
    if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
        raise ConfigError(f"{file}: key '{key}' = {v!r} must be an integer in {lo}..{hi}")
    return v


def load_receive_config(path: str | Path = DEFAULT_FRAME_YAML) -> ReceiveConfig:
    """Read udp_port, receive_base_flag_word and receive_area_bytes (optional) from a frame YAML."""
    file = str(path)
    try:
        doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{file}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(yaml_error(file, exc)) from None
    if not isinstance(doc, dict):
        raise ConfigError(f"{file}: expected a mapping at the top level")
    base = _int(doc, "receive_base_flag_word", 0, AREA_WORDS["F"] - 1, file)
    area = _int(doc, "receive_area_bytes", 1, 2 * (AREA_WORDS["F"] - base), file, default=128)
    return ReceiveConfig(_int(doc, "udp_port", 1, 65535, file), base, area)
