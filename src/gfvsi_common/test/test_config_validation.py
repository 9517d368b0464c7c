"""The one validation path of every YAML file: all problems at once, each with file:line and key; strict numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import pytest
from pydantic import Field

from gfvsi_common.config import ConfigModel, FromList, ParameterError, load_model, number, validate


class Section(ConfigModel):
    """A nested mapping."""

    gain: float = Field(gt=0.0)
    order: int = 1


class Schema(ConfigModel):
    """A small file: a number with a unit suffix, a flag, a pair, a section."""

    l_f: float = Field(alias="l_f_h", gt=0.0)
    r_f: float = Field(1.0, alias="r_f_ohm")
    enabled: bool = True
    span: Annotated[tuple[float, float], FromList] = (0.0, 1.0)
    section: Section


class Error(ParameterError):
    """A package's own error type."""


GOOD = """l_f_h: 2.0e-3
r_f_ohm: 0.1
section:
  gain: 3.0
"""


def write(tmp_path: Path, text: str) -> Path:
    file = tmp_path / "file.yaml"
    file.write_text(text)
    return file


def test_every_problem_is_reported_at_once_with_file_line_and_key(tmp_path: Path) -> None:
    file = write(tmp_path, "l_f_h: fast\nr_f_ohm: .inf\nsection:\n  gain: 3.0\n  gian: 1.0\n")
    with pytest.raises(Error) as error:
        load_model(file, Schema, "test file", Error)
    assert error.value.problems == (
        f"{file}:1: l_f_h: must be a number, got 'fast'",
        f"{file}:2: r_f_ohm: must be a finite number, got inf",
        f"{file}:5: section.gian: unknown key 'gian' (known: gain, order)",
    )
    assert str(error.value) == "\n".join(error.value.problems)
    assert isinstance(error.value, ValueError)


def test_an_integer_is_accepted_where_a_float_is_expected(tmp_path: Path) -> None:
    loaded = load_model(write(tmp_path, GOOD.replace("r_f_ohm: 0.1", "r_f_ohm: 1").replace("3.0", "3")),
                        Schema, "test file")
    assert loaded.r_f == 1.0 and isinstance(loaded.r_f, float)
    assert loaded.section.gain == 3.0 and isinstance(loaded.section.gain, float)
    assert loaded.span == (0.0, 1.0)
    assert number(2, "x") == 2.0 and isinstance(number(2, "x"), float)


@pytest.mark.parametrize(("old", "new", "line", "message"), [
    ("r_f_ohm: 0.1", "r_f_ohm: true", 2, "r_f_ohm: must be a number, got True"),
    ("r_f_ohm: 0.1", "r_f_ohm: '0.1'", 2, "r_f_ohm: must be a number, got '0.1'"),
    ("r_f_ohm: 0.1", "enabled: 1", 2, "enabled: must be true or false, got 1"),
    ("r_f_ohm: 0.1", "span: [0.0, .nan]", 2, "span[1]: must be a finite number, got nan"),
    ("  gain: 3.0", "  gain: 3.0\n  order: 1.0", 5, "section.order: must be an integer, got 1.0"),
    ("  gain: 3.0", "  gain: 0", 4, "section.gain: must be > 0, got 0"),
    ("section:\n  gain: 3.0\n", "", 1, "section: missing key"),
])
def test_a_bad_value_is_refused_naming_line_and_key(tmp_path: Path, old: str, new: str, line: int,
                                                    message: str) -> None:
    assert old in GOOD
    file = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(ParameterError) as error:
        load_model(file, Schema, "test file")
    assert error.value.problems == (f"{file}:{line}: {message}",)


def test_a_bool_is_not_a_number() -> None:
    with pytest.raises(ParameterError, match="value: must be a number, got True"):
        number(True, "value")
    with pytest.raises(ParameterError, match="must be a finite number"):
        number(float("inf"), "value")


def test_file_level_problems_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(Error, match=r"cannot read the test file .*; check the path"):
        load_model(tmp_path / "absent.yaml", Schema, "test file", Error)
    with pytest.raises(Error, match="not valid YAML"):
        load_model(write(tmp_path, "l_f_h: [1.0\n"), Schema, "test file", Error)
    with pytest.raises(Error, match="expected a mapping with the keys l_f_h, r_f_ohm, enabled, span, section, got"):
        load_model(write(tmp_path, "- 1.0\n"), Schema, "test file", Error)


def test_python_callers_may_use_attribute_names_files_may_not() -> None:
    assert validate({"l_f": 1.0, "section": {"gain": 1.0}}, Schema, "code", by_name=True).l_f == 1.0
    with pytest.raises(ParameterError, match="code: l_f: unknown key 'l_f' "):
        validate({"l_f": 1.0, "section": {"gain": 1.0}}, Schema, "code")
    assert Schema(l_f=1.0, section=Section(gain=1.0)).r_f == 1.0


class Complete(ConfigModel):
    """Defaults for code, but a file must say every value."""

    complete_in_file = True

    gain: float = 1.0
    section: Section = Section(gain=2.0)


def test_a_complete_file_model_names_every_absent_key_with_the_rest() -> None:
    with pytest.raises(ParameterError) as error:
        validate({"section": {"order": "2"}}, Complete, "file.yaml")
    assert error.value.problems == ("file.yaml: gain: missing key", "file.yaml: section.gain: missing key",
                                    "file.yaml: section.order: must be an integer, got '2'")
    assert Complete().gain == 1.0
