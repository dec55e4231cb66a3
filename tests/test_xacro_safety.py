"""A model file is data, never code (issue 23, the xacro part).

xacro's ``${…}`` and ``$(eval …)`` go through an AST whitelist: the known Python sandbox
escapes are refused and do not run (each payload tries to ``touch`` a marker file); file reads
stay inside the package roots once symlinks are resolved; an expansion is bounded (macro
calls, text, numbers, time); benign files expand exactly as plain xacro expands them.
"""

from __future__ import annotations

import html
import os
import subprocess
import sys
from pathlib import Path

import pytest
import ros_style
from conftest import REPO

from excavator_pin.errors import ExcavatorModelError, XacroRefusedError
from excavator_pin.model import xacro_bounds
from excavator_pin.model.xacro_bounds import Budget
from excavator_pin.model.xacro_eval import calls_of, evaluate
from excavator_pin.model.xacro_in import _patched, expand

NS = 'xmlns:xacro="http://www.ros.org/wiki/xacro"'
_OBJECT = "python.type(1).mro()[-1]"

#: the escapes, each trying to run ``touch M`` (M: the marker file)
PAYLOADS = {
    "subclasses_in_a_comprehension": (
        "[k()._module.__builtins__['__import__']('os').system('touch M') for c in [1] "
        "for k in c.__class__.__base__.__subclasses__() if k.__name__ == 'catch_warnings']"
    ),
    "vars_and_type_without_a_dunder_name": (
        "[python.vars(python.vars(k())['_module'])['__builtins__']['__import__']('os')"
        f".system('touch M') for k in python.vars(python.type)['__subclasses__']({_OBJECT}) "
        "if python.repr(k) == \"<class 'warnings.catch_warnings'>\"]"
    ),
    "class_base_subclasses": "().__class__.__base__.__subclasses__()[0]('touch M')",
    "globals_of_a_function": "xacro.load_yaml.__globals__['os'].system('touch M')",
    "builtins_by_name": "__builtins__['__import__']('os').system('touch M')",
    "import_by_name": "__import__('os').system('touch M')",
    "self_of_a_builtin": "python.len.__self__.__import__('os').system('touch M')",
    "getattr_by_string": "getattr(python.len, '__self__').__import__('os').system('touch M')",
    "vars_of_a_namespace": "python.vars(xacro)['load_yaml']('M')",
    "vars_of_a_type": "python.vars(python.type(python.len))['__call__']",
    "type_with_three_arguments": "python.type('X', (), python.dict(f=1))",
    "type_mro": _OBJECT,
    "lambda": "(lambda: __import__('os').system('touch M'))()",
    "lambda_default": "(lambda f=python.len: f)(1)",
    "dict_comprehension": "{k: k.__class__ for k in [1]}",
    "comprehension_over_subclasses": "[c for c in ().__class__.__base__.__subclasses__()]",
    "class_of_a_string": "''.__class__",
    "format_of_the_str_type": "str.format('{0.__class__}', 1)",
    "dunder_loop_variable": "[__builtins__ for __builtins__ in [1]]",
    "comprehension_over_a_namespace": "[python[k] for k in python if k == 'vars'][0](python.len)",
    "values_of_a_namespace_to_map": "python.list(python.map(python.map, python.values(), [[1]]))",
    "bound_method_to_map": "python.list(python.map(python.get, ['vars']))",
    "generator_hiding_a_function": (
        "python.list(python.map(python.list, python.map(python.map, "
        "(f for f in [python.vars]), [[xacro]])))"
    ),
    "generator_frame": "(x for x in [1]).gi_frame.f_back.f_globals['os'].system('touch M')",
    "f_string": "f'{python.len.__self__}'",
    "format_attribute": "'{0.__class__.__base__}'.format(1)",
    "format_map": "'{a.__class__}'.format_map(python.dict(a=1))",
    "open": "open('M', 'w')",
    "eval": "eval(\"__import__('os').system('touch M')\")",
    "exec": "exec(\"__import__('os').system('touch M')\")",
    "compile": "compile('1', 'M', 'exec')",
    "vars_as_a_callback": "python.list(python.map(python.vars, [python.len]))",
    "vars_as_a_sort_key": "python.sorted([python.len], key=python.vars)",
    "walrus": "(f := python.len)",
    "starred": "[*python.vars(python.len)]",
    "double_star": "python.dict(**python.vars(python.len))",
    "vars_inside_a_list_to_map": (
        "python.list(python.map(python.list, python.map(python.map, [python.vars], [[xacro]])))"
    ),
    "range_inside_a_list_to_map": (
        "python.list(python.map(python.list, python.map(python.map, [python.range], [[10**9]])))"
    ),
    "vars_from_a_copied_namespace": (
        "python.list(python.map(python.dict(python)['vars'], [python.type]))"
    ),
    "private_name": "math._x",
    "method_of_a_string": "'touch M'.encode()",
    "closure": "xacro.fatal.__closure__",
}


