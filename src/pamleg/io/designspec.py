"""Reading a design spec (TOML): ``base``, ``[vary]``, ``[constraints]``, ``[objectives]``.

A ``[vary]`` key is a path into the base leg file:

* ``"TABLE.KEY"`` for a table's key (``"segments.l1"``, ``"pam.p_max"``,
  ``"knee.t2"``);
* ``"muscle.NAME.KEY"`` for the ``[[muscle]]`` named NAME (``"muscle.bi.l0"``),
  and ``"muscle.NAME.origin.at"`` / ``"...insertion.at"`` for its ends;
* ``"spring.JOINT.KEY"`` for the one ``[[spring]]`` at that joint
  (``"spring.knee.k"``).

The key must be one the base leg file gives (add it to the base leg to vary
a key it leaves at its default).  Its range is ``[min, max]``, or for a
vector key ``[[mins], [maxs]]`` with one entry per component; ``min < max``.
Every error is one line naming the spec file, the table and the key.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import PamlegError
from ..model.design import CONSTRAINTS, OBJECTIVES, DesignSpec, Variable
from .legfile import _DATA_DIR, SHIPPED_LEGS, shipped_leg_text

__all__ = ["SpecError", "load_spec", "spec_from_dict"]

_TOP = ("base", "vary", "constraints", "objectives")
_MAX_VARIABLES = 64
_MAX_BYTES = 1 << 20


class SpecError(PamlegError):
    """A design spec that is missing, malformed or names no key of its base leg."""


def _fail(source: str, where: str, what: str) -> SpecError:
    return SpecError(f"{source}: {where}: {what}")


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _locate(source: str, key: str, data: Mapping[str, Any]) -> tuple[tuple[Any, ...], Any]:
    """The location of path `key` in the leg document and the value there."""
    where = f'[vary] "{key}"'
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        raise _fail(source, where, "a path is TABLE.KEY, muscle.NAME.KEY or spring.JOINT.KEY")
    table = parts[0]
    if table not in data:
        raise _fail(source, where, f"the base leg has no [{table}] table (it has "
                    f"{', '.join(data)})")
    loc: list[Any] = [table]
    node: Any = data[table]
    rest = parts[1:]
    if table in ("muscle", "spring"):
        if len(rest) < 2:
            raise _fail(source, where, f"a path into [[{table}]] is {table}."
                        f"{'NAME' if table == 'muscle' else 'JOINT'}.KEY")
        label, field = ("name", "muscle") if table == "muscle" else ("joint", "spring")
        hits = [i for i, t in enumerate(node) if isinstance(t, dict) and t.get(label) == rest[0]]
        if not hits:
            have = ", ".join(str(t.get(label)) for t in node if isinstance(t, dict))
            raise _fail(source, where, f"no {field} with {label} {rest[0]!r} in the base leg "
                        f"(it has {have})")
        if len(hits) > 1:
            raise _fail(source, where, f"the base leg has {len(hits)} springs at the "
                        f"{rest[0]}: a path names one")
        loc.append(hits[0])
        node = node[hits[0]]
        rest = rest[1:]
    for part in rest:
        if not isinstance(node, dict) or part not in node:
            raise _fail(source, where, f"names no key of the base leg file (no {part!r} "
                        f"there; vary only keys the base leg gives)")
        loc.append(part)
        node = node[part]
    if _number(node) or (isinstance(node, list) and node and all(_number(v) for v in node)):
        return tuple(loc), node
    raise _fail(source, where, f"is not a number or a vector of numbers in the base leg "
                f"(it is {node!r})")


def _variables(source: str, key: str, rng: Any, data: Mapping[str, Any]) -> list[Variable]:
    loc, value = _locate(source, key, data)
    where = f'[vary] "{key}"'
    if not (isinstance(rng, list) and len(rng) == 2):
        raise _fail(source, where, "the range must be [min, max] (a vector key: "
                    "[[mins], [maxs]])")
    lo, hi = rng
    if isinstance(value, list):
        n = len(value)
        if not (isinstance(lo, list) and isinstance(hi, list) and len(lo) == n == len(hi)):
            raise _fail(source, where, f"a vector key of {n} components takes "
                        f"[[{n} mins], [{n} maxs]]")
        pairs = list(zip(lo, hi, strict=True))
        names = [f"{key}[{i}]" for i in range(n)]
        locs = [(*loc, i) for i in range(n)]
    else:
        pairs, names, locs = [(lo, hi)], [key], [loc]
    out = []
    for name, location, (a, b) in zip(names, locs, pairs, strict=True):
        if not (_number(a) and _number(b)):
            raise _fail(source, where, f"range bounds must be finite numbers, got {a!r}, {b!r}")
        if not a < b:
            raise _fail(source, where, f"empty range [{a:g}, {b:g}] for {name} (min must be "
                        "below max; to fix a value, set it in the base leg)")
        out.append(Variable(name, key, location, float(a), float(b)))
    return out


def spec_from_dict(doc: Mapping[str, Any], source: str = "<spec>",
                   base_dir: str | Path | None = None) -> DesignSpec:
    """Build and check a :class:`DesignSpec` from a parsed spec.

    Parameters
    ----------
    doc : Mapping
        The TOML document.
    source : str
        Name for messages (the spec file).
    base_dir : str or Path, optional
        Folder a ``base`` path is relative to (the spec file's).

    Returns
    -------
    DesignSpec

    Raises
    ------
    SpecError
    """
    unknown = [k for k in doc if k not in _TOP]
    if unknown:
        raise _fail(source, unknown[0], f"unknown key (a spec has {', '.join(_TOP)})")
    base = doc.get("base")
    if not isinstance(base, str) or not base:
        raise _fail(source, "base", "missing: a shipped leg name "
                    f"({', '.join(SHIPPED_LEGS)}) or a leg file path")
    if base in SHIPPED_LEGS:
        text, leg_dir = shipped_leg_text(base), _DATA_DIR
    else:
        path = Path(base)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        try:
            text = path.read_text("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise _fail(source, "base", f"cannot read the leg file {base!r}: "
                        f"{getattr(exc, 'strerror', None) or exc}") from None
        leg_dir = path.parent
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise _fail(source, "base", "the leg file is not valid TOML: "
                    f"{' '.join(str(exc).split())}") from None
    for name in ("vary", "constraints", "objectives"):
        if name in doc and not isinstance(doc[name], dict):
            raise _fail(source, f"[{name}]", "must be a table")
    vary = doc.get("vary", {})
    if not vary:
        raise _fail(source, "[vary]", "missing or empty: name at least one leg-file key to vary")
    variables = [v for key, rng in vary.items() for v in _variables(source, key, rng, data)]
    if len(variables) > _MAX_VARIABLES:
        raise _fail(source, "[vary]", f"at most {_MAX_VARIABLES} varied numbers, got "
                    f"{len(variables)}")
    constraints = dict(doc.get("constraints", {}))
    for key, value in constraints.items():
        if key not in CONSTRAINTS:
            raise _fail(source, f"[constraints] {key}", f"unknown constraint (known: "
                        f"{', '.join(CONSTRAINTS)})")
        if not isinstance(value, bool):
            raise _fail(source, f"[constraints] {key}", f"must be true or false, got {value!r}")
    objectives = dict(doc.get("objectives", {}))
    if not objectives:
        raise _fail(source, "[objectives]", "missing or empty: name at least one objective "
                    f"({', '.join(OBJECTIVES)})")
    for key, value in objectives.items():
        if key not in OBJECTIVES:
            raise _fail(source, f"[objectives] {key}", f"unknown objective (known: "
                        f"{', '.join(OBJECTIVES)})")
        if value not in ("max", "min"):
            raise _fail(source, f"[objectives] {key}", f'must be "max" or "min", got {value!r}')
    return DesignSpec(source, base, data, leg_dir, tuple(variables), constraints, objectives)


def load_spec(path: str | Path) -> DesignSpec:
    """Read and check a design spec file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    DesignSpec

    Raises
    ------
    SpecError
        One line naming the file, the table and the key.
    """
    path = Path(path)
    try:
        if not path.is_file():
            raise SpecError(f"{path}: {'no such file' if not path.exists() else 'not a file'}")
        with path.open("rb") as f:
            text = f.read(_MAX_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(text) > _MAX_BYTES:
        raise SpecError(f"{path}: a design spec is at most 1 MiB")
    try:
        doc = tomllib.loads(text.decode("utf-8-sig"))
    except UnicodeDecodeError:
        raise SpecError(f"{path}: not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise SpecError(f"{path}: nested too deeply") from None
    return spec_from_dict(doc, str(path), path.parent)
