"""The validation spec of the wire messages: limits, field specs, the ``Message`` base and its codec.

Every payload is a msgpack map ``{"v": 1, "k": <kind>, <field>: <value>, ...}`` holding exactly the fields
of its dataclass. Arrays travel as ``{"shape": [..], "data": <raw little-endian float32 bytes>}``, never as
lists of floats; decoded arrays are read-only zero-copy views of the payload. Vectors and poses travel as
short lists: poses are ``(x, y, yaw)`` in metres/radians, goals ``(x, y, z)`` in metres.

``decode`` raises ``MessageError`` (a ValueError) and nothing else for any bad input: not msgpack or
truncated, not a map, missing or wrong schema version or kind, unknown or missing fields, wrong types
(a bool is never a number), non-finite numbers, wrong array shapes, sizes over the limits, invalid robot
names. A field declared optional (``_f(spec, optional=True)``) may be absent: it reads as None, and it is
left out of the payload while None. The same checks run when a message is constructed, so an encoded
message is always decodable.
``MessageError.reason`` is a short stable category (safe to count by); ``detail`` carries specifics.

The messages themselves are declared in ``definitions``; this module knows nothing of any one of them.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import field, fields
from typing import Any, ClassVar, NamedTuple, Self

import msgpack
import numpy as np

from shared.bus.keys import is_valid_name
from shared.geometry import Pose2D

SCHEMA_VERSION = 1
MAX_PAYLOAD_BYTES = 32 * 1024 * 1024
MAX_CLOUD_POINTS = 20000
MAX_DEPTH_SIDE_PX = 4096
MAX_DEPTH_PIXELS = 2_000_000
MAX_ROBOTS = 64
MAX_TEXT_CHARS = 256
MAX_METRICS_CHARS = 1_000_000
MAX_ROUTE_POINTS = 256  # points of a goal's route (a pruned path has a few dozen at most)
MAX_INT = 2**63 - 1
MODES = ("server", "local", "manual", "idle", "done")

Vec3 = tuple[float, float, float]


class MessageError(ValueError):
    """A payload or field value is not a valid message; ``reason`` is a short, stable category."""

    def __init__(self, reason: str, detail: str = "") -> None:
        super().__init__(f"{reason} ({detail})" if detail else reason)
        self.reason = reason
        self.detail = detail


class _Spec:
    """How one field is checked, written to and read from the wire."""

    def check(self, value: Any, path: str) -> Any:
        """Validate a Python-side value and return its normalised form."""
        return value

    def to_wire(self, value: Any) -> Any:
        """Return the msgpack-able form of a checked value."""
        return value

    def from_wire(self, obj: Any, path: str) -> Any:
        """Turn a decoded msgpack object into a value for ``check`` (structural checks only)."""
        return obj


def _is_bool(value: Any) -> bool:
    """Return True for Python and numpy booleans."""
    return isinstance(value, bool | np.bool_)


class _Float(_Spec):
    """A finite real number, optionally bounded below."""

    def __init__(self, min_value: float | None = None) -> None:
        self.min_value = min_value

    def check(self, value: Any, path: str) -> float:
        """Return ``value`` as a finite float within bounds."""
        if _is_bool(value) or not isinstance(value, numbers.Real):
            raise MessageError(f"{path}: not a number", type(value).__name__)
        try:
            out = float(value)
        except (OverflowError, ValueError) as exc:
            raise MessageError(f"{path}: not finite") from exc
        if not math.isfinite(out):
            raise MessageError(f"{path}: not finite")
        if self.min_value is not None and out < self.min_value:
            raise MessageError(f"{path}: below minimum", f"{out} < {self.min_value}")
        return out


class _Int(_Spec):
    """An integer (not a bool) within [min_value, MAX_INT]."""

    def __init__(self, min_value: int = 0) -> None:
        self.min_value = min_value

    def check(self, value: Any, path: str) -> int:
        """Return ``value`` as an int within bounds."""
        if _is_bool(value) or not isinstance(value, int | np.integer):
            raise MessageError(f"{path}: not an integer", type(value).__name__)
        out = int(value)
        if not self.min_value <= out <= MAX_INT:
            raise MessageError(f"{path}: out of range", str(out))
        return out


class _Bool(_Spec):
    """A strict boolean."""

    def check(self, value: Any, path: str) -> bool:
        """Return ``value`` if it is a boolean."""
        if not _is_bool(value):
            raise MessageError(f"{path}: not a bool", type(value).__name__)
        return bool(value)


class _Str(_Spec):
    """A short string, optionally one of fixed choices."""

    def __init__(self, choices: Sequence[str] | None = None, max_chars: int = MAX_TEXT_CHARS) -> None:
        self.choices = tuple(choices) if choices is not None else None
        self.max_chars = max_chars

    def check(self, value: Any, path: str) -> str:
        """Return ``value`` if it is an allowed string."""
        if not isinstance(value, str):
            raise MessageError(f"{path}: not a string", type(value).__name__)
        if len(value) > self.max_chars:
            raise MessageError(f"{path}: string too long", str(len(value)))
        if self.choices is not None and value not in self.choices:
            raise MessageError(f"{path}: not one of {'/'.join(self.choices)}", value[:40])
        return value


class _Name(_Spec):
    """A robot name ([a-z0-9][a-z0-9_-]{0,31})."""

    def check(self, value: Any, path: str) -> str:
        """Return ``value`` if it is a valid robot name."""
        if not is_valid_name(value):
            raise MessageError(f"{path}: invalid robot name", repr(value)[:40])
        return value


class _Vec(_Spec):
    """A fixed-length tuple of finite floats (a Pose2D is accepted for length 3)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.item = _Float()

    def check(self, value: Any, path: str) -> tuple[float, ...]:
        """Return ``value`` as a tuple of ``n`` finite floats."""
        if isinstance(value, Pose2D) and self.n == 3:
            value = value.as_tuple()
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if not isinstance(value, list | tuple) or len(value) != self.n:
            raise MessageError(f"{path}: not a vector of {self.n}", type(value).__name__)
        return tuple(self.item.check(v, path) for v in value)

    def to_wire(self, value: tuple[float, ...]) -> list[float]:
        """Write as a list."""
        return list(value)

    def from_wire(self, obj: Any, path: str) -> Any:
        """Accept only a msgpack array."""
        if not isinstance(obj, list):
            raise MessageError(f"{path}: not a vector of {self.n}", type(obj).__name__)
        return obj


