"""FMU state of the built-in arms: fmi2Get/Set/FreeFMUstate and the serialization.

Each test runs for both arms (the ``builtin_arm`` fixture) through fmpy's
FMU2Model / FMU2Slave (``fmu_instance.Instance``, which also counts the
memory the FMU takes through the callbacks).  A run saved at t1, continued to
t2, restored and continued again must give the same bits, in Model Exchange
(a small RK4 loop of the test's own) and Co-Simulation (fmi2DoStep), also
after serialize -> free -> deserialize, in the same or a fresh instance.
"""

from __future__ import annotations

import math
import struct
from ctypes import byref, c_double, c_size_t, create_string_buffer

import numpy as np
import pytest
from fmpy.fmi2 import (
    fmi2CoSimulation,
    fmi2Error,
    fmi2FMUstate,
    fmi2ModelExchange,
    fmi2OK,
    fmi2Terminated,
)
from fmpy.validation import validate_fmu
from helpers.fmu_instance import Instance, vr_array
from helpers.fmus import ExtractedFMU

from fmu_ctrl.builtin.arm_catalogue import BUILTIN_MODELS, arm_model
from fmu_ctrl.builtin.codegen import generated_files

H = 1e-3  # communication step (CS) and RK4 step (ME), s
N1, N2 = 150, 250  # steps to t1, then from t1 to t2
#: Parameters away from the defaults, so a restored run shows they came along.
PARAMETERS = {"b[1]": 0.5, "fc[2]": 1.0, "vs[2]": 0.05, "tau_max[1]": 40.0, "kappa[1,1]": -1.0}
CS_PARAMETERS = {**PARAMETERS, "max_internal_step": 1e-4}


def outputs(arm: Instance) -> list[str]:
    return [v.name for v in arm.md.modelVariables if v.causality == "output"]


def command(arm: Instance, k: int) -> dict[str, float]:
    """The input at step k: a different smooth signal per joint."""
    n = arm.n_states // 2
    return {f"u[{i}]": 20.0 * math.sin(0.013 * k * i + i) for i in range(1, n + 1)}


def cs_run(arm: Instance, k0: int, steps: int) -> np.ndarray:
    """fmi2DoStep from step k0 for `steps` steps; every output after each step."""
    rows = []
    for k in range(k0, k0 + steps):
        arm.set(command(arm, k))
        assert arm.do_step(k * H, H) == fmi2OK
        rows.append(arm.get(outputs(arm)))
    return np.array(rows)


def me_run(arm: Instance, k0: int, steps: int) -> np.ndarray:
    """Classic RK4 over the FMU's derivatives from step k0, x read from the FMU at the start."""
    x = arm.states()
    f = arm.rhs()
    rows = []
    for k in range(k0, k0 + steps):
        t = k * H
        arm.set(command(arm, k))
        arm.fmu.setTime(t)
        k1 = f(t, x)
        k2 = f(t + H / 2, x + H / 2 * k1)
        k3 = f(t + H / 2, x + H / 2 * k2)
        k4 = f(t + H, x + H * k3)
        x = x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        arm.fmu.setTime(t + H)
        arm.set_states(x)
        arm.fmu.completedIntegratorStep()
        rows.append(arm.get(outputs(arm)))
    return np.array(rows)


RUN = {fmi2ModelExchange: me_run, fmi2CoSimulation: cs_run}
KINDS = pytest.mark.parametrize("kind", [fmi2ModelExchange, fmi2CoSimulation], ids=["me", "cs"])


def started(instances, fmu: ExtractedFMU, kind: int) -> Instance:
    """An instance with PARAMETERS, initialised (ME: in continuous-time mode), run to t1."""
    arm = instances(fmu, kind)
    arm.start(CS_PARAMETERS if kind == fmi2CoSimulation else PARAMETERS)
    RUN[kind](arm, 0, N1)
    return arm


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def test_both_interfaces_declare_the_fmu_state(builtin_arm: ExtractedFMU) -> None:
    md = builtin_arm.md
    for interface in (md.modelExchange, md.coSimulation):
        assert interface.canGetAndSetFMUstate and interface.canSerializeFMUstate
    assert validate_fmu(str(builtin_arm.path)) == []
    # the XML's flags and the C table's come from one flag (codegen.FMU_STATE)
    files = generated_files(arm_model(md.modelName))
    assert files["modelDescription.xml"].count('canGetAndSetFMUstate="true"') == 2
    assert "    1, /* FMU state: get, set, serialize */" in files["model_description.c"]


@KINDS
def test_restoring_a_saved_state_replays_the_run_bit_for_bit(
    builtin_arm: ExtractedFMU, instances, kind: int
) -> None:
    arm = started(instances, builtin_arm, kind)
    at_t1 = arm.get(outputs(arm))
    state = arm.fmu.getFMUstate()
    first = RUN[kind](arm, N1, N2)
    assert not np.allclose(first[-1], at_t1)  # the arm moved between t1 and t2
    arm.fmu.setFMUstate(state)
    assert same_bits(arm.get(outputs(arm)), at_t1)
    again = RUN[kind](arm, N1, N2)
    assert same_bits(again, first)
    arm.fmu.freeFMUstate(state)
    assert state.value is None  # the standard: *FMUstate = NULL after freeing


