"""The isolation watchdog, the trip of a scenario through the pipe, how the child is started."""

import multiprocessing
import os
import pickle
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from helpers import PAPER, cli_env, run_cli
from helpers.fault_runs import fault_scenario

from fmu_ctrl.isolation import protocol
from fmu_ctrl.isolation.child import IsolatedChild
from fmu_ctrl.isolation.watchdog import _Stream, watch
from fmu_ctrl.scenario.scenario import load_scenario


class FakeChild:
    """Stands in for the child process: a thread that reports a growing time until killed."""

    def __init__(self, sender, report: bool, start: bool = True) -> None:
        if start:
            sender.send_bytes(protocol.encode_started())
        self.killed = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(sender, report), daemon=True)
        self._thread.start()

    def _run(self, sender, report: bool) -> None:
        t = 0.0
        while not self.killed.is_set():
            if report:
                t += 0.001
                sender.send_bytes(protocol.encode_time(t))
            self.killed.wait(0.01)  # paced like a child reporting progress; returns when killed

    def is_alive(self) -> bool:
        return not self.killed.is_set()

    def kill(self) -> None:
        self.killed.set()


def test_a_child_that_reports_but_never_ends_is_killed_at_the_hard_limit():
    receiver, sender = multiprocessing.Pipe(duplex=False)
    child = FakeChild(sender, report=True)
    stream = _Stream()
    started = time.monotonic()
    status, message = watch(child, receiver, stream, None, stall_timeout=30, hard_limit=0.5)
    assert time.monotonic() - started >= 0.5  # not before the hard limit
    assert child.killed.is_set() and status == "failed"
    assert message.startswith("still running 0.5 s after the start: watchdog killed the FMU ")
    assert message.endswith(f"process at t = {stream.time:.6g} s") and stream.time > 0


def test_a_silent_child_is_killed_after_the_stall_timeout():
    receiver, sender = multiprocessing.Pipe(duplex=False)
    child = FakeChild(sender, report=False)
    status, message = watch(child, receiver, _Stream(), None, stall_timeout=0.3, hard_limit=30)
    assert child.killed.is_set()
    assert (status, message) == (
        "failed",
        "no progress for 0.3 s: watchdog killed the FMU process at t = 0 s",
    )


def test_the_start_up_is_not_a_stall_but_has_a_bound_of_its_own():
    receiver, sender = multiprocessing.Pipe(duplex=False)
    child = FakeChild(sender, report=False, start=False)
    status, message = watch(
        child, receiver, _Stream(), None, stall_timeout=0.05, hard_limit=30, startup_timeout=0.5
    )
    assert child.killed.is_set()
    assert (status, message) == ("failed", "the FMU process did not start within 0.5 s")


def test_fmu_calls_counted_in_shared_memory_are_progress():
    """A child whose FMU calls advance but which sends nothing is not stalled."""
    receiver, sender = multiprocessing.Pipe(duplex=False)
    calls = multiprocessing.RawValue("Q", 0)
    child = FakeChild(sender, report=False)
    stop = threading.Event()

    def count() -> None:
        while not stop.is_set():
            calls.value += 1
            time.sleep(0.01)

    counter = threading.Thread(target=count, daemon=True)
    counter.start()
    try:
        status, message = watch(
            child, receiver, _Stream(), None, stall_timeout=0.3, hard_limit=1.5, calls=calls
        )
    finally:
        stop.set()
    assert message.startswith("still running 1.5 s after the start")  # not "no progress"


def test_a_bogus_length_header_does_not_block_the_parent():
    receiver, sender = multiprocessing.Pipe(duplex=False)
    child = FakeChild(sender, report=False)
    os.write(sender.fileno(), struct.pack("!i", 1 << 30))  # 1 GiB announced, nothing follows
    status, message = watch(child, receiver, _Stream(), None, stall_timeout=30, hard_limit=30)
    assert child.killed.is_set()
    assert status == "failed"
    assert message == (
        "malformed message on the pipe (1073741824 bytes announced, limit 64 MiB): killed the "
        "FMU process at t = 0 s"
    )


def test_a_scenario_survives_the_pipe():
    """Scenario holds read-only mappings, which pickle refuses unless isolation registers them."""
    scenario = load_scenario(PAPER)
    copy = pickle.loads(pickle.dumps(scenario))
    assert dict(copy.plant.parameters) == dict(scenario.plant.parameters)
    assert copy.content_hash == scenario.content_hash
    assert (copy.reference.amplitude == scenario.reference.amplitude).all()


CLEAN_PROCESS_PROBE = """
import ctypes, sys, threading
from fmu_ctrl.isolation.child import start_method
seen = [start_method()]
stop = threading.Event()
thread = threading.Thread(target=stop.wait)
thread.start()
seen.append(start_method())
stop.set()
thread.join()
seen.append(start_method())
ctypes.CDLL(sys.argv[1])  # an FMU binary mapped into this process
seen.append(start_method())
print(" ".join(seen))
"""


