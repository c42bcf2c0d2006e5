"""Every ctypes mirror of a C struct, every position of the C terms array and every number
shared with C are checked against the C headers by the compiler (fmu_ctrl/compiled/layout.py)."""

import ctypes
import inspect

import pytest

from fmu_ctrl.builtin.c_sources import controller_sources
from fmu_ctrl.compiled import controller, deployment, layout, loop, switching
from fmu_ctrl.compiled.layout import check_layout, constant_checks, term_offsets, terms_checks
from fmu_ctrl.controllers import jacobian, nussbaum
from fmu_ctrl.exceptions import BuildError
from fmu_ctrl.sim import continuous_compiled

#: Each module with mirrors, the header its check includes, and its checked mirrors.
CHECKED = [
    (controller, "npid_sampler.h", controller.MIRRORS),
    (switching, "ssw_sampler.h", switching.MIRRORS),
    (loop, "npid_loop.h", loop.MIRRORS),
    (continuous_compiled, "npid_law.h", continuous_compiled.MIRRORS),
]


def test_every_ctypes_mirror_is_checked():
    checked = {mirror for _, _, mirrors in CHECKED for mirror, _ in mirrors}
    for module in (controller, deployment, switching, loop, continuous_compiled):
        for name, value in vars(module).items():
            mirror = inspect.isclass(value) and issubclass(value, ctypes.Structure)
            if mirror and value.__module__ == module.__name__:
                assert value in checked, f"{module.__name__}.{name} is not layout-checked"


@pytest.mark.parametrize(("module", "header", "mirrors"), CHECKED, ids=lambda v: str(v)[:20])
def test_mirrors_match_their_c_headers(tmp_path, module, header, mirrors):
    check_layout(mirrors, header, controller_sources().src, tmp_path)
    assert len(list(tmp_path.glob("layout-*.ok"))) == 1  # checked now, not a stale marker


def test_the_terms_positions_and_the_c_constants_match_c(tmp_path):
    extra = [*terms_checks(), *constant_checks(controller.C_CONSTANTS)]
    check_layout(controller.MIRRORS, "npid_sampler.h", controller_sources().src, tmp_path, extra)


def test_a_moved_term_fails_the_check(tmp_path, monkeypatch):
    terms = list(layout.NPID_TERMS)
    terms[3], terms[4] = terms[4], terms[3]  # e_dot and Psi swapped: same size
    monkeypatch.setattr(layout, "NPID_TERMS", tuple(terms))
    assert term_offsets(2)["Psi[1]"] == 6
    with pytest.raises(BuildError, match=r"NPID_T_PSI\(1\)"):
        check_layout((), "npid_sampler.h", controller_sources().src, tmp_path, terms_checks())


def test_a_renumbered_nussbaum_function_fails_the_check(tmp_path):
    wrong = dict(controller.C_CONSTANTS, NPID_EXP_COS=3)
    with pytest.raises(BuildError, match="NPID_EXP_COS: 3 in Python"):
        check_layout((), "npid_sampler.h", controller_sources().src, tmp_path,
                     constant_checks(wrong))  # fmt: skip


def test_one_registry_entry_gives_a_nussbaum_function_everything():
    registry = nussbaum.NUSSBAUM_REGISTRY
    assert list(nussbaum.NUSSBAUM_FUNCTIONS) == list(registry)
    for name, entry in registry.items():
        assert nussbaum.NUSSBAUM_FUNCTIONS[name] is entry.function
        assert nussbaum.scalar_nussbaum(entry.function) is entry.scalar
        assert jacobian.nussbaum_slope(entry.function) is entry.slope
        assert controller.C_CONSTANTS[entry.c_name] == controller.NUSSBAUM_NUMBERS[name]
    assert sorted(controller.NUSSBAUM_NUMBERS.values()) == list(range(1, len(registry) + 1))