@KINDS
@pytest.mark.parametrize("target", ["same", "fresh"])
def test_a_serialized_state_restores_the_run_in_the_same_or_a_fresh_instance(
    builtin_arm: ExtractedFMU, instances, kind: int, target: str
) -> None:
    arm = started(instances, builtin_arm, kind)
    state = arm.fmu.getFMUstate()
    buffer = arm.fmu.serializeFMUstate(state)
    arm.fmu.freeFMUstate(state)
    first = RUN[kind](arm, N1, N2)
    assert arm.fmu.serializeFMUstate(arm.fmu.getFMUstate()) != buffer  # the state moved on
    if target == "fresh":
        # instantiated only, default parameters: mode, time, parameters all come from the state
        arm = instances(builtin_arm, kind)
        arm.instantiate()
    restored = arm.fmu.deSerializeFMUstate(buffer)
    arm.fmu.setFMUstate(restored)
    again = RUN[kind](arm, N1, N2)
    assert same_bits(again, first)
    assert arm.fmu.serializeFMUstate(restored) == buffer  # the round trip loses nothing


@KINDS
def test_the_serialized_layout_is_versioned_and_deterministic(
    builtin_arm: ExtractedFMU, instances, kind: int
) -> None:
    arm = started(instances, builtin_arm, kind)
    buffer = arm.fmu.serializeFMUstate(arm.fmu.getFMUstate())
    guid = arm.md.guid.encode()
    n_reals = len(arm.md.modelVariables)
    assert len(buffer) == 40 + len(guid) + 8 * n_reals
    assert buffer[:8] == b"fmu-ctrl" and struct.unpack_from("<II", buffer, 8) == (1, len(guid))
    assert buffer[16 : 16 + len(guid)] == guid
    mode = 1 << 4 if kind == fmi2CoSimulation else 1 << 3  # step complete / continuous time
    kind_, mode_, stale, n_ = struct.unpack_from("<IIII", buffer, 16 + len(guid))
    assert (kind_, mode_, n_) == (kind, mode, n_reals) and stale in (0, 1)
    time, *reals = struct.unpack_from(f"<{1 + n_reals}d", buffer, 32 + len(guid))
    assert time == pytest.approx(N1 * H, rel=1e-12)
    assert reals == list(arm.get([v.name for v in arm.md.modelVariables]))
    assert arm.fmu.serializeFMUstate(arm.fmu.getFMUstate()) == buffer


def corruptions(arm: Instance, buffer: bytes) -> list[tuple[bytes, str]]:
    """(buffer, what the log must say) for buffers the FMU must refuse."""
    g = len(arm.md.guid)
    tail = 16 + g  # interface, mode, flag, number of reals

    def patched(offset: int, value: int) -> bytes:
        return buffer[:offset] + struct.pack("<I", value) + buffer[offset + 4 :]

    other_interface = fmi2ModelExchange if arm.kind == fmi2CoSimulation else fmi2CoSimulation
    (other_arm,) = set(BUILTIN_MODELS) - {arm.md.modelName}
    other_guid = arm_model(other_arm).guid.encode()
    assert len(other_guid) == g
    # every truncation: without the 16-byte prefix there is no header to read
    cases = [
        (buffer[:n], "not a serialized state" if n < 16 else "truncated")
        for n in range(len(buffer))
    ]
    cases += [
        (buffer + b"\0", "trailing bytes"),
        (b"FMU-CTRL" + buffer[8:], "not a serialized state"),
        (patched(8, 2), "format 2"),
        (patched(12, g + 1), "another model"),
        (buffer[:16] + other_guid + buffer[tail:], "another model"),  # the other arm's
        (patched(tail, other_interface), "instance"),
        (patched(tail + 4, 3), "invalid mode"),
        (patched(tail + 4, 1 << 5), "invalid mode"),  # step in progress: never entered
        (patched(tail + 4, 1 << (2 if arm.kind == fmi2CoSimulation else 4)), "invalid mode"),
        (patched(tail + 8, 2), "invalid mode"),
        (patched(tail + 12, len(arm.md.modelVariables) - 1), "real variables"),
    ]
    return cases


