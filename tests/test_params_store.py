"""Stored parameters: written atomically in the vehicle's state directory, restored at start, checked again."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from uvpilot.loading.configs import parse_config
from uvpilot.service.param_service import VehicleParameters
from uvpilot.service.param_store import ParamStore


def _cfg(state: Path):  # type: ignore[no-untyped-def]
    return parse_config(f"""
vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpin:127.0.0.1:14551"}}
gcs: {{url: "udpin:127.0.0.1:14550"}}
speed_mps: 1.5
guidance: {{law: alos, lookahead: {{min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}}}}
state: {{dir: "{state}"}}
""", "boat.yaml")


def test_a_save_replaces_the_file_whole_and_leaves_no_temporary(tmp_path: Path) -> None:
    store = ParamStore(tmp_path)
    store.save({"ALOS_K_O": 50.0})
    store.save({"ALOS_K_O": 60.0, "LA_MAX_M": 8.0})
    assert json.loads((tmp_path / "params.json").read_text()) == {
        "version": 1, "params": {"ALOS_K_O": 60.0, "LA_MAX_M": 8.0}}
    assert [p.name for p in tmp_path.iterdir()] == ["params.json"]
    assert store.load() == {"ALOS_K_O": 60.0, "LA_MAX_M": 8.0}


def test_restore_applies_what_validates_and_reports_what_does_not(tmp_path: Path) -> None:
    ParamStore(tmp_path).save({"ALOS_K_O": 50.0, "LA_MIN_M": 7.0, "NO_SUCH": 1.0, "GUID_LAW": 0.0})
    params, cfg = VehicleParameters.restore(_cfg(tmp_path), (0.0, 3.0))
    assert cfg.guidance.alos.k_o == 50.0
    assert cfg.guidance.lookahead.min_m == 2.0 and cfg.guidance.law == "alos"  # refused ones: the file's
    assert params.server.cfg is cfg
    texts = [(lvl, t) for lvl, t in params.report]
    assert (logging.ERROR, "stored parameter LA_MIN_M = 7 ignored: LA_MIN_M: lookahead needs 0 < min_m <= max_m") \
        in texts
    assert (logging.ERROR, "stored parameter NO_SUCH = 1 ignored: no parameter NO_SUCH") in texts
    assert any(t.startswith("stored parameter GUID_LAW = 0 ignored: GUID_LAW cannot change while running")
               for _, t in texts)
    assert (logging.INFO, f"restored 1 parameter from {tmp_path / 'params.json'}: ALOS_K_O=50") in texts
    assert params.changed_values(cfg) == {"ALOS_K_O": 50.0}


def test_an_unreadable_store_is_set_aside_and_reported(tmp_path: Path) -> None:
    (tmp_path / "params.json").write_text('{"version": 1, "params": {"ALOS_K_O": "fast"}}')
    params, cfg = VehicleParameters.restore(_cfg(tmp_path), (0.0, 3.0))
    assert cfg.guidance.alos.k_o == 100.0
    assert (tmp_path / "params.json.bad").exists() and not (tmp_path / "params.json").exists()
    assert params.report[0][0] == logging.ERROR and "unreadable stored parameters" in params.report[0][1]
