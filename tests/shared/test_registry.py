"""Registries by name with settings dataclasses (shared/registry.py)."""

from __future__ import annotations

import importlib
import json
import sys
import textwrap
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import pytest

from shared.registry import NoSettings, Registry, SettingsKeyError, parse_value, settings_dict, with_overrides


@dataclass(frozen=True)
class WidgetSettings:
    """Every kind of field with_overrides parses."""

    size_m: float = 1.0
    count: int = 2
    enabled: bool = False
    extent_m: tuple[float, float, float] = (0.25, 0.25, 0.25)
    ids: tuple[int, ...] = (1,)
    limit_m: float | None = None
    retries: Optional[int] = None  # noqa: UP045 - the typing.Optional spelling must work too
    label: str = "w"

    def __post_init__(self) -> None:
        if self.size_m < 0:
            raise ValueError("size_m must be >= 0")


@dataclass(frozen=True)
class UnsupportedSettings:
    names: list[str] | None = None
    weights: dict = None  # type: ignore[assignment]


class Widget:
    name = "widget"
    Settings = WidgetSettings

    def __init__(self, settings: WidgetSettings, colour: str = "grey") -> None:
        self.settings = settings
        self.colour = colour


class Gadget:
    name = "gadget"

    def __init__(self, settings: NoSettings) -> None:
        self.settings = settings


@pytest.fixture
def package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Callable[..., str]:
    """Make a throwaway package on sys.path from module name -> source ("{pkg}" in a source is the
    package's unique name); return that name. The package and its modules leave sys.modules afterwards."""
    monkeypatch.syspath_prepend(str(tmp_path))
    created: list[str] = []

    def make(**modules: str) -> str:
        name = f"octofleet_regtest_{uuid.uuid4().hex[:10]}"
        folder = tmp_path / name
        folder.mkdir()
        modules.setdefault("__init__", "")
        for module, source in modules.items():
            (folder / f"{module}.py").write_text(textwrap.dedent(source).replace("{pkg}", name))
        created.append(name)
        return name

    yield make
    for mod in [m for m in sys.modules if any(m == n or m.startswith(n + ".") for n in created)]:
        sys.modules.pop(mod, None)


@pytest.fixture
def registry(package) -> Callable[..., Registry]:
    """Return a factory of registries over an empty package, holding the given classes."""

    def make(*classes) -> Registry:
        reg: Registry = Registry("widget", package())
        for cls in classes:
            reg.register(cls)
        return reg

    return make


# -- register / get / names / make / settings --------------------------------------------------------


def test_register_returns_the_class_and_get_finds_it(registry):
    reg = registry()
    assert reg.register(Widget) is Widget
    assert reg.get("widget") is Widget


def test_names_are_sorted(registry):
    class Alpha:
        name = "alpha"

    class Zulu:
        name = "zulu"

    reg = registry(Zulu, Widget, Alpha)
    assert reg.names() == ["alpha", "widget", "zulu"]


def test_a_second_class_of_one_name_is_refused(registry):
    class Impostor:
        name = "widget"

    reg = registry(Widget)
    with pytest.raises(ValueError, match="'widget' registered twice"):
        reg.register(Impostor)
    assert reg.get("widget") is Widget


def test_registering_the_same_class_again_is_harmless(registry):
    reg = registry(Widget)
    assert reg.register(Widget) is Widget
    assert reg.names() == ["widget"]


def test_unknown_name_raises_keyerror_naming_the_known_ones(registry):
    reg = registry(Widget, Gadget)
    with pytest.raises(KeyError) as err:
        reg.get("sprocket")
    message = str(err.value)
    assert "unknown widget 'sprocket'" in message
    assert "known: gadget, widget" in message


def test_settings_must_be_a_dataclass(registry):
    class NotData:
        size_m = 1.0

    class Bad:
        name = "bad"
        Settings = NotData

    class BadInstance:
        name = "bad-instance"
        Settings = WidgetSettings()  # an instance, not a class

    reg = registry()
    with pytest.raises(TypeError, match="Settings must be a dataclass"):
        reg.register(Bad)
    with pytest.raises(TypeError, match="Settings must be a dataclass"):
        reg.register(BadInstance)
    assert reg.names() == []


