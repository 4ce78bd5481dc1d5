"""Where `hil lap dr2` looked for the shared lap, said in its error (issue 24 item 3: from the wheel
it looked in <venv>/lib/python3.11/shared/telemetry and called that "beside the checkout")."""
from __future__ import annotations

import pytest

from hil.telemetry import lap_names
from hil.telemetry.laps import load_lap
from plc_emulator.input_error import InputError


def test_the_variable_is_named_with_its_value(monkeypatch, tmp_path):
    monkeypatch.setenv("HIL_TELEMETRY_DIR", str(tmp_path / "none"))
    with pytest.raises(InputError, match=r"looked in \$HIL_TELEMETRY_DIR \(.*none\)"):
        load_lap("dr2")


def test_beside_a_checkout_it_says_so_and_from_an_install_it_asks_for_the_variable(monkeypatch):
    monkeypatch.delenv("HIL_TELEMETRY_DIR", raising=False)
    assert lap_names._in_checkout()                      # the tests run from this checkout
    assert lap_names.where_looked().startswith(f"looked beside the checkout ({lap_names.BESIDE_CHECKOUT})")
    monkeypatch.setattr(lap_names, "_in_checkout", lambda: False)
    assert "installed package, not a checkout: set HIL_TELEMETRY_DIR" in lap_names.where_looked()
