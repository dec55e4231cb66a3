"""Two URDF texts compared for what matters: the structure exactly, the numbers to a tolerance.

A regenerated URDF must be the committed one, but the last digit of a number that went through
a library's arithmetic (yourdfpy's matrix → Euler conversion, numpy) is not what matters: the
elements, their order, their attributes and every word must be identical; every number within
:data:`ABS_TOL` (1e-9 m, rad, kg, kg·m², N·m, rad/s: a thousandth of the writer's 1e-6
rounding) of the committed one. The XML comments (the generator's header) are compared too.
"""

from __future__ import annotations

import re
from xml.etree import ElementTree

ABS_TOL = 1e-9
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _tokens(value: str) -> list[str]:
    return value.split()


def _same_value(a: str, b: str, where: str, tol: float) -> None:
    ta, tb = _tokens(a), _tokens(b)
    assert len(ta) == len(tb), f"{where}: {a!r} != {b!r}"
    for x, y in zip(ta, tb, strict=True):
        if _NUMBER.fullmatch(x) and _NUMBER.fullmatch(y):
            assert abs(float(x) - float(y)) <= tol, f"{where}: {x} != {y} (tolerance {tol:g})"
        else:
            assert x == y, f"{where}: {x!r} != {y!r}"


def _walk(a: ElementTree.Element, b: ElementTree.Element, path: str, tol: float) -> None:
    where = f"{path}/{a.tag}[{a.get('name', '')}]"
    assert a.tag == b.tag, f"{path}: <{a.tag}> != <{b.tag}>"
    assert sorted(a.attrib) == sorted(b.attrib), f"{where}: attributes {a.attrib} != {b.attrib}"
    for key in a.attrib:
        _same_value(a.attrib[key], b.attrib[key], f"{where}@{key}", tol)
    _same_value((a.text or "").strip(), (b.text or "").strip(), f"{where} text", tol)
    ca, cb = list(a), list(b)
    assert [c.tag for c in ca] == [c.tag for c in cb], f"{where}: children differ"
    for x, y in zip(ca, cb, strict=True):
        _walk(x, y, where, tol)


def assert_same_urdf(actual: str, expected: str, tol: float = ABS_TOL) -> None:
    """``actual`` has ``expected``'s structure, words and comments, its numbers within ``tol``."""
    comments = re.compile(r"<!--.*?-->", re.S)
    assert comments.findall(actual) == comments.findall(expected)
    parser = ElementTree.XMLParser(target=ElementTree.TreeBuilder(insert_comments=False))
    ra = ElementTree.fromstring(actual, parser=parser)
    parser = ElementTree.XMLParser(target=ElementTree.TreeBuilder(insert_comments=False))
    _walk(ra, ElementTree.fromstring(expected, parser=parser), "", tol)


def assert_same_text(actual: str, expected: str, tol: float = ABS_TOL) -> None:
    """Any generated text (a TOML sidecar): identical once every number is taken out, and every
    number within ``tol`` (relative to it above 1, absolute below) of the committed one."""
    skeleton_a, skeleton_e = _NUMBER.sub("#", actual), _NUMBER.sub("#", expected)
    assert skeleton_a == skeleton_e, "the texts differ in more than their numbers"
    for x, y in zip(_NUMBER.finditer(actual), _NUMBER.finditer(expected), strict=True):
        a, e = float(x.group(0)), float(y.group(0))
        assert abs(a - e) <= tol * max(1.0, abs(e)), f"{x.group(0)} != {y.group(0)}"
