"""typer's parameter coercion, without pydantic for the plain values symbolctl's options take.

typer (≥ 0.29) coerces every option value through a pydantic `TypeAdapter`, and importing pydantic
takes longer than everything `symbolctl plan` does with a plan. The values our options take are
plain: a `str`, a `Path`, an `int` or a `float` written in decimals (or a list of those). For such
a value `install` gives typer's own result without pydantic: a `Path` goes through typer's own
path checks (`coerce_cli_path`), a number through typer's bounds. Anything else (a bad number, a
bound not met, an unusual spelling, another type) goes to typer's adapter, so its errors read as
typer's do.

typer has no public route around its adapter: `parser=` builds one too (typer/_adapters.py:136-143),
so does a plain `str` (:173-174), `click_type=` is gone, and only a bool flag skips coercion
(typer/core.py:106-112). So this module is the one place that knows typer's internals: the function
each parameter's coercion is built by (`typer._coercion.build_runtime_param`, which
`typer.core._TyperParameter.get_runtime_param` looks up in `typer.core`) and its path checks. When
typer's internals are not the ones this was written against, `install` changes nothing (symbolctl
works, only slower) and returns False, which tests/test_speed.py turns into a failure naming them.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, get_args, get_origin

# Spellings that int() / float() and pydantic read alike; others go to pydantic.
_INT = re.compile(r"-?[0-9]+\Z")
_FLOAT = re.compile(r"-?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\Z")
_NOT_PLAIN = object()


class PlainCoercion:
    """One parameter's coercion: plain values here, the rest by typer's adapter, built on first need."""

    def __init__(self, descriptor: Any, build: Any, coerce_path: Any) -> None:
        self._descriptor = descriptor
        self._build = build
        self._coerce_path = coerce_path
        self._full: Any = None

    def coerce(self, value: Any, param: Any, ctx: Any) -> Any:
        multiple = param.multiple or param.nargs == -1
        if value is None:
            return () if multiple else None
        annotation = self._descriptor.annotation
        if get_origin(annotation) is list and isinstance(value, (list, tuple)):
            (item_type,) = get_args(annotation)
            items = [self._plain(item_type, item, param, ctx) for item in value]
            if all(item is not _NOT_PLAIN for item in items):
                return items
        elif not multiple:
            plain = self._plain(annotation, value, param, ctx)
            if plain is not _NOT_PLAIN:
                return plain
        if self._full is None:
            self._full = self._build(self._descriptor)
        return self._full.coerce(value, param=param, ctx=ctx)

    def _plain(self, annotation: Any, value: Any, param: Any, ctx: Any) -> Any:
        info = self._descriptor.parameter_info
        if info.parser is not None:
            return _NOT_PLAIN
        if annotation is str:
            return value if isinstance(value, str) else _NOT_PLAIN
        if annotation is Path and (isinstance(value, Path) or (isinstance(value, str) and value and "\0" not in value)):
            return self._coerce_path(Path(value), info, path_type=Path, param=param, ctx=ctx)
        if annotation in (int, float) and not info.clamp:
            if isinstance(value, str):
                if not (_INT if annotation is int else _FLOAT).match(value):
                    return _NOT_PLAIN
                number = annotation(value)
            elif type(value) is annotation:
                number = value
            else:
                return _NOT_PLAIN
            if (info.min is not None and number < info.min) or (info.max is not None and number > info.max):
                return _NOT_PLAIN
            return number
        return _NOT_PLAIN


def _typers_internals() -> tuple[Any, Any, Any] | None:
    """typer.core, the function it builds a parameter's coercion with, and its path checks; None when
    typer is not the one this module was written against."""
    try:
        import typer.core
        from typer._coercion import build_runtime_param
        from typer._param_types import coerce_cli_path
    except ImportError:
        return None
    if getattr(typer.core, "build_runtime_param", None) is not build_runtime_param:
        return None
    return typer.core, build_runtime_param, coerce_cli_path


_INTERNALS = _typers_internals()  # read before install() replaces typer.core's function


def typers_coercion(descriptor: Any) -> Any:
    """The coercion typer itself builds for a parameter's type descriptor (`param.type_descriptor`),
    through its pydantic adapter: what `PlainCoercion` must agree with (tests/test_speed.py)."""
    if _INTERNALS is None:
        raise RuntimeError("typer's coercion internals are not the ones symbolctl.cli.coercion knows")
    return _INTERNALS[1](descriptor)


def install() -> bool:
    """Make typer build `PlainCoercion`s for the parameters of the command that runs.

    Returns:
        True once installed; False (nothing changed) when typer's internals differ.
    """
    if _INTERNALS is None:
        return False
    core, build_runtime_param, coerce_cli_path = _INTERNALS

    def build(descriptor: Any) -> Any:
        if descriptor.file_annotation is not None:
            return build_runtime_param(descriptor)
        return PlainCoercion(descriptor, build_runtime_param, coerce_cli_path)

    core.build_runtime_param = build
    return True