def _pkg(tmp_path: Path) -> Path:
    pkg = tmp_path / "pkg"
    pkg.mkdir(exist_ok=True)
    (pkg / "package.xml").write_text("<package><name>pkg</name></package>")
    return pkg


def _robot(pkg: Path, body: str = "", name: str = "r", file: str = "r.urdf.xacro") -> Path:
    path = pkg / file
    path.write_text(
        f'<?xml version="1.0"?>\n<robot name="{html.escape(name, quote=True)}" {NS}>'
        f'{body}<link name="a"/></robot>\n'
    )
    return path


def _refused(path: Path, kind: str | None = None, match: str | None = None) -> XacroRefusedError:
    with pytest.raises(XacroRefusedError, match=match) as info:
        expand(path)
    assert kind is None or info.value.kind == kind, info.value
    assert "\n" not in str(info.value)
    return info.value


# -- sandbox escapes ----------------------------------------------------------------------------


@pytest.mark.parametrize("case", sorted(PAYLOADS))
def test_an_escape_is_refused_and_does_not_run(tmp_path, case):
    marker = tmp_path / "MARKER"
    payload = PAYLOADS[case].replace("M", str(marker))  # the only capital M in the payloads
    pkg = _pkg(tmp_path)
    # in the robot name (where xacro's lexer lets it: no '}' inside ${…})
    if "}" not in payload:
        with pytest.raises(ExcavatorModelError):
            expand(_robot(pkg, name="${" + payload + "}"))
    # as a YAML value with a unit (xacro evaluates it itself), read by load_yaml
    (pkg / "v.yaml").write_text("a: !degrees '{}'\n".format(payload.replace("'", "''")))
    body = '<xacro:property name="y" value="${xacro.load_yaml(\'v.yaml\')}"/>'
    with pytest.raises(ExcavatorModelError):
        expand(_robot(pkg, body, name="${y.a}"))
    # straight to the evaluator
    import xacro

    budget = Budget("e", calls_of(xacro._global_symbols))
    with pytest.raises((XacroRefusedError, NameError)):
        evaluate(payload, xacro.Table(xacro._global_symbols), budget)
    assert not marker.exists()


@pytest.mark.parametrize(
    "case", ["subclasses_in_a_comprehension", "vars_and_type_without_a_dunder_name"]
)
def test_the_escapes_are_real_plain_xacro_runs_them(tmp_path, case):
    """The payloads are not straw men: xacro's own safe_eval runs them."""
    import xacro

    marker = tmp_path / "MARKER"
    path = _robot(
        _pkg(tmp_path), name="${" + PAYLOADS[case].replace("'touch M'", f"'touch {marker}'") + "}"
    )
    xacro.process_file(str(path))
    assert marker.exists()
    marker.unlink()
    with pytest.raises(XacroRefusedError, match="the attribute '__class__'|calling 'vars'"):
        expand(path)
    assert not marker.exists()


def test_eval_substitution_goes_through_the_same_evaluator(tmp_path):
    pkg = _pkg(tmp_path)
    marker = tmp_path / "MARKER"
    for expr in (
        "[x for x in python]",
        "[x.__class__ for x in [1]]",
        "f'{1}'",
        "lambda: 0",
        f"__import__('os').system('touch {marker}'",
    ):
        with pytest.raises(ExcavatorModelError):
            expand(_robot(pkg, name=f"$(eval {expr})"))
    body = '<xacro:arg name="n" default="4"/><link name="$(eval n * 2 + pi * 0)"/>'
    assert '<link name="8.0"/>' in expand(_robot(pkg, body))
    assert not marker.exists()


