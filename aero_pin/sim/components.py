"""A run's controller and observer as data: :class:`ComponentSpec`, written and rebuilt.

A built-in part is recorded by its registry name and every option that builds it
(``{"gains": {...}}`` for a controller, the dataclass fields for an observer). A user's part
(a class of the user's own, a subclass of a built-in one included: it may override the law
or the step) is recorded by its import path and its dataclass fields::

    [observer]
    name = "halved"
    [observer.options]
    class = "my_package.observers:Halved"
    fields = { bandwidth_rad_s = 12.0 }
    timing_fields = ["timing"]      # fields that hold the run's Timing (rebuilt from it)

and rebuilt by importing that path (:func:`import_by_path`, the one place a run spec imports
code it names; reading a spec imports nothing, building its parts does). A part is refused
when its spec cannot say exactly what it is: a class that cannot be imported back (defined
inside a function), a class that keeps state outside dataclass fields, fields that do not
rebuild to the same values, or a declared timing other than the run's.

Trust (docs/trust.md): a spec read from a file is data, so the module its part names is
imported only when the user allows that module by name (``--allow-import MODULE`` on the
command line, ``allow_import=("MODULE",)`` in Python; a package allows its submodules). A
part built from a Python object is allowed its own module (its code is already running).
After the import, the class must implement the part protocol (:func:`check_part_protocol`)
before it is called.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aero_pin.control import Controller, is_builtin_controller, make_controller
from aero_pin.exceptions import ConfigError, ImportRefused
from aero_pin.observers import Observer, is_builtin_observer, make_observer
from aero_pin.timing import Timing


def plain(value: Any) -> Any:
    """Options as TOML/JSON values: dataclasses as tables, arrays and tuples as lists."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            f.name: plain(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if f.init and not f.name.startswith("_")
        }
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple | list):
        return [plain(v) for v in value]
    if isinstance(value, np.floating | np.integer):
        return value.item()
    return value


@dataclass(frozen=True)
class ComponentSpec:
    """A controller or observer by its name and every option that builds it.

    Attributes:
        name: the CLI name (``nftsmc``, ``fto``, ...), or a user part's own ``name``.
        options: keyword options (controllers: ``{"gains": {...}}``; observers: their
            fields; a user's part: ``class``, ``fields``, ``timing_fields``), plain TOML
            values.
        allow_import: the modules the user allows this part to import (module docstring);
            not part of the spec's text or equality: a file cannot grant it to itself.
    """

    name: str
    options: Mapping[str, Any] = field(default_factory=dict)
    allow_import: frozenset[str] = field(default=frozenset(), compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "allow_import", allowed_modules(self.allow_import))

    def as_dict(self) -> dict:
        """``{"name": ..., "options": {...}}``."""
        return {"name": self.name, "options": dict(self.options)}

    def allowing(self, modules: Iterable[str]) -> ComponentSpec:
        """This spec with ``modules`` also allowed to be imported."""
        return dataclasses.replace(self, allow_import=self.allow_import | allowed_modules(modules))

    @property
    def is_user_part(self) -> bool:
        """True for a part recorded by its import path."""
        return "class" in self.options


_MODULE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")


def allowed_modules(modules: Iterable[str]) -> frozenset[str]:
    """``modules`` as a set of module names, each checked (``pkg`` or ``pkg.sub``).

    Raises:
        ConfigError: a name that is not a dotted Python module name (a path, ``mod:Class``).
    """
    if isinstance(modules, str):
        modules = (modules,)
    out = set()
    for name in modules:
        if not (isinstance(name, str) and _MODULE_NAME.fullmatch(name)):
            raise ConfigError(
                f"allow-import {name!r} is not a module name; give a dotted Python module "
                "name such as my_package.controllers"
            )
        out.add(name)
    return frozenset(out)


def module_allowed(module: str, allowed: Iterable[str]) -> bool:
    """Whether ``module`` is one of ``allowed`` or inside one of them (a package allows its
    submodules)."""
    return any(module == name or module.startswith(name + ".") for name in allowed)


