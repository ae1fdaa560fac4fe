"""Importers that write every parameter's declared start value back must not undo a chosen preset/release.

The declared starts are the defaults (plant preset "best", release "2026.08"); the expected values come from
the paper's presets (docs/ARCHITECTURE.md) and the seed's yaw-rate Ki (docs/SEED_MODEL.md §2), not from the
adapters.
"""

from fmpy import extract, instantiate_fmu, read_model_description


def _start_all_then_read(fmu, choose: dict[str, str], read: list[str]) -> dict[str, object]:
    md = read_model_description(str(fmu))
    fmu_inst = instantiate_fmu(extract(str(fmu)), md, fmi_type="CoSimulation")
    fmu_inst.setupExperiment(startTime=0.0)
    fmu_inst.enterInitializationMode()
    by_name = {v.name: v for v in md.modelVariables}
    for name, value in choose.items():
        fmu_inst.setString([by_name[name].valueReference], [value])
    for v in md.modelVariables:  # what a tool that writes back every declared start does
        if v.causality != "parameter" or v.name in choose:
            continue
        setter = {"Real": fmu_inst.setReal, "Integer": fmu_inst.setInteger, "Boolean": fmu_inst.setBoolean}
        if v.type in setter:
            start = {"Real": float, "Integer": int, "Boolean": lambda s: s in (True, "true")}[v.type](v.start)
            setter[v.type]([v.valueReference], [start])
    fmu_inst.exitInitializationMode()
    out = {}
    for name in read:
        v = by_name[name]
        getter = {"Real": fmu_inst.getReal, "Boolean": fmu_inst.getBoolean, "String": fmu_inst.getString}
        out[name] = getter[v.type]([v.valueReference])[0]
    fmu_inst.terminate()
    fmu_inst.freeInstance()
    return out


def test_writing_back_start_values_keeps_the_paper_text_preset(plant_fmu):
    got = _start_all_then_read(plant_fmu, {"preset": "paper-text"}, ["tau_motor", "motor_stops_at_zero"])
    # paper-text: no motor dynamics, the affine map's 4070 rpm at PWM 0 (docs/ARCHITECTURE.md, Plant presets)
    assert got == {"tau_motor": 0.0, "motor_stops_at_zero": False}


def test_writing_back_start_values_keeps_the_seed_yaw_rate_ki(controller_fmu):
    got = _start_all_then_read(controller_fmu, {"release": "seed-simulink"}, ["pid_rate.yaw_ki"])
    assert got["pid_rate.yaw_ki"] == 16.67