def test_the_child_is_forked_only_from_a_process_without_threads_or_fmu_code(two_link_arm):
    library = next((two_link_arm.folder / "binaries").glob("*/*.so"))
    probe = subprocess.run(
        [sys.executable, "-c", CLEAN_PROCESS_PROBE, str(library)],
        capture_output=True, text=True, check=True, env=cli_env(),
    )  # fmt: skip
    assert probe.stdout.split() == ["fork", "spawn", "fork", "spawn"]


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_a_segfault_keeps_the_rows_whichever_way_the_child_starts(tmp_path, fault_fmu, method):
    scenario = load_scenario(fault_scenario(tmp_path, fault_fmu("segfault")))
    with IsolatedChild(scenario, method=method) as child:
        workdir = Path(child.workdir)
        result = child.run()
    assert result.status == "failed"
    assert result.message.startswith("FMU process killed by signal SIGSEGV at t = 0.9")
    times = result.data["time"]
    assert len(times) > 1 and 0.95 <= times[-1] < 1.0  # every row up to the last good sample
    assert not workdir.exists()


def test_a_child_never_given_the_go_is_removed_and_runs_nothing(tmp_path, fault_fmu):
    """An unusable output folder, found after the child started: status 2, nothing left."""
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    taken = tmp_path / "taken"
    taken.write_text("a file, not a folder")
    scenario = fault_scenario(tmp_path, fault_fmu("none"))
    proc = run_cli(
        "simulate", scenario, "--quiet", "--isolate", "--out", taken, env={"TMPDIR": str(scratch)}
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.endswith("cannot write results there: exists and is not a directory\n")
    assert list(scratch.iterdir()) == []  # the child's folder went with it, nothing extracted


def test_whole_messages_ahead_of_garbage_in_one_read_are_kept():
    """Rows that reached the pipe before a stray 1 GiB header survive it (same read)."""
    from fmu_ctrl.isolation.watchdog import MalformedMessage, read_available

    rows = [[0.01 * k, 1.0] for k in range(3)]
    payloads = [protocol.encode_row(row) for row in rows]
    framed = b"".join(struct.pack("!i", len(p)) + p for p in payloads)
    reader, writer = os.pipe()
    try:
        os.write(writer, framed + bytes([0x40, 0, 0, 0]))
        with pytest.raises(MalformedMessage) as caught:
            read_available(reader, bytearray(), timeout=5.0)
    finally:
        os.close(reader)
        os.close(writer)
    assert caught.value.messages == [protocol.Message("row", row) for row in rows]


def framed(*payloads: bytes) -> bytes:
    """Payloads framed as multiprocessing.connection frames them (a big-endian length first)."""
    return b"".join(struct.pack("!i", len(p)) + p for p in payloads)


def read_garbage(data: bytes):
    """Feed `data` to the parent's reader; return the MalformedMessage it raises."""
    from fmu_ctrl.isolation.watchdog import MalformedMessage, read_available

    reader, writer = os.pipe()
    try:
        os.write(writer, data)
        with pytest.raises(MalformedMessage) as caught:
            read_available(reader, bytearray(), timeout=5.0)
    finally:
        os.close(reader)
        os.close(writer)
    return caught.value


class Planted:
    """Unpickled, this runs code: it records that it ran."""

    ran = False

    def __reduce__(self):
        return (setattr, (Planted, "ran", True))


def test_a_framed_pickle_is_refused_unread():
    row = protocol.encode_row([0.0, 1.0])
    caught = read_garbage(framed(row, pickle.dumps(Planted())))
    assert not Planted.ran
    assert str(caught).startswith("malformed message on the pipe (a message of unknown kind ")
    assert caught.messages == [protocol.Message("row", [0.0, 1.0])]


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (protocol.encode_row([0.0, 1.0, 2.0]), "a row of 3 values after rows of 2"),
        (b"r" + b"\0" * 7, "a row of 7 bytes, not 1 to 100000 float64 values"),
        (b"t" + struct.pack("<d", float("nan")), "a time report that is not one finite number"),
        (b"e" + b'{"input": 1, "text": "x"}', "an error report whose 'input' is not true or false"),
        (b"e" + b"\x80", "an error that is not JSON"),
        (b"x" + b'{"columns": ["time", "q[1]"], "status": "ok"}', "a result without 'message'"),
        (b"x" + b'{"columns": ["time", "a\\nb"]}', "a result whose columns are not a list of "
         "column names"),
        (b"x" + b"[" * 20_000, "a result that is not JSON"),
    ],
)  # fmt: skip
def test_a_message_of_the_wrong_shape_or_type_is_malformed(payload, reason):
    caught = read_garbage(framed(protocol.encode_row([0.0, 1.0]), payload))
    assert str(caught) == f"malformed message on the pipe ({reason})"
    assert len(caught.messages) == 1  # the row before it is kept


def test_a_result_crosses_the_pipe_as_data():
    from fmu_ctrl.fmu.identity import FmuIdentity
    from fmu_ctrl.sim.recording import SimulationResult, rows_to_array

    result = SimulationResult(
        data=rows_to_array([], ["time", "q[1]"]), status=fmu_ctrl_status("diverged"),
        message="|u| exceeded 1", end_time=0.5, solver_stats={"steps": 3}, wall_time=0.1,
        fmu=FmuIdentity("a.fmu", "A", "{g}", "ab", "ModelExchange"),
        bounds={"K_bound": None, "fraction_of_steps": {"u": 0.5}}, warnings=("w",),
    )  # fmt: skip
    message = protocol.decode(protocol.encode_result(result), row_width=2)
    fields = dict(message.value)
    assert fields.pop("columns") == ["time", "q[1]"]
    assert SimulationResult(data=result.data, **fields) == result


def fmu_ctrl_status(name: str):
    from fmu_ctrl.sim.status import RunStatus

    return RunStatus(name)