def check_part_protocol(obj: object, base: type, what: str, path: str, fields: Iterable[str]):
    """Refuse ``obj`` unless it is a class implementing ``base``'s part protocol, before it
    is called: a concrete subclass of ``base`` (every abstract method implemented) with a
    string ``name``, which takes ``fields`` as its dataclass fields.

    Raises:
        ConfigError: naming what is missing.
    """
    if not (isinstance(obj, type) and issubclass(obj, base)):
        raise ConfigError(f"{what}: {path!r} is not a subclass of {base.__name__}")
    if inspect.isabstract(obj):
        missing = ", ".join(sorted(getattr(obj, "__abstractmethods__", ())))
        raise ConfigError(f"{what}: {path!r} does not implement {missing}")
    name = getattr(obj, "name", None)
    if not (isinstance(name, str) and name):
        raise ConfigError(f"{what}: {path!r} has no string 'name'")
    given = sorted(fields)
    if given:
        if not dataclasses.is_dataclass(obj):
            raise ConfigError(f"{what}: {path!r} is not a dataclass, so it takes no fields {given}")
        known = {f.name for f in dataclasses.fields(obj) if f.init}
        unknown = [f for f in given if f not in known]
        if unknown:
            raise ConfigError(
                f"{what}: {path!r} has no field(s) {unknown}; its fields: {sorted(known)}"
            )


def import_by_path(
    path: object,
    base: type,
    what: str,
    allow_import: Iterable[str] = (),
    fields: Iterable[str] = (),
) -> type:
    """The class at ``path`` (``"module:QualName"``), a subclass of ``base``.

    This is the one place a run spec's text makes Python import a module: building a user's
    part imports the module its spec names (which must be importable where the spec is run),
    and only when that module is allowed (module docstring). The class is checked against the
    part protocol (:func:`check_part_protocol`) before anyone calls it.

    Args:
        path: ``"module:QualName"``.
        base: the part's base class (``Controller``, ``Observer``).
        what: the part, for messages.
        allow_import: the modules the user allows.
        fields: the dataclass fields the spec will build it with.

    Raises:
        ImportRefused: the module is not allowed (nothing is imported).
        ConfigError: a malformed path, a module or name that cannot be imported, or an
            object that does not implement the part protocol.
    """
    module_name, _, qualname = str(path).partition(":")
    if not (isinstance(path, str) and _MODULE_NAME.fullmatch(module_name) and qualname):
        raise ConfigError(f"{what}: class = {path!r} is not an import path 'module:QualName'")
    if not module_allowed(module_name, allowed_modules(allow_import)):
        raise ImportRefused(
            f"{what}: class {path!r} needs module {module_name!r} imported, and a spec is data "
            f"that runs no code unless you trust it; if you do, pass --allow-import "
            f"{module_name} (Python: allow_import=({module_name!r},))"
        )
    try:
        obj: Any = importlib.import_module(module_name)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(
            f"{what}: class {path!r} cannot be imported here ({exc}); a user's part is rebuilt "
            "from its module, which must be importable"
        ) from None
    check_part_protocol(obj, base, what, str(path), fields)
    return obj


def _user_part_spec(built: Any, base: type, what: str, timing: Timing | None) -> ComponentSpec:
    """The import path and fields of a user's part, after checking they rebuild it."""
    cls = type(built)
    path = f"{cls.__module__}:{cls.__qualname__}"
    if "<locals>" in cls.__qualname__:
        raise ConfigError(
            f"{what}: class {path!r} is defined inside a function, so a run spec cannot import "
            "it back; define it at module level"
        )
    if timing is not None:
        timing.require_period(built.timing, what)
    fields: dict[str, Any] = {}
    timing_fields: list[str] = []
    if dataclasses.is_dataclass(built):
        for f in dataclasses.fields(built):
            if not f.init or f.name.startswith("_"):
                continue
            value = getattr(built, f.name)
            if isinstance(value, Timing):
                if timing is not None and value != timing:
                    raise ConfigError(
                        f"{what}: field {f.name} = {value!r} is not the run's timing {timing!r}"
                    )
                timing_fields.append(f.name)
            else:
                fields[f.name] = plain(value)
    elif vars(built):
        kept = ", ".join(sorted(vars(built)))
        raise ConfigError(
            f"{what}: {path!r} keeps state a run spec cannot record ({kept}); make it a "
            "dataclass whose fields are its options"
        )
    options: dict[str, Any] = {"class": path, "fields": fields}
    if timing_fields:
        options["timing_fields"] = timing_fields
    # the object is the user's own, its module already running: it is allowed its module
    spec = ComponentSpec(str(built.name), options, frozenset({cls.__module__}))
    rebuilt = _build_user_part(spec, base, what, timing)
    if type(rebuilt) is not cls or _recorded_fields(rebuilt) != fields:
        raise ConfigError(
            f"{what}: {path!r} does not rebuild from its recorded fields {fields!r}; give it "
            "fields that are plain numbers, strings, booleans, lists or tables"
        )
    return spec