def test_the_cli_says_one_line_and_exits_2(tmp_path):
    marker = tmp_path / "MARKER"
    payload = PAYLOADS["subclasses_in_a_comprehension"].replace("'touch M'", f"'touch {marker}'")
    path = _robot(_pkg(tmp_path), name="${" + payload + "}")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    res = subprocess.run(
        [sys.executable, "-m", "excavator_pin", "info", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert res.returncode == 2, (res.returncode, res.stderr)
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "refused: the attribute '__class__'" in lines[0] and "Traceback" not in res.stderr
    assert not marker.exists()


# -- environment, paths -------------------------------------------------------------------------


def test_env_is_refused_naming_the_variable_and_optenv_gives_its_default(tmp_path, monkeypatch):
    monkeypatch.setenv("XACRO_SECRET", "s3cret")
    pkg = _pkg(tmp_path)
    err = _refused(_robot(pkg, name="$(env XACRO_SECRET)"), "env", r"\$\(env XACRO_SECRET\)")
    assert "s3cret" not in str(err)
    assert 'name="fallback"' in expand(_robot(pkg, name="$(optenv XACRO_SECRET fallback)"))


def _outside(tmp_path: Path) -> Path:
    out = tmp_path / "outside"
    out.mkdir()
    (out / "secret.xacro").write_text(f'<robot {NS}><link name="SECRET"/></robot>')
    (out / "secret.yaml").write_text("name: SECRET_OUTSIDE\n")
    return out


def test_an_include_through_a_symlink_out_of_the_package_is_refused_as_an_include(tmp_path):
    out, pkg = _outside(tmp_path), _pkg(tmp_path)
    (pkg / "links.xacro").symlink_to(out / "secret.xacro")
    err = _refused(_robot(pkg, '<xacro:include filename="links.xacro"/>'), "path", "includes")
    assert "load_yaml" not in str(err) and "secret.xacro" in str(err)
    globbed = _robot(pkg, '<xacro:include filename="../outside/*.xacro"/>')
    _refused(globbed, "path", "includes")


def test_load_yaml_through_a_symlink_out_of_the_package_is_refused(tmp_path):
    out, pkg = _outside(tmp_path), _pkg(tmp_path)
    (pkg / "in.yaml").symlink_to(out / "secret.yaml")
    name = "${xacro.load_yaml('in.yaml')['name']}"
    err = _refused(_robot(pkg, name=name), "path", r"reads .*\(load_yaml\)")
    assert "SECRET_OUTSIDE" not in str(err)


def test_a_symlinked_package_and_an_optional_missing_include_still_expand(tmp_path):
    real = _pkg(tmp_path)
    (real / "part.xacro").write_text(f'<robot {NS}><link name="part"/></robot>')
    (tmp_path / "alias").symlink_to(real)
    body = (
        '<xacro:include filename="part.xacro"/>'
        '<xacro:include filename="missing.xacro" optional="true"/>'
    )
    path = _robot(tmp_path / "alias", body)
    assert '<link name="part"/>' in expand(path)


# -- bounds -------------------------------------------------------------------------------------

BIG_EXPRESSIONS = {
    "9**9**9": "number",
    "'x'*10**10": "size",
    "[0]*10**9": "size",
    "10**100*10": "number",
    "1e308*10": "number",
    "2<<10**6": "number",
    "python.range(10**9)": "size",
    "round(1.5, -10**9)": "size",
    "'%1000000000s' % 1": "size",
    "math.factorial(10**6)": "expression",
    "int(1e300)": "number",
    "1" + "+1" * 10_000: "size",
}


@pytest.mark.parametrize("expr", sorted(BIG_EXPRESSIONS), ids=lambda e: e[:24])
def test_a_huge_value_is_refused_before_it_is_computed(tmp_path, expr):
    _refused(_robot(_pkg(tmp_path), name="${" + expr + "}"), BIG_EXPRESSIONS[expr])


def test_macros_calling_each_other_twice_forty_deep_are_refused(tmp_path):
    macros = '<xacro:macro name="m0" params=""><link name="x"/></xacro:macro>' + "".join(
        f'<xacro:macro name="m{k}" params=""><xacro:m{k - 1}/><xacro:m{k - 1}/></xacro:macro>'
        for k in range(1, 41)
    )
    err = _refused(_robot(_pkg(tmp_path), macros + "<xacro:m40/>"), "macro-calls")
    assert err.limit == xacro_bounds.MAX_MACRO_CALLS


def test_blocks_inserted_twice_forty_deep_are_refused(tmp_path, monkeypatch):
    """Counted as inserted (with the default 8 MB, minidom's pace makes the 10 s clock the
    first bound this shape meets; a smaller count shows the count itself)."""
    monkeypatch.setattr(xacro_bounds, "MAX_EXPANSION_BYTES", 300_000)
    macros = '<xacro:macro name="b0" params="*blk"><xacro:insert_block name="blk"/></xacro:macro>'
    macros += "".join(
        f'<xacro:macro name="b{k}" params="*blk"><xacro:b{k - 1}><g>'
        f'<xacro:insert_block name="blk"/><xacro:insert_block name="blk"/></g></xacro:b{k - 1}>'
        "</xacro:macro>"
        for k in range(1, 41)
    )
    err = _refused(_robot(_pkg(tmp_path), macros + '<xacro:b40><link name="x"/></xacro:b40>'))
    assert err.kind == "size" and err.limit == 300_000


@pytest.mark.parametrize("double", ["${pK + pK}", "${pK}${pK}"])
def test_a_property_doubled_forty_times_is_refused(tmp_path, double):
    props = '<xacro:property name="p0" value="xx"/>' + "".join(
        f'<xacro:property name="p{k + 1}" value="{double.replace("K", str(k))}"/>'
        for k in range(40)
    )
    _refused(_robot(_pkg(tmp_path), props + '<link name="${len(p40)}"/>'), "size")


def test_the_time_budget_is_checked_while_expanding(tmp_path, monkeypatch):
    monkeypatch.setattr(xacro_bounds, "MAX_SECONDS", -1.0)
    _refused(_robot(_pkg(tmp_path), name="${1 + 1}"), "time", "longer than -1 s")


# -- benign files expand as plain xacro expands them ---------------------------------------------

RICH = f"""<?xml version="1.0"?>
<robot name="rich" {NS}>
  <xacro:arg name="prefix" default="r_"/>
  <xacro:arg name="scale" default="2"/>
  <xacro:property name="p" value="$(arg prefix)"/>
  <xacro:property name="L" value="1.5"/>
  <xacro:property name="half" value="${{L / 2}}"/>
  <xacro:property name="ang" value="${{radians(30)}}"/>
  <xacro:property name="cfg" value="${{xacro.load_yaml('cfg.yaml')}}"/>
  <xacro:property name="lst" value="${{[1, 2.5, 'x']}}"/>
  <xacro:property name="d" value="${{dict(a=1, b=2)}}"/>
  <xacro:include filename="parts.xacro" ns="parts"/>
  <xacro:include filename="$(find pkg)/more.xacro"/>
  <xacro:macro name="box_link" params="name size:=0.1 *origin **extra">
    <link name="${{p}}${{name}}">
      <visual><xacro:insert_block name="origin"/>
        <geometry><box size="${{size}} ${{size*2}} ${{size**2}}"/></geometry></visual>
      <xacro:insert_block name="extra"/>
    </link>
  </xacro:macro>
  <xacro:box_link name="base" size="${{cfg.base.size}}">
    <origin xyz="${{cfg['base']['offset'][0]}} 0 ${{-half}}" rpy="0 0 ${{ang}}"/>
    <extra><inertial><mass value="${{max(1, min(5, int(3.7)))}}"/></inertial></extra>
  </xacro:box_link>
  <link name="${{parts.name}}_${{len(lst)}}" type="${{'%s_%.3f' % (p, pi)}}"/>
  <xacro:if value="${{L > 1 and not False}}">
    <link name="if_${{python.abs(-3)}}_${{round(2.567, 2)}}"/>
  </xacro:if>
  <xacro:unless value="${{L > 1}}"><link name="never"/></xacro:unless>
  <link name="m_${{math.sqrt(16)}}_${{math.atan2(1, 1)}}_${{floor(2.5)}}_${{ceil(2.5)}}"
        fabs="${{fabs(-1)}}"
        type="${{pow(2, 3)}}_${{log10(100)}}_${{exp(0)}}_${{degrees(pi)}}_${{e}}_${{cfg.angle}}"/>
  <link name="s_${{str(3) + 'x' * 3}}_${{lst[1:]}}_${{d['b']}}_${{1 if L else 0}}_${{bool(0)}}"
        type="${{float('2')}}_${{sorted([3, 1, 2])}}_${{list(range(3))}}_${{python.tuple(lst)}}"
        kind="${{python.sum([1, 2])}}_${{python.any([0, 1])}}_${{python.all([1, 1])}}"
        ops="${{9 // 2}}_${{9 % 4}}_${{2 ** 10}}_${{1e3}}_${{(1, 2) == (1, 2)}}_${{'a' in 'abc'}}"
        more="${{-(3 - 5)}}_${{1 &lt; 2 &lt;= 3}}_${{[1, 2][-1]}}_${{'abc'[::-1]}}"/>
  <link name="e_$(eval 2 * 3)_$(eval scale + 1)_$(optenv EXCAVATOR_PIN_UNSET_VAR fallback)"/>
  <link name="${{python.len([1])}}_${{xacro.arg('prefix')}}_${{python.min(4, 2)}}"/>
  <xacro:element xacro:name="link" name="elem_${{p}}"/>
  <link name="attr"><xacro:attribute name="type" value="${{p}}t"/></link>
  <xacro:property name="lazy" value="${{later * 2}}"/>
  <xacro:property name="later" value="21"/>
  <link name="lazy_${{lazy}}_${{more_value}}"/>
  <xacro:call macro="box_link" name="dyn"><origin xyz="0 0 0"/><extra/></xacro:call>
  <joint name="j" type="fixed"><parent link="${{p}}base"/><child link="${{p}}dyn"/></joint>
</robot>
"""


def _rich(tmp_path: Path) -> Path:
    pkg = _pkg(tmp_path)
    (pkg / "cfg.yaml").write_text("base: {size: 0.25, offset: [0.1, 0.2]}\nangle: !degrees 90\n")
    (pkg / "parts.xacro").write_text(
        f'<robot {NS}><xacro:property name="name" value="part"/></robot>'
    )
    (pkg / "more.xacro").write_text(
        f'<robot {NS}><xacro:property name="more_value" value="${{2 * 21}}"/></robot>'
    )
    path = pkg / "rich.urdf.xacro"
    path.write_text(RICH)
    return path


def _plain_and_safe(path: Path, pkg: Path, mappings=None) -> tuple[str, str]:
    import xacro
    from xacro import substitution_args

    def find(name):
        return str(pkg)

    saved = substitution_args._eval_find
    substitution_args._eval_find = find
    try:
        plain = xacro.process_file(str(path), mappings=dict(mappings or {}))
    finally:
        substitution_args._eval_find = saved
    with _patched(xacro, find, [pkg], path):
        safe = xacro.process_file(str(path), mappings=dict(mappings or {}))
    return plain.toprettyxml(indent="  "), safe.toprettyxml(indent="  ")


def test_a_rich_benign_file_expands_as_plain_xacro_expands_it(tmp_path):
    path = _rich(tmp_path)
    plain, safe = _plain_and_safe(path, path.parent)
    assert safe == plain
    for value in ('name="r_base"', "0.25 0.5 0.0625", "lazy_42_42", "e_6_3_fallback", "r__3.142"):
        assert value in safe, value
    assert '<link name="part_3"' in safe
    assert expand(path).count("<link ") == plain.count("<link ")


def test_the_shipped_and_the_ros_style_models_expand_as_plain_xacro_expands_them(tmp_path):
    example = REPO / "examples" / "ros_excavator" / "exc20_description"
    ros = ros_style.write_package(tmp_path)
    for path, pkg, mappings in (
        (example / "urdf" / "exc20.urdf.xacro", example, None),
        (ros, ros.parents[1], None),
        (ros, ros.parents[1], {"arm_length": "3.2"}),
    ):
        plain, safe = _plain_and_safe(path, pkg, mappings)
        assert safe == plain, path
        assert "${" not in safe and "$(" not in safe


def test_no_unit_tag_is_left_on_pyyamls_safe_loader(tmp_path, monkeypatch):
    """xacro's load_yaml registers ``!degrees EXPR`` (evaluated) on yaml.SafeLoader for the
    whole process; it is taken away after the expansion, so later safe_loads stay safe."""
    yaml = pytest.importorskip("yaml")
    plain = {k: v for k, v in yaml.SafeLoader.yaml_constructors.items() if not str(k)[:1] == "!"}
    monkeypatch.setattr(yaml.SafeLoader, "yaml_constructors", plain)  # plain xacro's, earlier
    pkg = _pkg(tmp_path)
    (pkg / "a.yaml").write_text("a: !degrees 180\n")
    assert 'name="3.14159' in expand(_robot(pkg, name="${xacro.load_yaml('a.yaml').a}"))
    with pytest.raises(yaml.constructor.ConstructorError, match="!degrees"):
        yaml.safe_load("x: !degrees python.len([1])")


def test_the_docs_state_the_bounds():
    text = (REPO / "docs" / "guide" / "bring_your_model.md").read_text(encoding="utf-8")
    for n in (
        xacro_bounds.MAX_EXPRESSION,
        xacro_bounds.MAX_TEXT,
        xacro_bounds.MAX_ITEMS,
        xacro_bounds.MAX_MACRO_CALLS,
        xacro_bounds.MAX_EXPANSION_BYTES,
    ):
        assert f"{n:,}" in text, n
    assert f"| {xacro_bounds.MAX_SECONDS:g} s |" in text
    assert xacro_bounds.MAX_INT == 10**100 and "10**100" in text


@pytest.mark.parametrize("name", ["..", "../etc", "a/b"])
def test_find_takes_package_names_only(tmp_path, name):
    with pytest.raises(ExcavatorModelError, match="is not a package name"):
        expand(_robot(_pkg(tmp_path), f'<link name="$(find {name})"/>'))
