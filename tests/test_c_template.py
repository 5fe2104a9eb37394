"""The C templates of the exports: the filling is strict, and every template ships with the package."""

from importlib import resources

import pytest

from mprc.deploy.c_template import fill, template

#: the templates without a placeholder
FIXED_C = {
    "ticks_set_angle.c.in",
    "target_host_io.c.in",
    "target_insn_plugin.c.in",
    "target_semihost.c.in",
    "target_semihost.h.in",
    "target_set_angle.c.in",
}
TEMPLATES = (
    "design.h.in",
    "resonator_row.h.in",
    "rc_row.h.in",
    "main.c.in",
    "testbench.h.in",
    "testbench.c.in",
    "ticks.c.in",
    "ticks_angle_state.c.in",
    "ticks_set_angle.c.in",
    "ticks_inputs.c.in",
    "ticks_input_table.c.in",
    "verdict_macros.h.in",
    "target_Makefile.in",
    "target_CMakeLists.txt.in",
    "target_toolchain.cmake.in",
    "target_host_io.c.in",
    "target_insn_plugin.c.in",
    "target_link.ld.in",
    "target_replay.c.in",
    "target_replay_inputs.h.in",
    "target_semihost.c.in",
    "target_semihost.h.in",
    "target_set_angle.c.in",
    "target_startup.c.in",
    "fmu_model.h.in",
    "fmu_model_body.h.in",
)


def test_inline_and_block_placeholders_are_replaced_once():
    text = "a @X@ b\n@ROWS@\n@NONE@\nend @X@\n"
    out = fill(text, X="@ROWS@", ROWS=["  1", "  2"], NONE=[])
    # a value's own text is not scanned again; an empty block removes its line
    assert out == "a @ROWS@ b\n  1\n  2\nend @ROWS@\n"


@pytest.mark.parametrize(
    "values, error",
    [
        ({"X": "1"}, KeyError),  # @ROWS@ has no value
        ({"X": "1", "ROWS": [], "Y": "2"}, ValueError),  # Y has no placeholder
        ({"X": "1", "ROWS": "a line"}, ValueError),  # a block takes a list
        ({"X": ["1"], "ROWS": []}, ValueError),  # an inline placeholder takes a str
    ],
)
def test_a_template_and_its_values_must_match(values, error):
    with pytest.raises(error):
        fill("x = @X@;\n@ROWS@\n", **values)


def test_the_templates_are_installed_package_data():
    folder = resources.files("mprc.deploy") / "templates"
    assert sorted(p.name for p in folder.iterdir() if p.name.endswith(".in")) == sorted(TEMPLATES)
    for name in TEMPLATES:  # FIXED_C: C put in or left out as a whole, or copied as it is
        assert ("@" in template(name)) != (name in FIXED_C) and template(name).endswith("\n"), name