def test_a_class_without_settings_gets_nosettings(registry):
    reg = registry(Gadget)
    assert reg.settings("gadget") == NoSettings()
    assert isinstance(reg.make("gadget").settings, NoSettings)


def test_make_uses_defaults_when_no_settings_are_given(registry):
    reg = registry(Widget)
    w = reg.make("widget")
    assert isinstance(w, Widget)
    assert w.settings == WidgetSettings()


def test_make_uses_the_given_settings_and_runtime_collaborators(registry):
    reg = registry(Widget)
    s = WidgetSettings(size_m=3.0)
    w = reg.make("widget", s, colour="red")
    assert w.settings is s
    assert w.colour == "red"


def test_settings_applies_overrides(registry):
    reg = registry(Widget)
    assert reg.settings("widget", {"size_m": "2.5", "count": "7"}) == WidgetSettings(size_m=2.5, count=7)
    assert reg.settings("widget") == WidgetSettings()
    assert reg.settings("widget", None) == WidgetSettings()


def test_settings_of_an_unknown_name_raise_keyerror(registry):
    with pytest.raises(KeyError, match="unknown widget 'nope'"):
        registry(Widget).settings("nope", {})


# -- lazy module loading ---------------------------------------------------------------------------

HOLDER = """
from shared.registry import Registry

REG = Registry("widget", "{pkg}")
"""


def registering(cls: str, name: str) -> str:
    """Return the source of a module that registers class ``cls`` as ``name`` in the package's REG."""
    return f"from {{pkg}} import REG\n\n\n@REG.register\nclass {cls}:\n    name = {name!r}\n"


def _reg(pkg: str) -> Registry:
    return importlib.import_module(pkg).REG


def test_every_module_of_the_package_is_imported_on_first_use(package):
    pkg = package(__init__=HOLDER, beta=registering("Beta", "beta"), alpha=registering("Alpha", "alpha"))
    reg = _reg(pkg)
    assert f"{pkg}.alpha" not in sys.modules and f"{pkg}.beta" not in sys.modules  # nothing imported yet
    assert reg.names() == ["alpha", "beta"]
    assert f"{pkg}.alpha" in sys.modules and f"{pkg}.beta" in sys.modules


def test_get_loads_the_modules_too(package):
    pkg = package(__init__=HOLDER, lazy=registering("Lazy", "lazy"))
    assert _reg(pkg).get("lazy").__name__ == "Lazy"


def test_settings_and_make_load_the_modules_too(package):
    assert _reg(package(__init__=HOLDER, lazy=registering("Lazy", "lazy"))).settings("lazy") == NoSettings()
    made = """
    from {pkg} import REG


    @REG.register
    class Made:
        name = "made"

        def __init__(self, settings):
            self.settings = settings
    """
    assert _reg(package(__init__=HOLDER, made=made)).make("made").settings == NoSettings()


def test_modules_load_once(package, tmp_path):
    pkg = package(__init__=HOLDER, one=registering("One", "one"))
    reg = _reg(pkg)
    assert reg.names() == ["one"]
    (tmp_path / pkg / "two.py").write_text(registering("Two", "two").replace("{pkg}", pkg))
    assert reg.names() == ["one"]  # the package was read on first use only


def test_a_package_that_does_not_exist_fails_on_first_use_not_at_creation():
    reg: Registry = Registry("widget", "octofleet_regtest_no_such_package")
    with pytest.raises(ModuleNotFoundError):
        reg.names()


def test_a_module_missing_another_module_re_raises(package):
    pkg = package(broken="import octofleet_regtest_missing_dependency  # noqa: F401\n")
    with pytest.raises(ModuleNotFoundError) as err:
        Registry("widget", pkg).names()
    assert err.value.name == "octofleet_regtest_missing_dependency"


