"""The FMI 2.0 calling sequence exercised through fmpy, on one FMU at a time.

Checks (FMI 2.0 standard, section 4.2.4 state machine of a co-simulation slave; docs/FMI_NOTES.md):
- instantiate -> setupExperiment -> enter/exitInitializationMode -> doStep... -> terminate -> freeInstance,
  20 times in one process, each cycle giving the same outputs;
- fmi2Reset followed by a second run gives outputs identical to the first;
- two instances of the FMU in one process, fed different inputs and stepped interleaved, each give exactly
  what a lone instance with the same inputs gives;
- getFMUstate/setFMUstate and serialize/deserialize restore every hidden state: a run resumed from a
  state saved after N steps (in the same instance, and in a fresh instance) is bit-identical to the
  uninterrupted run.

The inputs are a deterministic excitation that moves every input (PWM around hover for the plant,
slow sinusoids of the estimated state for the controller), so integrators and filters are active.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from harness.compliance.result import CheckResult

STEP = 1e-3
SEQUENCE_CYCLES = 20


def _bits(value) -> str:
    return float(value).hex() if isinstance(value, float) else repr(value)


@dataclass
class Driver:
    """Extracts an FMU once and makes instances of it that are fed the gate's excitation."""

    path: Path

    def __post_init__(self) -> None:
        self.md = read_model_description(str(self.path), validate=False)
        self.dir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="cfsim_seq_"))
        v = self.md.modelVariables
        self.real_in = [x for x in v if x.causality == "input" and x.type == "Real"]
        self.int_in = [x for x in v if x.causality == "input" and x.type == "Integer"]
        self.outputs = [x for x in v if x.causality == "output" and x.type in ("Real", "Integer", "Boolean")]
        self.out_real = [x.valueReference for x in self.outputs if x.type == "Real"]
        self.out_int = [x.valueReference for x in self.outputs if x.type == "Integer"]
        self.out_bool = [x.valueReference for x in self.outputs if x.type == "Boolean"]
        self.messages: list[str] = []

    def close(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)

    def slave(self, name: str) -> FMU2Slave:
        return FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )

    def start(self, slave: FMU2Slave, instantiate: bool = True) -> None:
        if instantiate:
            slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()

    def inputs(self, slave: FMU2Slave, k: int, phase: float = 0.0) -> None:
        """Set every input for step k; `phase` selects a different but equally deterministic excitation."""
        if self.int_in:
            vals = [
                int(40000 + 3000 * math.sin(0.011 * k * (j + 1) + phase)) for j in range(len(self.int_in))
            ]
            slave.setInteger([x.valueReference for x in self.int_in], vals)
        if self.real_in:
            vals = []
            for j, x in enumerate(self.real_in):
                base = float(x.start) if x.start not in (None, "") else 0.0
                amp = 0.05 * max(1.0, abs(base))
                vals.append(base + amp * math.sin(0.0037 * k * (j + 1) + phase + j))
            slave.setReal([x.valueReference for x in self.real_in], vals)

    def outputs_now(self, slave: FMU2Slave) -> tuple[str, ...]:
        out = []
        if self.out_real:
            out += [_bits(v) for v in slave.getReal(self.out_real)]
        if self.out_int:
            out += [repr(v) for v in slave.getInteger(self.out_int)]
        if self.out_bool:
            out += [repr(bool(v)) for v in slave.getBoolean(self.out_bool)]
        return tuple(out)

    def run(self, slave: FMU2Slave, k0: int, n: int, phase: float = 0.0) -> list[tuple[str, ...]]:
        rows = []
        for k in range(k0, k0 + n):
            self.inputs(slave, k, phase)
            slave.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
            rows.append(self.outputs_now(slave))
        return rows


def _release(slave, state) -> None:
    """Free a saved state, then the instance that holds it."""
    slave.freeFMUstate(state)
    slave.terminate()
    slave.freeInstance()


def _first_difference(a: list, b: list) -> str:
    for i, (ra, rb) in enumerate(zip(a, b, strict=False)):
        if ra != rb:
            return f"first difference at step {i + 1}"
    return "lengths differ" if len(a) != len(b) else "identical"


