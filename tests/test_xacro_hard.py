"""The xacro sandbox, second round (issue 23): the bound bypasses and false positives a red
team found, one test each, each writing its own small file.

Bounds: containers counted by their contents whatever they are (a ``load_yaml`` dictionary
with a key ``root``), bytes like str, the ``%(key)`` format widths, integers inside
containers and from YAML, a FIFO never opened, glob matches checked each, the message
functions not callable, errors one short line. Real files: a few read-only methods and
comprehensions expand exactly as plain xacro expands them, the escapes still refused.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest
from test_xacro_safety import NS, _pkg, _plain_and_safe, _refused, _robot

from excavator_pin.errors import ExcavatorModelError, XacroRefusedError
from excavator_pin.model import xacro_bounds
from excavator_pin.model.xacro_bounds import MAX_TEXT, format_check, measure
from excavator_pin.model.xacro_in import expand


def _yaml(pkg: Path, text: str, name: str = "y.yaml") -> str:
    (pkg / name).write_text(text)
    return f'<xacro:property name="y" value="${{xacro.load_yaml(\'{name}\')}}"/>'


def _link(pkg: Path, expr: str, pre: str = "") -> Path:
    return _robot(pkg, pre + f'<link name="${{{expr}}}"/>')


# -- 1. containers counted by their contents, by type -------------------------------------------


def test_a_dictionary_with_a_key_root_is_counted_by_its_contents(tmp_path):
    import xacro

    assert measure(xacro.YamlDictWrapper(root=0, v="x" * (MAX_TEXT + 1)))[0] > MAX_TEXT
    pkg = _pkg(tmp_path)
    expr = "len([xacro.dotify(dict(root=0, v='x'*40000))]*90000)"
    _refused(_link(pkg, expr), "size")


def _anchored(depth: int, key: str = "l") -> str:
    lines = [f"{key}0: &{key}0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]"]
    for k in range(1, depth + 1):
        lines.append(f"{key}{k}: &{key}{k} [" + ", ".join([f"*{key}{k - 1}"] * 10) + "]")
    return "\n".join(lines)


def test_anchored_yaml_lists_under_a_key_root_are_refused(tmp_path):
    pkg = _pkg(tmp_path)
    pre = _yaml(pkg, _anchored(8) + "\nroot: 1\n")
    _refused(_link(pkg, "y.l8", pre), "size")
    _refused(_link(pkg, "len(python.str(y.l8))", pre), "size")


def test_comparing_large_nested_containers_is_refused_before_comparing():
    """A value past the bounds is refused where it is made; should one get through, a
    comparison measures its operands first (nested, shared lists compare for minutes)."""
    import time

    import xacro

    from excavator_pin.model.xacro_bounds import Budget
    from excavator_pin.model.xacro_eval import calls_of, evaluate

    def nested(depth):
        v = [0] * 10
        for _ in range(depth):
            v = [v] * 10
        return xacro.YamlDictWrapper(root=0, a=v)

    table = xacro.Table(xacro._global_symbols)
    table["p"], table["q"] = nested(8), nested(8)
    start = time.monotonic()
    with pytest.raises(XacroRefusedError, match="characters"):
        evaluate("p == q", table, Budget("e", calls_of(xacro._global_symbols)))
    assert time.monotonic() - start < 2


# -- 2. bytes like str --------------------------------------------------------------------------


def test_bytes_from_yaml_are_bounded_like_str(tmp_path):
    pkg = _pkg(tmp_path)
    # b"x" and b"%(a)2000000000d"
    pre = _yaml(pkg, "b: !!binary eA==\nf: !!binary JShhKTIwMDAwMDAwMDBk\n")
    _refused(_link(pkg, "len(y.b * 5000000000)", pre), "size")
    _refused(_link(pkg, "len(y.b * 2000000)", pre), "size")
    _refused(_link(pkg, "len(y.f % python.dict(a=1))", pre), "size")
    assert 'name="2"' in expand(_link(pkg, "len(y.b + y.b)", pre))
    assert measure(b"x" * (MAX_TEXT + 1))[0] > MAX_TEXT


# -- 3. %-format widths in every spec -----------------------------------------------------------


@pytest.mark.parametrize(
    "expr",
    [
        "'%(a)02000000000d' % dict(a=1)",
        "'%(a).2000000000f' % dict(a=1.0)",
        "'%(a)*d' % dict(a=1)",
        "'%(a(b))2000000000d' % python.dict([('a(b)', 1)])",
        "'%s %.2000000000f' % ('x', 1.0)",
    ],
)
def test_format_widths_are_checked_in_every_spec(tmp_path, expr):
    _refused(_link(_pkg(tmp_path), expr), "size")


def test_ordinary_formats_still_format():
    assert format_check("%(a)5.2f %%d %-3s %(b)s") is None
    assert format_check(b"%2000d") is not None


# -- 4. integers inside containers, from YAML, from int(str, base) --------------------------------


@pytest.mark.parametrize(
    "expr",
    [
        "python.list(python.map(python.int, ['f'*999990], [16]))",
        "python.list(python.map(python.int, ['f'*300], [16]))",
        "int('f'*500, 16)",
        "python.list(python.map(python.divmod, python.map(python.int, ['f'*400000], [16]), [7]))",
        "python.list(python.map(python.map, [python.int], [['1']]))",
        "float('1'*500)",
    ],
)
def test_integers_past_the_limit_are_refused_inside_containers_too(tmp_path, expr):
    err = _refused(_link(_pkg(tmp_path), expr))
    assert err.kind in ("number", "size", "expression"), err


@pytest.mark.parametrize(
    "expr", ["y.a // y.a", "y.a % 7", "python.divmod(y.a, 7)", "math.gcd(y.a, 3)", "[y.a][0] + 1"]
)
def test_a_huge_integer_from_yaml_is_refused_before_it_is_used(tmp_path, expr):
    pkg = _pkg(tmp_path)
    pre = _yaml(pkg, "a: 0x" + "f" * 20_000 + "\n")
    _refused(_link(pkg, expr, pre), "number")


def test_integers_within_the_limit_still_work(tmp_path):
    pkg = _pkg(tmp_path)
    expr = "python.list(python.map(python.int, ['ff', '10'], [16, 2])) + [python.divmod(9, 4)]"
    assert "[255, 2, (2, 1)]" in expand(_link(pkg, expr))


# -- 5. only regular files are read -------------------------------------------------------------


def _fifo(path: Path) -> threading.Thread:
    """A FIFO at ``path``, and a writer that frees a reader after all (so a regression fails
    instead of hanging); released by opening it for reading without blocking."""
    os.mkfifo(path)
    writer = threading.Thread(target=lambda: open(path, "w").close(), daemon=True)
    writer.start()
    return writer


def _release(path: Path, writer: threading.Thread) -> None:
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    writer.join(5)
    os.close(fd)


def test_a_fifo_is_neither_included_nor_read_by_load_yaml(tmp_path):
    pkg = _pkg(tmp_path)
    for name, body, what in (
        ("f.xacro", '<xacro:include filename="f.xacro"/>', "include"),
        ("f.yaml", "<link name=\"${xacro.load_yaml('f.yaml')}\"/>", "load_yaml"),
    ):
        writer = _fifo(pkg / name)
        try:
            err = _refused(_robot(pkg, body), "path", "is not a regular file")
            assert what in str(err)
        finally:
            _release(pkg / name, writer)


# -- 6. the message functions are not callable --------------------------------------------------


@pytest.mark.parametrize("name", ["message", "warning", "error", "print_location"])
def test_the_message_functions_are_not_callable(tmp_path, capfd, name):
    macro = f'<xacro:macro name="m" params=""><link name="${{xacro.{name}(\'error: x\')}}"/>'
    macro += "</xacro:macro>" + "<xacro:m/>" * 2000
    _refused(_robot(_pkg(tmp_path), macro), "expression", f"calling '{name}'")
    assert "error: x" not in capfd.readouterr().err


def test_fatal_is_one_short_line(tmp_path):
    with pytest.raises(ExcavatorModelError) as info:
        expand(_link(_pkg(tmp_path), "xacro.fatal('x' * 9000)"))
    assert len(str(info.value)) < len(str(tmp_path)) + 400 and "\n" not in str(info.value)


# -- 7. globs and long errors -------------------------------------------------------------------


def test_a_glob_past_the_package_names_no_outside_file(tmp_path):
    pkg = _pkg(tmp_path)
    (pkg / "m1").mkdir()
    out = tmp_path / "outside"
    out.mkdir()
    (out / ".secret_name.xacro").write_text(f'<robot {NS}><link name="SECRET"/></robot>')
    err = _refused(_robot(pkg, '<xacro:include filename="m*/../../outside/.*"/>'), "path")
    assert "secret_name" not in str(err) and "'..'" in str(err)
    (pkg / "lnk").symlink_to(out)  # a match through a link out of the package
    err = _refused(_robot(pkg, '<xacro:include filename="l*/.s*"/>'), "path", "outside")
    assert "secret_name" not in str(err)


def test_a_glob_inside_the_package_still_includes(tmp_path):
    pkg = _pkg(tmp_path)
    (pkg / "parts").mkdir()
    (pkg / "parts" / "p.xacro").write_text(f'<robot {NS}><link name="globbed"/></robot>')
    assert '<link name="globbed"/>' in expand(_robot(pkg, '<xacro:include filename="p*/*"/>'))


@pytest.mark.parametrize("kind", ["long_expression", "recursion"])
def test_long_errors_are_one_short_line(tmp_path, kind):
    pkg = _pkg(tmp_path)
    if kind == "long_expression":
        path = _link(pkg, "a" * 9000)
    else:
        props = "".join(f'<xacro:property name="p{k}" value="${{p{k + 1}}}"/>' for k in range(3000))
        path = _link(pkg, "p0", props + '<xacro:property name="p3000" value="1"/>')
    with pytest.raises(ExcavatorModelError) as info:
        expand(path)
    text = str(info.value)
    assert "\n" not in text and len(text) <= len(str(path)) + 340, len(text)


# -- 8. real files: a few methods and comprehensions, as plain xacro -------------------------------

REAL = f"""<?xml version="1.0"?>
<robot name="real" {NS}>
  <xacro:property name="cfg" value="${{xacro.load_yaml('cfg.yaml')}}"/>
  <xacro:property name="v" value="0.1 0.2,0.3"/>
  <xacro:property name="s" value="shovel"/>
  <link name="get_${{cfg.get('mass', 1.0)}}_${{cfg.get('nope', 1.0)}}_${{len(cfg.keys())}}"
    keys="${{python.sorted(cfg.keys())}}" values="${{python.list(cfg.values())}}"
    items="${{python.sorted(cfg.items())[0]}}" d="${{dict(a=1).get('a')}}"/>
  <link name="str_${{' A-b '.strip().lower()}}_${{'ab'.upper()}}_${{'a,b'.split(',')}}"
    r="${{'a.b'.replace('.', '_')}}" w="${{'ab'.startswith('a')}}_${{'ab'.endswith('c')}}"
    j="${{'_'.join(['x', 'y'])}}_${{'-'.join(str(i) for i in range(3))}}"
    l="${{[3, 4, 4].index(4)}}_${{(1, 1, 2).count(1)}}_${{cfg.list.index(2)}}"/>
  <link name="comp_${{[float(s) for s in xacro.tokenize(v)]}}"
    gen="${{python.sum(x * x for x in range(4) if x)}}" shadow="${{[s for s in [1]]}}_${{s}}"
    nested="${{[(i, j) for i in range(2) for j in range(i, 2)]}}"
    types="${{python.isinstance(cfg.mass, (python.int, python.float))}}"
    ints="${{python.list(python.map(python.int, ['1', '2']))}}"
    key="${{python.sorted(['10', '2'], key=python.int)}}"
    unpack="${{[k + str(n) for k, n in python.sorted(cfg.items()) if k != 'list']}}"/>