class _Optional(_Spec):
    """None or a value of the inner spec."""

    def __init__(self, inner: _Spec) -> None:
        self.inner = inner

    def check(self, value: Any, path: str) -> Any:
        """Return None or the inner-checked value."""
        return None if value is None else self.inner.check(value, path)

    def to_wire(self, value: Any) -> Any:
        """Write None or the inner wire form."""
        return None if value is None else self.inner.to_wire(value)

    def from_wire(self, obj: Any, path: str) -> Any:
        """Read None or the inner wire form."""
        return None if obj is None else self.inner.from_wire(obj, path)


class _Array(_Spec):
    """A float32 array of fixed rank; ``cols`` fixes the last axis, ``nonneg`` forbids negatives."""

    def __init__(self, ndim: int, cols: int | None = None, nonneg: bool = False, max_side: int = 1 << 24):
        self.ndim = ndim
        self.cols = cols
        self.nonneg = nonneg
        self.max_side = max_side

    def check(self, value: Any, path: str) -> np.ndarray:
        """Return ``value`` as a read-only, C-contiguous little-endian float32 array."""
        try:
            with np.errstate(all="ignore"):
                arr = np.ascontiguousarray(value, dtype="<f4").view()
        except (TypeError, ValueError) as exc:
            raise MessageError(f"{path}: not a float array") from exc
        self._check_shape(arr.shape, path)
        if not np.isfinite(arr).all():
            raise MessageError(f"{path}: not finite")
        if self.nonneg and (arr < 0).any():
            raise MessageError(f"{path}: negative value")
        arr.flags.writeable = False
        return arr

    def _check_shape(self, shape: tuple[int, ...], path: str) -> None:
        """Raise MessageError unless ``shape`` has the right rank and last axis."""
        if len(shape) != self.ndim:
            raise MessageError(f"{path}: wrong array rank", str(shape))
        if self.cols is not None and shape[-1] != self.cols:
            raise MessageError(f"{path}: wrong array shape", str(shape))
        if any(d > self.max_side for d in shape):
            raise MessageError(f"{path}: array too large", str(shape))

    def to_wire(self, value: np.ndarray) -> dict[str, Any]:
        """Write shape and raw little-endian bytes."""
        return {"shape": list(value.shape), "data": value.tobytes()}

    def from_wire(self, obj: Any, path: str) -> np.ndarray:
        """Read a {"shape", "data"} map into a zero-copy float32 view."""
        if not isinstance(obj, dict) or set(obj) != {"shape", "data"}:
            raise MessageError(f"{path}: not an array map")
        shape, data = obj["shape"], obj["data"]
        if not isinstance(shape, list) or not all(isinstance(d, int) and not _is_bool(d) for d in shape):
            raise MessageError(f"{path}: bad array shape")
        if any(d < 0 for d in shape):
            raise MessageError(f"{path}: bad array shape")
        self._check_shape(tuple(shape), path)
        if not isinstance(data, bytes) or len(data) != 4 * math.prod(shape):
            raise MessageError(f"{path}: array data size does not match shape")
        return np.frombuffer(data, dtype="<f4").reshape(shape)