def test_a_module_raising_another_error_re_raises(package):
    pkg = package(broken="raise RuntimeError('boom at import')\n")
    with pytest.raises(RuntimeError, match="boom at import"):
        Registry("widget", pkg).get("anything")


def test_the_real_registries_find_every_module_of_their_package():
    from shared.coordination.coordinator import COORDINATORS
    from shared.strategies.base import STRATEGIES

    assert {"oens", "oens-independent", "burgard", "random-walk", "explore-lite", "oracle"} <= set(
        STRATEGIES.names()
    )
    assert {"voronoi", "burgard"} <= set(COORDINATORS.names())


# -- with_overrides / parse_value --------------------------------------------------------------------


def _with(**overrides):
    return with_overrides(WidgetSettings(), overrides, "widget")


def test_no_overrides_return_equal_settings():
    assert _with() == WidgetSettings()


def test_float_from_text_and_numbers():
    assert _with(size_m="2.5").size_m == 2.5
    assert _with(size_m="3").size_m == 3.0
    assert isinstance(_with(size_m=3).size_m, float)
    assert _with(size_m=" 1e-1 ").size_m == pytest.approx(0.1)


@pytest.mark.parametrize("raw", ["inf", "-inf", "nan", "NaN", "Infinity", float("inf"), float("nan")])
def test_non_finite_floats_are_refused(raw):
    with pytest.raises(SettingsKeyError, match="'size_m'.*not a finite number"):
        _with(size_m=raw)


@pytest.mark.parametrize("raw", ["abc", "", "1,5", True])
def test_bad_floats_are_refused(raw):
    with pytest.raises(SettingsKeyError, match="widget: setting 'size_m'"):
        _with(size_m=raw)


def test_int_from_text_and_whole_numbers():
    assert _with(count="7").count == 7
    assert _with(count=4.0).count == 4  # a file's 4.0
    assert _with(count="-3").count == -3
    assert isinstance(_with(count=4.0).count, int)


@pytest.mark.parametrize("raw", ["1.5", "1.0", "two", 1.5, True, False])
def test_bad_ints_are_refused(raw):
    with pytest.raises(SettingsKeyError, match="widget: setting 'count'"):
        _with(count=raw)


@pytest.mark.parametrize("raw", ["1", "true", "True", "YES", "on", " yes ", True, 1])
def test_true_words(raw):
    assert _with(enabled=raw).enabled is True


@pytest.mark.parametrize("raw", ["0", "false", "FALSE", "no", "off", False, 0])
def test_false_words(raw):
    assert _with(enabled=raw).enabled is False


@pytest.mark.parametrize("raw", ["maybe", "2", "", "none", 2])
def test_bad_bools_are_refused(raw):
    with pytest.raises(SettingsKeyError, match="'enabled'.*not a boolean"):
        _with(enabled=raw)


def test_tuple_from_comma_separated_text():
    assert _with(extent_m="0.3,0.3,0.3").extent_m == (0.3, 0.3, 0.3)
    assert _with(extent_m=" 0.1, 0.2 ,0.3").extent_m == (0.1, 0.2, 0.3)


def test_tuple_from_a_files_list():
    data = json.loads('{"extent_m": [0.5, 1, 0.25]}')
    got = with_overrides(WidgetSettings(), data, "widget").extent_m
    assert got == (0.5, 1.0, 0.25)
    assert isinstance(got, tuple) and all(isinstance(v, float) for v in got)


@pytest.mark.parametrize("raw", ["0.3,0.3", "0.3,0.3,0.3,0.3", [0.3, 0.3]])
def test_tuple_of_the_wrong_length_is_refused(raw):
    with pytest.raises(SettingsKeyError, match="'extent_m'.*expected 3 comma-separated values"):
        _with(extent_m=raw)