def _recorded_fields(part: Any) -> dict[str, Any]:
    if not dataclasses.is_dataclass(part):
        return {}
    return {
        f.name: plain(getattr(part, f.name))
        for f in dataclasses.fields(part)
        if f.init and not f.name.startswith("_") and not isinstance(getattr(part, f.name), Timing)
    }


def _build_user_part(spec: ComponentSpec, base: type, what: str, timing: Timing | None) -> Any:
    fields = spec.options.get("fields", {})
    timing_fields = spec.options.get("timing_fields", [])
    if not isinstance(fields, Mapping):
        raise ConfigError(f"{what}: fields = {fields!r} must be a table")
    if not (isinstance(timing_fields, list) and all(isinstance(f, str) for f in timing_fields)):
        raise ConfigError(f"{what}: timing_fields = {timing_fields!r} must be a list of names")
    unknown = sorted(set(spec.options) - {"class", "fields", "timing_fields"})
    if unknown:
        raise ConfigError(
            f"{what}: unknown option(s) {unknown}; a user's part takes class, fields, timing_fields"
        )
    cls = import_by_path(
        spec.options["class"], base, what, spec.allow_import, [*fields, *timing_fields]
    )
    kwargs = dict(fields)
    if timing_fields and timing is None:
        raise ConfigError(f"{what}: fields {timing_fields} hold the run's timing; none was given")
    kwargs |= {name: timing for name in timing_fields}
    try:
        return cls(**kwargs)
    except TypeError as exc:
        raise ConfigError(
            f"{what}: {spec.options['class']!r} refuses fields {kwargs}: {exc}"
        ) from None


def controller_spec(controller: str | Controller, timing: Timing | None = None) -> ComponentSpec:
    """The spec of a controller name (default gains), of a built-in controller (its gains),
    or of a user's controller (its class, by import path, and its dataclass fields).

    Args:
        controller: a name or a built controller.
        timing: the run's timing, which a controller that declares one must have.

    Raises:
        UnknownNameError: an unknown controller name.
        ConfigError: an object that is not a Controller, or a user's controller the spec
            cannot record exactly (module docstring).
    """
    built = make_controller(controller) if isinstance(controller, str) else controller
    if not isinstance(built, Controller):
        raise ConfigError(f"controller {built!r} is not an aero_pin.control.Controller")
    if is_builtin_controller(built):
        return ComponentSpec(built.name, {"gains": plain(built.gains)})
    return _user_part_spec(built, Controller, f"controller {built.name!r}", timing)


def observer_spec(observer: str | Observer, timing: Timing | None = None) -> ComponentSpec:
    """The spec of an observer name (default options), of a built-in observer (its
    options), or of a user's observer (its class, by import path, and its dataclass fields).

    Args:
        observer: a name or a built observer.
        timing: the run's timing, which an observer that declares one must have.

    Raises:
        UnknownNameError: an unknown observer name.
        ConfigError: an object that is not an Observer, or a user's observer the spec cannot
            record exactly (module docstring).
    """
    built = make_observer(observer) if isinstance(observer, str) else observer
    if not isinstance(built, Observer):
        raise ConfigError(f"observer {built!r} is not an aero_pin.observers.Observer")
    if is_builtin_observer(built):
        return ComponentSpec(built.name, plain(built))
    return _user_part_spec(built, Observer, f"observer {built.name!r}", timing)


def build_controller(spec: ComponentSpec, timing: Timing | None = None) -> Controller:
    """The controller a :class:`ComponentSpec` describes (a user's own is imported from the
    module its spec names; ``timing`` fills the fields that hold the run's timing)."""
    if spec.is_user_part:
        return _build_user_part(spec, Controller, f"controller {spec.name!r}", timing)
    unknown = sorted(set(spec.options) - {"gains"})
    if unknown:
        raise ConfigError(
            f"controller {spec.name!r}: unknown option(s) {unknown}; valid options: gains"
        )
    return make_controller(spec.name, spec.options.get("gains"))


def build_observer(spec: ComponentSpec, timing: Timing | None = None) -> Observer:
    """The observer a :class:`ComponentSpec` describes (a user's own is imported from the
    module its spec names; ``timing`` fills the fields that hold the run's timing)."""
    if spec.is_user_part:
        return _build_user_part(spec, Observer, f"observer {spec.name!r}", timing)
    return make_observer(spec.name, **spec.options)
