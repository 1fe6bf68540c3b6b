"""Array types (fmus/array_types.py): the type's attributes reach every element, lines stay put."""

from __future__ import annotations

import pytest

from fmus import ModelError
from fmus.array_types import mark_array_types
from fmus.frontend import analyse
from fmus.source import load
from tests.fmus.language.cases import HERE


def _variables(model: str) -> dict:
    return {v.name: v for v in analyse(load([HERE / "ch04_declarations.mo"]), model).flat.variables}


def test_type_modifiers_reach_every_element_below_the_components_own():
    v = _variables("Ch04.ArrayTypeModifier")
    assert [v[f"p[{k}]"].unit for k in (1, 2, 3)] == ["m"] * 3  # each unit of Pos3's base Vec3 modifier
    assert [v[f"x[{k}]"].start.value for k in (1, 2, 3)] == [1, 2, 4]  # Start3's start
    assert [v[f"z[{k}]"].start.value for k in (1, 2, 3)] == [3, 2, 1]  # the component's own start wins
    assert all(v[f"z[{k}]"].fixed for k in (1, 2, 3))  # Start3's each fixed kept beside it


def test_component_sizes_come_first():
    v = _variables("Ch04.ArrayTypeOwnDims")
    assert {n for n in v if n.startswith("r[")} == {f"r[{i}, {j}]" for i in (1, 2) for j in (1, 2, 3)}
    assert [v[f"s[{i}, 3]"].start.value for i in (1, 2)] == [4, 4]  # Start3's start repeated over s[2]


def test_marker_keeps_lines_and_modifications():
    text = 'type A = Real[2,\n  3](each unit = "m");\ntype B = Vec[:];\ntype C = Real[3]();\n'
    marked = mark_array_types(text, text)
    assert marked.count("\n") == text.count("\n")
    assert marked.splitlines()[0] == 'type A = Real(__fmus_dims = {2,   3}'
    assert marked.splitlines()[1] == ', each unit = "m");'
    assert 'type B = Vec(__fmus_dims = {":"});' in marked and "type C = Real(__fmus_dims = {3});" in marked


def test_refused_only_where_used(tmp_path):
    path = tmp_path / "m.mo"
    path.write_text("package P\n  model Bad\n    replaceable type V = Real[2];\n    V v = {1, time};\n  end Bad;\n"
                    "  model Good\n    type V = Real[2];\n    V v = {1, time};\n  end Good;\nend P;\n")
    assert "v[2]" in {v.name for v in analyse(load([path]), "P.Good").flat.variables}
    with pytest.raises(ModelError) as refused:
        analyse(load([path]), "P.Bad")
    assert (refused.value.line, "replaceable array type" in refused.value.message) == (4, True)