</robot>
"""


def test_methods_and_comprehensions_expand_as_plain_xacro_expands_them(tmp_path):
    pkg = _pkg(tmp_path)
    (pkg / "cfg.yaml").write_text("mass: 2.5\nlength: 3\nlist: [1, 2, 3]\n")
    path = pkg / "real.urdf.xacro"
    path.write_text(REAL)
    plain, safe = _plain_and_safe(path, pkg)
    assert safe == plain
    for value in ("get_2.5_1.0_3", "str_a-b_AB_['a', 'b']", "[0.1, 0.2, 0.3]", 'gen="14"'):
        assert value in safe, value
    assert 'shadow="[1]_shovel"' in safe


def test_a_comprehension_is_bounded(tmp_path, monkeypatch):
    pkg = _pkg(tmp_path)
    _refused(_link(pkg, "len(['x' * 100000 for i in python.range(100)])"), "size")
    monkeypatch.setattr(xacro_bounds, "MAX_ITEMS", 1000)
    monkeypatch.setattr("excavator_pin.model.xacro_methods.MAX_ITEMS", 1000)
    _refused(_link(pkg, "len([1 for i in python.range(40) for j in python.range(40)])"), "size")
    assert 'name="900"' in expand(
        _link(pkg, "len([1 for i in python.range(30) for j in 'x' * 30])")
    )


def test_set_and_dict_comprehensions_evaluate_as_python_does():
    """(xacro's lexer ends ``${…}`` at the first ``}``: these reach it through YAML units or
    $(eval); here straight to the evaluator.)"""
    import xacro

    from excavator_pin.model.xacro_bounds import Budget
    from excavator_pin.model.xacro_eval import calls_of, evaluate

    table = xacro.Table(xacro._global_symbols)
    table["s"] = "shadowed"
    for expr in (
        "{x % 3 for x in python.range(7)}",
        "{k: i for i, k in python.enumerate('abc') if k != 'b'}",
        "[s for s in 'ab']",
        "python.sorted((k, v) for k, v in python.zip('ab', [1, 2]))",
    ):
        budget = Budget("e", calls_of(xacro._global_symbols))
        assert evaluate(expr, table, budget) == eval(
            expr, {"python": xacro._global_symbols["python"]}, {"s": 1}
        ), expr


@pytest.mark.parametrize(
    "expr",
    ["a // a", "a % 7", "-a", "a == a", "python.divmod(a, 7)", "math.gcd(a, 3)", "[a][0] * 1"],
)
def test_an_integer_past_the_limit_is_refused_before_any_operation(expr):
    """(One from YAML is refused as load_yaml returns it; should one get through, every
    operand is checked first.)"""
    import xacro

    from excavator_pin.model.xacro_bounds import Budget
    from excavator_pin.model.xacro_eval import calls_of, evaluate

    table = xacro.Table(xacro._global_symbols)
    table["a"] = 1 << 4_000_000
    with pytest.raises(XacroRefusedError, match="larger than 10\\*\\*100"):
        evaluate(expr, table, Budget("e", calls_of(xacro._global_symbols)))


def test_the_docs_state_the_methods_and_the_message_rule():
    from conftest import REPO

    from excavator_pin.model import xacro_methods

    text = (REPO / "docs" / "guide" / "bring_your_model.md").read_text(encoding="utf-8")
    text = " ".join(text.split())
    for names in ("STR_METHODS", "SEQUENCE_METHODS", "DICT_METHODS", "NAMESPACE_METHODS"):
        assert " ".join(getattr(xacro_methods, names)) in text, names
    for rule in ("`print_location` are not callable", "comprehensions", "regular file", "300"):
        assert rule in text, rule


def test_nested_maps_are_checked_at_each_level(tmp_path):
    """``map(repr, map(repr, …))`` doubles a string of backslashes at each level; a lazy map
    would reach gigabytes before the result is measured. Each map is evaluated at once."""
    inner = "['\\\\' * 1000]"
    for _ in range(25):
        inner = f"python.map(python.repr, {inner})"
    _refused(_link(_pkg(tmp_path), f"python.list(python.map(python.len, {inner}))"), "size")


# -- keys of one hash (found while fixing the above) --------------------------------------------

_ONE_HASH = "[i * (2**61 - 1) for i in python.range(2000)]"


@pytest.mark.parametrize(
    "expr",
    [
        f"python.len(python.set({_ONE_HASH}))",
        f"python.len(python.dict(python.zip({_ONE_HASH}, python.range(2000))))",
        f"python.len(xacro.dotify(python.zip({_ONE_HASH}, python.range(2000))))",
        f"python.len([k for k in python.frozenset({_ONE_HASH})])",
    ],
)
def test_a_set_or_dict_of_many_keys_of_one_hash_is_refused(tmp_path, expr):
    """(``set`` of 100,000 such keys takes minutes; 2,000 show the check.)"""
    _refused(_link(_pkg(tmp_path), expr), "expression", "one hash")


def test_a_yaml_mapping_of_many_keys_of_one_hash_is_refused(tmp_path):
    pkg = _pkg(tmp_path)
    text = "".join(f"{i * (2**61 - 1)}: 0\n" for i in range(2000))
    _refused(_link(pkg, "python.len(y)", _yaml(pkg, text)), "size", "one hash")
    text = "".join(f"{i}: 0\n" for i in range(2000)) + "list: [1, 1, 1]\n"
    assert 'name="2001"' in expand(_link(pkg, "python.len(y)", _yaml(pkg, text, "ok.yaml")))
    assert 'name="3"' in expand(_link(pkg, "python.len(python.set([1] * 5000 + [2, 3]))"))


def test_yaml_parsing_runs_on_the_expansion_clock_and_the_hooks_go_afterwards(tmp_path):
    """PyYAML takes tens of seconds over a 4 MB file: each node it composes checks the clock."""
    import xacro
    import yaml

    from excavator_pin.model.xacro_in import _patched

    path = _link(_pkg(tmp_path), "1")
    with _patched(xacro, str, [path.parent], path) as budget:
        assert yaml.safe_load("a: [1, 2]") == {"a": [1, 2]}
        budget.deadline = 0.0  # past
        with pytest.raises(XacroRefusedError, match="longer than"):
            yaml.safe_load("a: [1, 2]")
    assert "compose_node" not in vars(yaml.SafeLoader)
    assert yaml.safe_load("{0: 1, 2305843009213693951: 2}") == {0: 1, 2305843009213693951: 2}