@KINDS
def test_wrong_or_truncated_buffers_are_refused_and_a_saved_state_recovers(
    builtin_arm: ExtractedFMU, instances, kind: int
) -> None:
    arm = started(instances, builtin_arm, kind)
    good = arm.fmu.getFMUstate()
    buffer = arm.fmu.serializeFMUstate(good)
    cases = corruptions(arm, buffer)
    assert len(cases) > len(buffer)
    for bad, message in cases:
        arm.log.clear()
        state = fmi2FMUstate()
        status = arm.status(
            "fmi2DeSerializeFMUstate", create_string_buffer(bad, len(bad)), len(bad), byref(state)
        )
        assert status == fmi2Error, (len(bad), message)
        assert state.value is None
        errors = arm.errors()
        assert len(errors) == 1 and errors[0].startswith("fmi2DeSerializeFMUstate: ")
        assert message in errors[0], (errors, message)
    # a refused buffer is an error (the instance is in the error state); the saved
    # state brings it back, and the run goes on as before
    assert arm.status("fmi2GetReal", None, 0, None) == fmi2OK  # legal in the error state
    arm.fmu.setFMUstate(good)
    reference = instances(builtin_arm, kind)
    reference.instantiate()
    reference.fmu.setFMUstate(reference.fmu.deSerializeFMUstate(buffer))
    assert same_bits(RUN[kind](arm, N1, 20), RUN[kind](reference, N1, 20))


@KINDS
def test_unknown_or_freed_states_are_refused_without_being_read(
    builtin_arm: ExtractedFMU, instances, kind: int
) -> None:
    arm = started(instances, builtin_arm, kind)
    other = instances(builtin_arm, kind)
    other.instantiate()
    foreign = other.fmu.getFMUstate()
    assert arm.status("fmi2SetFMUstate", foreign) == fmi2Error
    assert "not a state of this instance" in arm.errors()[-1]
    state = arm.fmu.getFMUstate()
    freed = fmi2FMUstate(state.value)
    arm.fmu.freeFMUstate(state)
    for call in ("fmi2SetFMUstate", "fmi2SerializedFMUstateSize"):
        args = (freed,) if call == "fmi2SetFMUstate" else (freed, byref(c_size_t()))
        assert arm.status(call, *args) == fmi2Error
        assert "not a state of this instance" in arm.errors()[-1]
    assert arm.status("fmi2FreeFMUstate", byref(freed)) == fmi2Error
    assert arm.status("fmi2SetFMUstate", None) == fmi2Error
    assert "FMUstate is NULL" in arm.errors()[-1]
    assert arm.status("fmi2FreeFMUstate", None) == fmi2OK  # ignored, as the standard asks
    assert arm.status("fmi2FreeFMUstate", byref(fmi2FMUstate())) == fmi2OK


@KINDS
def test_a_state_passed_back_is_overwritten_and_unfreed_states_die_with_the_instance(
    builtin_arm: ExtractedFMU, instances, kind: int
) -> None:
    arm = started(instances, builtin_arm, kind)
    before = len(arm.live_blocks)
    state = arm.fmu.getFMUstate()
    address, saved = state.value, arm.fmu.serializeFMUstate(state)
    RUN[kind](arm, N1, 5)
    assert arm.status("fmi2GetFMUstate", byref(state)) == fmi2OK
    assert state.value == address and len(arm.live_blocks) == before + 1
    assert arm.fmu.serializeFMUstate(state) != saved
    restored = arm.fmu.deSerializeFMUstate(saved, state)  # fmpy's re-use of a state
    assert restored.value == address and arm.fmu.serializeFMUstate(state) == saved
    arm.fmu.getFMUstate()
    arm.fmu.getFMUstate()
    assert len(arm.live_blocks) == before + 3
    arm.close()  # fmi2FreeInstance frees the three states too (the fixture checks none is left)
    assert arm.live_blocks == set()


def test_a_state_saved_before_a_discarded_step_takes_the_slave_back(
    builtin_arm: ExtractedFMU, instances
) -> None:
    arm = started(instances, builtin_arm, fmi2CoSimulation)
    state = arm.fmu.getFMUstate()
    arm.set({"u[1]": math.nan})
    assert arm.do_step(N1 * H, H) != fmi2OK  # discarded: step failed, terminated is true
    assert arm.fmu.getBooleanStatus(fmi2Terminated)
    arm.fmu.setFMUstate(state)
    assert not arm.fmu.getBooleanStatus(fmi2Terminated)
    fresh = started(instances, builtin_arm, fmi2CoSimulation)
    assert same_bits(cs_run(arm, N1, 20), cs_run(fresh, N1, 20))


@KINDS
def test_states_keep_the_mode_they_were_saved_in(
    builtin_arm: ExtractedFMU, instances, kind: int
) -> None:
    arm = instances(builtin_arm, kind)
    arm.instantiate()
    instantiated = arm.fmu.getFMUstate()
    arm.fmu.setupExperiment(startTime=0.0)
    arm.fmu.enterInitializationMode()
    initialization = arm.fmu.getFMUstate()
    arm.fmu.exitInitializationMode()
    arm.fmu.terminate()
    terminated = arm.fmu.getFMUstate()
    m1 = vr_array(arm.vr["m1"])
    # a parameter can be set when instantiated and in initialization mode, not when terminated
    for state, settable in ((terminated, False), (instantiated, True), (initialization, True)):
        arm.fmu.setFMUstate(state)
        status = arm.status("fmi2SetReal", m1, 1, (c_double * 1)(5.5))
        assert (status == fmi2OK) is settable
    assert arm.status("fmi2Terminate") == fmi2Error  # initialization mode: illegal