def check_lifecycle(drv: Driver, cycles: int = SEQUENCE_CYCLES, steps: int = 50) -> CheckResult:
    name = f"{drv.path.name}: instantiate..free {cycles} times in one process, same outputs"
    first = None
    for c in range(cycles):
        slave = drv.slave(f"cycle{c}")
        drv.start(slave)
        rows = drv.run(slave, 0, steps)
        slave.terminate()
        slave.freeInstance()
        if first is None:
            first = rows
        elif rows != first:
            return CheckResult(name, False, [f"cycle {c + 1}: {_first_difference(first, rows)}"])
    return CheckResult(name, True, [f"{cycles} cycles of {steps} steps, outputs identical"])


def check_reset(drv: Driver, steps: int = 300) -> CheckResult:
    name = f"{drv.path.name}: fmi2Reset then a second run gives identical results"
    slave = drv.slave("reset")
    drv.start(slave)
    a = drv.run(slave, 0, steps)
    slave.reset()
    drv.start(slave, instantiate=False)
    b = drv.run(slave, 0, steps)
    slave.terminate()
    slave.freeInstance()
    ok = a == b
    return CheckResult(name, ok, [f"{steps} steps before and after reset: {_first_difference(a, b)}"])


def check_two_instances(drv: Driver, steps: int = 300) -> CheckResult:
    name = f"{drv.path.name}: two instances in one process stay independent"
    # A gets one excitation and one step per round; B another excitation and two steps per round, so the
    # instances differ in inputs, in time and in call rhythm.
    plan = {"A": (0.0, steps), "B": (1.3, 2 * steps)}
    solo = {}
    for label, (phase, n) in plan.items():
        s = drv.slave(f"solo{label}")
        drv.start(s)
        solo[label] = drv.run(s, 0, n, phase)
        s.terminate()
        s.freeInstance()
    a, b = drv.slave("twinA"), drv.slave("twinB")
    drv.start(a)
    drv.start(b)
    ra, rb = [], []
    for k in range(steps):
        ra += drv.run(a, k, 1, plan["A"][0])
        rb += drv.run(b, 2 * k, 2, plan["B"][0])
    for s in (a, b):
        s.terminate()
        s.freeInstance()
    ok = ra == solo["A"] and rb == solo["B"]
    details = [
        f"instance A ({steps} steps) vs alone: {_first_difference(solo['A'], ra)}",
        f"instance B ({2 * steps} steps, two per round) vs alone: {_first_difference(solo['B'], rb)}",
    ]
    if solo["A"] == solo["B"][:steps]:
        ok = False
        details.append("the two excitations gave the same outputs, so the check proves nothing")
    return CheckResult(name, ok, details)


def check_state(drv: Driver, before: int = 400, after: int = 400) -> CheckResult:
    name = f"{drv.path.name}: get/set and serialize/deserialize FMU state resume bit-identically"
    details, ok = [], True
    ref = drv.slave("reference")
    drv.start(ref)
    drv.run(ref, 0, before)
    state = ref.getFMUstate()
    blob = ref.serializeFMUstate(state)
    uninterrupted = drv.run(ref, before, after)
    # Same instance: rewind to the saved state and run the same continuation again.
    ref.setFMUstate(state)
    rewound = drv.run(ref, before, after)
    ok &= rewound == uninterrupted
    details.append(
        f"setFMUstate in the same instance, {after} steps: {_first_difference(uninterrupted, rewound)}"
    )
    _release(ref, state)
    # Fresh instance: the serialized bytes must carry every hidden state.
    fresh = drv.slave("restored")
    drv.start(fresh)
    restored = fresh.deSerializeFMUstate(bytes(blob))
    fresh.setFMUstate(restored)
    resumed = drv.run(fresh, before, after)
    ok &= resumed == uninterrupted
    details.append(
        f"deserialized into a fresh instance ({len(blob)} bytes), {after} steps: "
        f"{_first_difference(uninterrupted, resumed)}"
    )
    _release(fresh, restored)
    if len(set(uninterrupted)) < 2:
        ok = False
        details.append("outputs did not change over the continuation, so the check proves nothing")
    return CheckResult(name, ok, details)


def sequence_checks(fmu: Path | str) -> list[CheckResult]:
    drv = Driver(Path(fmu))
    results = []
    try:
        for check in (check_lifecycle, check_reset, check_two_instances, check_state):
            try:
                results.append(check(drv))
            except Exception as exc:  # an FMI call failed: that is this check's finding
                results.append(
                    CheckResult(f"{drv.path.name}: {check.__name__}", False, [f"{type(exc).__name__}: {exc}"])
                )
    finally:
        drv.close()
    return results
