"""The foundation (brittle/): atomic output keeps the old file on failure and gets a plain
file's permissions; numbers are refused when they are booleans or strings."""
import stat

import pytest

from brittle import checks
from brittle.atomic import atomic_path, write_json


def test_atomic_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out" / "r.json"
    write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text('{"a": ')  # half a file, then the run dies
            raise RuntimeError("interrupted")
    assert target.read_text() == '{\n  "a": 1\n}\n'
    assert [p.name for p in target.parent.iterdir()] == ["r.json"]


def test_atomic_write_gets_the_permissions_of_a_plain_file(tmp_path):
    (tmp_path / "plain.txt").write_text("x")
    write_json(tmp_path / "r.json", {})
    mode = [stat.S_IMODE((tmp_path / f).stat().st_mode) for f in ("plain.txt", "r.json")]
    assert mode[1] == mode[0]  # not mkstemp's 0600


@pytest.mark.parametrize("value", [True, "3", b"3"])
def test_booleans_and_strings_are_not_numbers(value):
    with pytest.raises(checks.InputError, match=r"x=.* is not a number"):
        checks.positive("x", value)


def test_json_written_is_valid_json_with_null_for_what_could_not_be_measured(tmp_path):
    import json
    import math

    write_json(tmp_path / "r.json", {"E": math.nan, "rows": [1.0, math.inf, {"nu": -math.inf}], "ok": 2.5})
    assert json.loads((tmp_path / "r.json").read_text(), parse_constant=lambda c: pytest.fail(c)) == {
        "E": None, "rows": [1.0, None, {"nu": None}], "ok": 2.5}


def test_duplicates_are_named():
    assert checks.distinct("radii", [1.0, 2.0]) == [1.0, 2.0]
    with pytest.raises(checks.InputError, match=r"radii=\[1.0, 2.0, 1.0\]: 1.0 is given twice"):
        checks.distinct("radii", [1.0, 2.0, 1.0])
