"""The serialised FMU state: versioned JSON with exact float bits, never pickle; foreign blobs are refused.

A refused blob must not run code (a crafted pickle that would create a marker file leaves none), must not
change the instance, and must make it refuse the next doStep with the reason in its log.
"""

from __future__ import annotations

import json
import math
import os
import pickle
import struct
from pathlib import Path

import fmi_glue
import numpy as np
import pytest
from fmpy import extract, instantiate_fmu, read_model_description
from fmpy.fmi1 import FMICallException


class _Marker:
    """Unpickling this calls os.system, which would create the marker file."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (os.system, (f"touch {self.path}",))


def _bits(value: float) -> bytes:
    return struct.pack("<d", value)


def test_round_trip_keeps_every_bit_and_type():
    nan_payload = struct.unpack("<d", struct.pack("<Q", 0x7FF8_0000_0000_1234))[0]
    values = [0.1, -0.0, 5e-324, math.inf, -math.inf, nan_payload, 1.0 / 3.0]
    f32 = [np.float32(0.1), np.float32(-0.0), np.float32(1e-45), np.float32("nan")]
    state = {"floats": values, "f32": tuple(f32), "f64": np.float64(0.2), 3: (True, None, "s", 7)}
    back = fmi_glue.decode_state(fmi_glue.encode_state(state, "X"), "X", {})
    assert [_bits(v) for v in back["floats"]] == [_bits(v) for v in values]
    assert isinstance(back["f32"], tuple) and all(type(v) is np.float32 for v in back["f32"])
    assert [v.tobytes() for v in back["f32"]] == [v.tobytes() for v in f32]
    assert type(back["f64"]) is np.float64 and back["f64"] == 0.2
    assert back[3] == (True, None, "s", 7)


def test_float_arrays_round_trip_bit_for_bit_and_bad_ones_are_refused():
    nan32 = np.array([0x7FC0_1234], dtype=np.uint32).view(np.float32)[0]
    a32 = np.array([[0.1, -0.0, 1e-45], [np.inf, nan32, 2.0]], dtype=np.float32)
    a64 = np.array([0.1, -0.0, 5e-324, -np.inf], dtype=np.float64)
    ai = np.array([-(2**63), 0, 2**63 - 1], dtype=np.int64)
    back = fmi_glue.decode_state(fmi_glue.encode_state({"a": a32, "b": a64, "i": ai}, "X"), "X", {})
    assert (
        back["a"].dtype == np.float32 and back["a"].shape == (2, 3) and back["a"].tobytes() == a32.tobytes()
    )
    assert back["b"].dtype == np.float64 and back["b"].tobytes() == a64.tobytes()
    assert back["i"].dtype == np.int64 and back["i"].tolist() == ai.tolist()
    back["a"][0, 0] = 1.0  # restored arrays are the model's working state: writable
    for bad in (
        {"a32": [2**32], "shape": [1]},
        {"a32": ["x"], "shape": [1]},
        {"a64": [1.5], "shape": [1]},
        {"ai": [2**63], "shape": [1]},
        {"ai": [1, 2], "shape": [3]},
        {"ai": [1], "shape": [-1]},
    ):
        blob = json.dumps({"format": _TAG, "fmu": "X", "version": 2, "state": bad}).encode()
        with pytest.raises(ValueError, match="array in the state"):
            fmi_glue.decode_state(blob, "X", {})


def test_blob_carries_a_format_tag_and_version():
    document = json.loads(fmi_glue.encode_state({"a": 1.5}, "CrazyfliePlant"))
    assert document["format"] == "crazyflie-fmi-twin state" and document["version"] == 2
    assert document["fmu"] == "CrazyfliePlant"


_TAG = "crazyflie-fmi-twin state"


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"version": 1}, "version 1 unknown"),
        ({"fmu": "Y"}, "of FMU 'Y'"),
        ({"format": "other"}, "not a crazyflie-fmi-twin state"),
        ({"state": {"o": "os:system", "a": {}}}, "not one of this FMU's model classes"),
        ({"state": {"x": 1}}, "unknown value encoding"),
    ],
)
def test_foreign_documents_are_refused_with_the_reason(fields, message):
    document = {"format": _TAG, "fmu": "X", "version": 2, "state": None} | fields
    with pytest.raises(ValueError, match=message):
        fmi_glue.decode_state(json.dumps(document).encode(), "X", {})


def test_a_pickle_blob_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "ran"
    with pytest.raises(ValueError, match="not UTF-8 JSON"):
        fmi_glue.decode_state(pickle.dumps(_Marker(marker)), "X", {})
    assert not marker.exists()


def _instance(fmu: Path, folder: Path):
    md = read_model_description(str(fmu))
    messages: list[str] = []

    def logger(_env, _instance, _status, _category, message) -> None:
        messages.append(message.decode(errors="replace"))

    inst = instantiate_fmu(
        extract(str(fmu), str(folder)), md, fmi_type="CoSimulation", debug_logging=True, logger=logger
    )
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    return inst, md, messages


@pytest.mark.parametrize("role", ["plant", "controller"])
def test_crafted_blobs_through_the_fmu_run_nothing_and_refuse_the_next_step(
    role, plant_fmu, controller_fmu, tmp_path
):
    fmu = plant_fmu if role == "plant" else controller_fmu
    inst, md, messages = _instance(fmu, tmp_path / "fmu")
    marker = tmp_path / "ran"
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    try:
        inst.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
        before = inst.getReal(outputs)
        blob = inst.serializeFMUstate(inst.getFMUstate())
        assert json.loads(bytes(blob))["fmu"] == md.modelName  # JSON, not pickle
        newer = json.loads(bytes(blob)) | {"version": 99}
        for crafted, reason in (
            (pickle.dumps(_Marker(marker)), "not UTF-8 JSON"),
            (json.dumps(newer).encode(), "version 99 unknown"),
        ):
            inst.setFMUstate(inst.deSerializeFMUstate(crafted))
            assert not marker.exists()
            assert any("FMU state not restored" in m and reason in m for m in messages), messages
            assert inst.getReal(outputs) == before  # the instance kept its own state
            with pytest.raises(FMICallException, match="fmi2DoStep"):
                inst.doStep(currentCommunicationPoint=1e-3, communicationStepSize=1e-3)
            # the instance's own saved state is accepted again and clears the refusal
            inst.setFMUstate(inst.deSerializeFMUstate(blob))
            inst.doStep(currentCommunicationPoint=1e-3, communicationStepSize=1e-3)
            inst.setFMUstate(inst.deSerializeFMUstate(blob))
    finally:
        inst.terminate()
        inst.freeInstance()