class _NameMap(_Spec):
    """A map robot name -> inner value, at most MAX_ROBOTS entries."""

    def __init__(self, inner: _Spec) -> None:
        self.inner = inner
        self.name = _Name()

    def check(self, value: Any, path: str) -> dict[str, Any]:
        """Return a checked dict."""
        if not isinstance(value, Mapping):
            raise MessageError(f"{path}: not a map", type(value).__name__)
        if len(value) > MAX_ROBOTS:
            raise MessageError(f"{path}: too many robots", str(len(value)))
        return {self.name.check(k, path): self.inner.check(v, f"{path}[]") for k, v in value.items()}

    def to_wire(self, value: dict[str, Any]) -> dict[str, Any]:
        """Write each value in wire form."""
        return {k: self.inner.to_wire(v) for k, v in value.items()}

    def from_wire(self, obj: Any, path: str) -> dict[str, Any]:
        """Read each value from wire form."""
        if not isinstance(obj, dict):
            raise MessageError(f"{path}: not a map", type(obj).__name__)
        if len(obj) > MAX_ROBOTS:
            raise MessageError(f"{path}: too many robots", str(len(obj)))
        return {k: self.inner.from_wire(v, f"{path}[]") for k, v in obj.items()}


class _NameList(_Spec):
    """A list of distinct robot names, at most MAX_ROBOTS."""

    def check(self, value: Any, path: str) -> tuple[str, ...]:
        """Return a tuple of distinct valid names."""
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise MessageError(f"{path}: not a list", type(value).__name__)
        if len(value) > MAX_ROBOTS:
            raise MessageError(f"{path}: too many robots", str(len(value)))
        names = tuple(_Name().check(v, path) for v in value)
        if len(set(names)) != len(names):
            raise MessageError(f"{path}: duplicate robot name")
        return names

    def to_wire(self, value: tuple[str, ...]) -> list[str]:
        """Write as a list."""
        return list(value)

    def from_wire(self, obj: Any, path: str) -> Any:
        """Accept only a msgpack array."""
        if not isinstance(obj, list):
            raise MessageError(f"{path}: not a list", type(obj).__name__)
        return obj


class RobotTruth(NamedTuple):
    """One robot's true state in the world frame, as published by the simulator."""

    x: float
    y: float
    yaw: float
    v_mps: float
    w_radps: float
    a_mps2: float
    collisions: int


class _Truth(_Spec):
    """A RobotTruth record, on the wire a list of 7."""

    _items: ClassVar[tuple[_Spec, ...]] = (_Float(),) * 6 + (_Int(),)

    def check(self, value: Any, path: str) -> RobotTruth:
        """Return a checked RobotTruth."""
        if not isinstance(value, list | tuple) or len(value) != len(self._items):
            raise MessageError(f"{path}: not a truth record of 7", type(value).__name__)
        return RobotTruth(*(spec.check(v, path) for spec, v in zip(self._items, value, strict=True)))

    def to_wire(self, value: RobotTruth) -> list[Any]:
        """Write as a list."""
        return list(value)

    def from_wire(self, obj: Any, path: str) -> Any:
        """Accept only a msgpack array."""
        if not isinstance(obj, list):
            raise MessageError(f"{path}: not a truth record of 7", type(obj).__name__)
        return obj