def test_tuple_with_a_bad_item_is_refused():
    with pytest.raises(SettingsKeyError, match="'extent_m'"):
        _with(extent_m="0.3,x,0.3")
    with pytest.raises(SettingsKeyError, match="'extent_m'.*not a finite number"):
        _with(extent_m="0.3,inf,0.3")


def test_variable_length_tuple():
    assert _with(ids="4,5,6").ids == (4, 5, 6)
    assert _with(ids="9").ids == (9,)
    assert _with(ids=[1, 2]).ids == (1, 2)
    with pytest.raises(SettingsKeyError, match="'ids'"):
        _with(ids="1,2.5")


@pytest.mark.parametrize("raw", ["none", "None", "NONE", "null", None])
def test_optional_fields_take_none(raw):
    s = with_overrides(WidgetSettings(limit_m=2.0, retries=3), {"limit_m": raw, "retries": raw}, "widget")
    assert s.limit_m is None and s.retries is None


def test_optional_fields_take_values():
    s = _with(limit_m="2.5", retries="3")
    assert s.limit_m == 2.5 and s.retries == 3
    with pytest.raises(SettingsKeyError, match="'limit_m'.*not a finite number"):
        _with(limit_m="inf")
    with pytest.raises(SettingsKeyError, match="'retries'"):
        _with(retries="1.5")


def test_str_fields():
    assert _with(label="blue").label == "blue"
    assert _with(label=5).label == "5"


def test_unknown_key_is_refused_naming_it_and_the_known_keys():
    with pytest.raises(SettingsKeyError) as err:
        _with(size_m="1", colour="red")
    message = str(err.value)
    known = "count, enabled, extent_m, ids, label, limit_m, retries, size_m"
    assert message == f"widget: unknown setting 'colour'; known: {known}"
    assert err.value.message == message


def test_unknown_key_of_settings_with_no_fields():
    with pytest.raises(SettingsKeyError, match="gadget: unknown setting 'x'; known: none"):
        with_overrides(NoSettings(), {"x": "1"}, "gadget")


def test_post_init_errors_surface_as_settings_key_error():
    with pytest.raises(SettingsKeyError, match="widget: size_m must be >= 0"):
        _with(size_m="-1")


def test_settings_key_error_is_a_key_error_that_prints_plainly():
    err = SettingsKeyError("widget: unknown setting 'x'")
    assert isinstance(err, KeyError)
    assert str(err) == "widget: unknown setting 'x'"  # no quotes round it, unlike a plain KeyError


def test_fields_of_unsupported_types_are_refused():
    with pytest.raises(SettingsKeyError, match="'names'.*cannot set a field"):
        with_overrides(UnsupportedSettings(), {"names": "a,b"}, "odd")
    with pytest.raises(SettingsKeyError, match="'weights'.*cannot set a field"):
        with_overrides(UnsupportedSettings(), {"weights": "a"}, "odd")


def test_overrides_do_not_change_the_given_settings():
    base = WidgetSettings()
    with_overrides(base, {"size_m": "4"}, "widget")
    assert base.size_m == 1.0


def test_parse_value_directly():
    assert parse_value("3", int) == 3
    assert parse_value("0.5,2", tuple[float, float]) == (0.5, 2.0)
    assert parse_value("null", float | None) is None
    with pytest.raises(ValueError):
        parse_value("1.5", int)


# -- settings_dict -----------------------------------------------------------------------------------


def test_settings_dict_turns_tuples_into_lists():
    d = settings_dict(WidgetSettings(extent_m=(0.1, 0.2, 0.3), ids=(4, 5)))
    assert d == {
        "size_m": 1.0,
        "count": 2,
        "enabled": False,
        "extent_m": [0.1, 0.2, 0.3],
        "ids": [4, 5],
        "limit_m": None,
        "retries": None,
        "label": "w",
    }
    assert json.loads(json.dumps(d)) == d
    assert list(d) == ["size_m", "count", "enabled", "extent_m", "ids", "limit_m", "retries", "label"]


def test_settings_dict_of_no_settings_is_empty():
    assert settings_dict(NoSettings()) == {}
