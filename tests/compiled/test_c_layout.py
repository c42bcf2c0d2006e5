"""Every ctypes mirror of a C struct, every position of the C terms array and every number
shared with C are checked against the C headers by the compiler (fmu_ctrl/compiled/layout.py),
whenever the library is handed out."""

import ctypes
import importlib
import inspect
import pkgutil

import pytest

import fmu_ctrl
from fmu_ctrl.builtin.c_sources import controller_sources
from fmu_ctrl.compiled import controller, layout, mirrors
from fmu_ctrl.compiled.layout import check_layout, constant_checks, term_offsets, terms_checks
from fmu_ctrl.controllers import jacobian, nussbaum
from fmu_ctrl.exceptions import BuildError

#: Modules whose ctypes Structures are not mirrors of the controller's C (fmpy's, the plant's).
ELSEWHERE = ("fmu_ctrl.fmu.", "fmu_ctrl.builtin.", "fmu_ctrl.isolation.", "fmu_ctrl.process.")


def test_every_ctypes_mirror_of_the_controller_is_checked():
    checked = {mirror for mirror, _ in mirrors.MIRRORS}
    for info in pkgutil.walk_packages(fmu_ctrl.__path__, "fmu_ctrl."):
        if info.name.startswith(ELSEWHERE) or info.ispkg or info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, value in vars(module).items():
            mirror = inspect.isclass(value) and issubclass(value, ctypes.Structure)
            if mirror and value.__module__ == module.__name__:
                assert value in checked, f"{module.__name__}.{name} is not layout-checked"


def test_the_mirrors_terms_and_numbers_match_the_c_headers(tmp_path):
    mirrors.check_mirrors(controller_sources().src, tmp_path)
    assert len(list(tmp_path.glob("layout-*.ok"))) == 1  # checked now, not a stale marker


def test_handing_out_the_library_checks_the_mirrors(monkeypatch):
    checked = []
    monkeypatch.setattr(controller, "check_mirrors", lambda src, cache: checked.append(cache))
    monkeypatch.setattr(controller, "_CHECKED", {})  # checked once per process otherwise
    path = controller.library_path()
    assert checked == [path.parent]


def test_a_moved_term_fails_the_check(tmp_path, monkeypatch):
    terms = list(layout.NPID_TERMS)
    terms[3], terms[4] = terms[4], terms[3]  # e_dot and Psi swapped: same size
    monkeypatch.setattr(layout, "NPID_TERMS", tuple(terms))
    assert term_offsets(2)["Psi[1]"] == 6
    with pytest.raises(BuildError, match=r"NPID_T_PSI\(1\)"):
        check_layout((), "npid_sampler.h", controller_sources().src, tmp_path, terms_checks())


def test_a_renumbered_nussbaum_function_fails_the_check(tmp_path):
    wrong = dict(mirrors.C_CONSTANTS, NPID_EXP_COS=3)
    with pytest.raises(BuildError, match="NPID_EXP_COS: 3 in Python"):
        check_layout((), "npid_sampler.h", controller_sources().src, tmp_path,
                     constant_checks(wrong))  # fmt: skip


def test_a_field_added_in_python_only_fails_the_check(tmp_path):
    class Longer(ctypes.Structure):
        _fields_ = [*mirrors.NpidLoop._fields_, ("extra", ctypes.c_int)]

    with pytest.raises(BuildError, match="NpidLoop: .* bytes in Python"):
        check_layout([(Longer, "NpidLoop")], "npid_loop.h", controller_sources().src, tmp_path)


def test_one_registry_entry_gives_a_nussbaum_function_everything():
    registry = nussbaum.NUSSBAUM_REGISTRY
    assert list(nussbaum.NUSSBAUM_FUNCTIONS) == list(registry)
    for name, entry in registry.items():
        assert nussbaum.NUSSBAUM_FUNCTIONS[name] is entry.function
        assert nussbaum.scalar_nussbaum(entry.function) is entry.scalar
        assert jacobian.nussbaum_slope(entry.function) is entry.slope
        assert mirrors.C_CONSTANTS[entry.c_name] == mirrors.NUSSBAUM_NUMBERS[name]
    assert sorted(mirrors.NUSSBAUM_NUMBERS.values()) == list(range(1, len(registry) + 1))