def _f(spec: _Spec, optional: bool = False, **kwargs: Any) -> Any:
    """Declare a dataclass field with its wire spec. An ``optional`` field defaults to None, may be absent
    from a payload (it then reads as None) and is left out of the payload while None, so a message that
    does not use it keeps the bytes it had before the field existed."""
    if optional:
        return field(default=None, metadata={"spec": _Optional(spec), "optional": True}, **kwargs)
    return field(metadata={"spec": spec}, **kwargs)


def _is_optional(f: Any) -> bool:
    """Return True for a field declared with ``_f(..., optional=True)``."""
    return bool(f.metadata.get("optional", False))


_NAME = _Name()
_STAMP = _Float(min_value=0.0)
_NUM = _Float()
_POSE = _Vec(3)
_VEC3 = _Vec(3)
_OPT_VEC3 = _Optional(_Vec(3))


def _unpack(data: Any) -> Any:
    """Unpack one msgpack object from ``data`` or raise MessageError."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise MessageError("payload is not bytes", type(data).__name__)
    if len(data) > MAX_PAYLOAD_BYTES:
        raise MessageError("payload too large", str(len(data)))
    try:
        return msgpack.unpackb(bytes(data), raw=False, use_list=True, strict_map_key=True)
    except Exception as exc:
        raise MessageError("not msgpack (or truncated)", type(exc).__name__) from exc


class _WireField(NamedTuple):
    """A message field as the codec uses it: name, spec, error path, optional."""

    name: str
    spec: _Spec
    path: str
    optional: bool


class Message:
    """Base of all wire messages: validation on construction, ``encode`` and ``decode``."""

    KIND: ClassVar[str] = ""
    __hash__ = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        for f in self._wire_fields():
            object.__setattr__(self, f.name, f.spec.check(getattr(self, f.name), f.path))
        self._validate()

    @classmethod
    def _wire_fields(cls) -> tuple[_WireField, ...]:
        """Return the class's fields with their specs, once per class (``dataclasses.fields`` and the paths
        cost a tenth of an 8-robot in-process episode when formed for every message)."""
        cached = cls.__dict__.get("_wire_fields_cache")
        if cached is None:
            cached = tuple(
                _WireField(f.name, f.metadata["spec"], f"{cls.KIND}.{f.name}", _is_optional(f))
                for f in fields(cls)  # type: ignore[arg-type]
            )
            type.__setattr__(cls, "_wire_fields_cache", cached)
        return cached

    def _validate(self) -> None:
        """Cross-field checks; raise MessageError."""

    def encode(self) -> bytes:
        """Return the msgpack payload."""
        body: dict[str, Any] = {"v": SCHEMA_VERSION, "k": self.KIND}
        for f in self._wire_fields():
            value = getattr(self, f.name)
            if value is None and f.optional:
                continue  # absent reads as None: old payloads and old decoders stay valid
            body[f.name] = f.spec.to_wire(value)
        return msgpack.packb(body, use_bin_type=True)

    @classmethod
    def decode(cls, data: bytes) -> Self:
        """Parse and validate a payload; raise MessageError for anything wrong."""
        obj = _unpack(data)
        if not isinstance(obj, dict):
            raise MessageError("not a map", type(obj).__name__)
        cls._check_header(obj)
        specs = {f.name: f.spec for f in cls._wire_fields()}
        optional = {f.name for f in cls._wire_fields() if f.optional}
        unknown = set(obj) - set(specs) - {"v", "k"}
        if unknown:
            raise MessageError(f"{cls.KIND}: unknown field", repr(sorted(map(str, unknown)))[:80])
        missing = set(specs) - set(obj) - optional
        if missing:
            raise MessageError(f"{cls.KIND}: missing field", repr(sorted(missing)))
        path = f"{cls.KIND}."
        return cls(
            **{name: spec.from_wire(obj[name], path + name) for name, spec in specs.items() if name in obj}
        )

    @classmethod
    def _check_header(cls, obj: dict[str, Any]) -> None:
        """Check the schema version and kind."""
        if "v" not in obj:
            raise MessageError("missing schema version")
        version = obj["v"]
        if type(version) is not int or version != SCHEMA_VERSION:
            raise MessageError("wrong schema version", repr(version)[:40])
        if obj.get("k") != cls.KIND:
            raise MessageError(f"wrong message kind (expected {cls.KIND})", repr(obj.get("k"))[:40])

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))  # type: ignore[arg-type]


def _same(a: Any, b: Any) -> bool:
    """Field equality that also compares numpy arrays (shape and values)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and np.array_equal(a, b)
    return a == b
