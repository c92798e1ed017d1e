"""Configuration files: where they live, how they are read, how ``--set`` overrides them.

The resolved configuration of a run is one nested ``dict`` (printed whole into ``run.json``);
``--set KEY=VALUE`` addresses any of its values by the dotted key under which run.json prints
it. Typed dataclasses are built from its sections by the modules that own them; this module
only knows files and dictionaries.
"""

from __future__ import annotations

import copy
import os
import stat
from dataclasses import field
from dataclasses import fields as dataclass_fields
from pathlib import Path
from typing import Any, Callable, ClassVar, Iterable, Mapping

import yaml

from .errors import ConfigError, RavsError

PACKAGE_DIR = Path(__file__).resolve().parent
CONFIG_DIR = PACKAGE_DIR / "configs"
URDF_DIR = PACKAGE_DIR / "urdf"
YAML_SUFFIXES = (".yaml", ".yml")


def load_yaml(path: str | Path, what: str = "file") -> dict[str, Any]:
    """Read a YAML mapping from ``path`` (UTF-8 text).

    Raises:
        ConfigError: the file is missing or a folder, not UTF-8 text, not valid YAML, or not a
            mapping; the one-line message names the file (and the line of the problem).
    """
    p = Path(path)
    refuse_folder(p, what, YAML_SUFFIXES)
    if file_kind(p, what) != "file":
        raise ConfigError(f"{what} not found: {p}")
    text = _utf8_text(p, what)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{what} {p} is not valid YAML{_yaml_problem(exc, text)}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{what} {p} must hold a mapping, not {type(data).__name__}")
    return data


def refuse_folder(path: str | Path, what: str, suffixes: tuple[str, ...] = (),
                  error: type[RavsError] = ConfigError) -> None:
    """Refuse a folder given where a file is expected, saying so rather than "not found".

    Args:
        what: the file's name in the message (``limits file``, ``URDF``...).
        suffixes: the file's expected endings; up to three files of the folder with one are named.
        error: the error class to raise.

    Raises:
        error: ``path`` is a folder.
    """
    p = Path(path).expanduser()
    if file_kind(p, what, error) != "folder":
        return
    try:
        inside = sorted(f.name for f in p.iterdir() if f.is_file() and f.suffix in suffixes)[:3]
    except OSError:  # an unreadable folder: say what it is all the same
        inside = []
    hint = f" (it holds {', '.join(inside)})" if inside else ""
    raise error(f"{what} {p} is a folder, not a file: give the path of the file itself{hint}")


def file_kind(path: str | Path, what: str, error: type[RavsError] = ConfigError) -> str | None:
    """``'file'``, ``'folder'`` or ``'other'`` for what is at ``path`` (``~`` expanded), None if
    nothing is (or the path holds a NUL byte, so nothing can be).

    Raises:
        error: the system refuses the path itself (a name too long, a folder without
            permission), naming it as ``what`` and the path (cut short if long).
    """
    try:
        mode = os.stat(Path(path).expanduser()).st_mode
    except (FileNotFoundError, NotADirectoryError, ValueError):
        return None
    except OSError as exc:
        raise error(f"{what} {shown_path(path)}: the path cannot be used ({exc.strerror or exc}); give an existing path") from None
    if stat.S_ISDIR(mode):
        return "folder"
    return "file" if stat.S_ISREG(mode) else "other"


def shown_path(path: str | Path, longest: int = 100) -> str:
    """``path`` for a message: as given, or its first 60 characters and its length if longer
    than ``longest`` characters."""
    s = str(path)
    return s if len(s) <= longest else f"{s[:60]}... ({len(s)} characters)"


#: The largest configuration file read (bytes): a robot, camera, task or limits YAML is a few kB.
MAX_CONFIG_BYTES = 16 * 1024 * 1024


def _utf8_text(path: Path, what: str = "file") -> str:
    """The contents of the file ``path``, decoded as UTF-8.

    Raises:
        ConfigError: the file cannot be read, is larger than :data:`MAX_CONFIG_BYTES`, holds
            binary data, or is text in another encoding (e.g. a Latin-1 comment); the message
            names the file and, for a byte that is not UTF-8, its offset (bytes from the start)
            and line.
    """
    try:
        size = path.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise ConfigError(f"{what} {path} is {size / 2**20:.0f} MiB: a configuration file is at most "
                              f"{MAX_CONFIG_BYTES // 2**20} MiB (is it the right file?)")
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{what} {path} cannot be read: {exc.strerror or exc}") from None
    if _looks_binary(raw):
        raise ConfigError(f"{what} {path} is binary data, not UTF-8 text: give the YAML file itself, saved as UTF-8")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ConfigError(f"{what} {path} is not UTF-8 text: byte 0x{raw[exc.start]:02x} at offset {exc.start} "
                          f"(line {line}) is not UTF-8; save it as UTF-8") from None


def _looks_binary(raw: bytes) -> bool:
    """True if ``raw`` looks like binary data rather than text: a NUL byte, or more than 5 % of
    control bytes other than tab, line feed and carriage return in its first 4 KiB."""
    head = raw[:4096]
    controls = sum(1 for b in head if (b < 0x20 and b not in (0x09, 0x0A, 0x0D)) or b == 0x7F)
    return b"\x00" in head or controls > 0.05 * len(head)


def _yaml_problem(exc: yaml.YAMLError, text: str) -> str:
    """`` (line N): what is wrong`` for a PyYAML error on ``text``, on one line."""
    if isinstance(exc, yaml.reader.ReaderError):  # a control character: its position is in characters
        line = text.count("\n", 0, exc.position) + 1
        return f" (line {line}): character #x{exc.character:02x} is not allowed in YAML text; remove it"
    mark = getattr(exc, "problem_mark", None)
    where = f" (line {mark.line + 1})" if mark is not None else ""
    problem = (getattr(exc, "problem", None) or str(exc)).strip()
    return f"{where}: {problem.splitlines()[0] if problem else type(exc).__name__}"


def available(kind: str) -> list[str]:
    """Names of the packaged configurations of ``kind`` (``robots``, ``cameras``, ``tasks``, ``planner``)."""
    return sorted(p.stem for p in (CONFIG_DIR / kind).glob("*.yaml"))


def load_named(kind: str, name_or_path: str) -> dict[str, Any]:
    """Load a packaged configuration by name, or any YAML file by path.

    Raises:
        ConfigError: neither a packaged name nor an existing file (a folder is named as one);
            the message lists the names.
    """
    p = Path(name_or_path)
    singular = kind[:-1] if kind.endswith("s") else kind
    if p.suffix in YAML_SUFFIXES or file_kind(p, f"{singular} file") == "file":
        return load_yaml(p, what=f"{singular} file")
    packaged = CONFIG_DIR / kind / f"{name_or_path}.yaml"
    if file_kind(packaged, singular) == "file":
        return load_yaml(packaged, what=f"{kind} config")
    refuse_folder(p, f"{singular} file", YAML_SUFFIXES)
    raise ConfigError(f"unknown {singular} '{name_or_path}' (known: {', '.join(available(kind))})")


def deep_merge(base: Mapping[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """Recursive merge: values of ``update`` win; nested mappings are merged key by key."""
    out = copy.deepcopy(dict(base))
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def apply_overrides(config: dict[str, Any], assignments: Iterable[str]) -> dict[str, Any]:
    """Apply ``KEY=VALUE`` strings (dotted keys, YAML values) to a copy of ``config``.

    The key must already exist in the resolved configuration (a typo is an error, not a new
    key), except below a mapping that is documented as open (``robot.joints``, ``robot.lock``).

    Raises:
        ConfigError: malformed assignment or unknown key; the message names it.
    """
    out = copy.deepcopy(config)
    for item in assignments:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE")
        key, raw = item.split("=", 1)
        key = key.strip()
        try:
            value = yaml.safe_load(raw) if raw.strip() != "" else ""
        except yaml.YAMLError:
            raise ConfigError(f"--set {key}: cannot parse value {raw!r}") from None
        parts = key.split(".")
        node: Any = out
        for i, part in enumerate(parts[:-1]):
            if not isinstance(node, dict) or part not in node or not isinstance(node[part], dict):
                raise ConfigError(f"--set {key}: unknown key '{'.'.join(parts[: i + 1])}'")
            node = node[part]
        leaf = parts[-1]
        open_maps = {"robot.joints", "robot.lock"}
        parent = ".".join(parts[:-1])
        if leaf not in node and parent not in open_maps:
            known = ", ".join(sorted(node)) if isinstance(node, dict) else ""
            raise ConfigError(f"--set {key}: unknown key (known here: {known})")
        if len(parts) == 1:
            _check_section_value(key, node.get(leaf))
        node[leaf] = value
    return out


def _check_section_value(key: str, old: Any) -> None:
    """Refuse ``--set SECTION=VALUE``, which would replace a whole section of the configuration
    (``--set sim=nan`` or ``--set sim={}``, which loses ``sim.T_R``) rather than one of its values."""
    if isinstance(old, dict):
        keys = ", ".join(sorted(map(str, old)))
        raise ConfigError(f"--set {key}: a whole section cannot be replaced; set one of its keys ({keys}), "
                          f"e.g. --set {key}.{next(iter(old), 'KEY')}=VALUE")


def check_keys(section: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    """Refuse keys a section does not know (a misspelt key is an error, not a silent default)."""
    unknown = sorted(set(section) - set(allowed))
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)} (allowed: {', '.join(sorted(allowed))})")


def positive(value: Any, where: str, allow_zero: bool = False) -> float:
    """``value`` as a finite positive float (or non-negative with ``allow_zero``)."""
    v = number(value, where)
    if v < 0 or (v == 0 and not allow_zero):
        raise ConfigError(f"{where}: must be {'non-negative' if allow_zero else 'positive'}, got {value!r}")
    return v


def number(value: Any, where: str) -> float:
    """``value`` as a finite float."""
    if isinstance(value, bool):
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: expected a number, got {value!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise ConfigError(f"{where}: must be finite, got {value!r}")
    return v


def integer(value: Any, where: str, minimum: int | None = None, maximum: int | None = None, why: str = "") -> int:
    """``value`` as an int (not a bool, not a float with a fraction), at least ``minimum`` and at
    most ``maximum``; ``why`` follows the upper bound in the message (its unit and reason)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where}: expected an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ConfigError(f"{where}: must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{where}: must be at most {maximum}{' ' + why if why else ''}, got {value}")
    return value


def mapping(value: Any, where: str) -> Mapping[str, Any]:
    """``value`` if it is a mapping (a YAML section)."""
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where}: expected a mapping of keys to values, got {value!r}")
    return value


def numbers(value: Any, where: str, n: int | None = None) -> list[float]:
    """``value`` as a list of finite floats (of length ``n`` if given)."""
    if not isinstance(value, (list, tuple)):
        raise ConfigError(f"{where}: expected a list of numbers, got {value!r}")
    if n is not None and len(value) != n:
        raise ConfigError(f"{where}: expected {n} numbers, got {len(value)}")
    return [number(v, f"{where}[{i}]") for i, v in enumerate(value)]


# --- typed parameter sections -------------------------------------------------------------

Check = Callable[[Any, str], Any]


def non_negative(value: Any, where: str) -> float:
    """``value`` as a finite float ≥ 0."""
    return positive(value, where, allow_zero=True)


def at_least(minimum: int) -> Check:
    """A check: an integer (not a bool) of at least ``minimum``."""
    def check(value: Any, where: str) -> int:
        return integer(value, where, minimum=minimum)
    return check


def between(minimum: int, maximum: int, why: str = "") -> Check:
    """A check: an integer (not a bool) from ``minimum`` to ``maximum``; ``why`` is said after the
    upper bound when a value is above it."""
    def check(value: Any, where: str) -> int:
        return integer(value, where, minimum=minimum, maximum=maximum, why=why)
    return check


def boolean(value: Any, where: str) -> bool:
    """``value`` if it is exactly true or false: what YAML reads as a boolean (``true``/``false``,
    ``True``, ``yes``/``no``, ``on``/``off``...), not 1, not a string such as 'flase'."""
    if not isinstance(value, bool):
        raise ConfigError(f"{where}: expected true or false, got {value!r}")
    return value


def optional(check: Check) -> Check:
    """A check that lets None through (None: decided later, e.g. by a weights file)."""
    def opt(value: Any, where: str) -> Any:
        return None if value is None else check(value, where)
    return opt


def tuple_of(n: int, check: Check = number) -> Check:
    """A check: a list of ``n`` values, each passing ``check``, as a tuple."""
    def tup(value: Any, where: str) -> tuple:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise ConfigError(f"{where}: expected a list of {n} values, got {value!r}")
        return tuple(check(v, f"{where}[{i}]") for i, v in enumerate(value))
    return tup


def param(default: Any, check: Check) -> Any:
    """A field of a :class:`Params` section: its default and the check its configured value passes."""
    return field(default=default, metadata={"check": check})


class Params:
    """Base of the frozen parameter dataclasses read from one configuration section.

    Each field is declared with :func:`param` (default and check); :meth:`from_config` refuses
    unknown keys, checks every given value under its dotted name and keeps the defaults of the
    others. Cross-field rules go in ``__post_init__`` and raise :class:`ConfigError`.
    ``SECTION`` is the dotted name errors use by default.
    """

    SECTION: ClassVar[str] = ""

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any] | None, where: str | None = None):
        where = where or cls.SECTION
        cfg = mapping({} if cfg is None else cfg, where)
        fields_ = {f.name: f for f in dataclass_fields(cls)}  # type: ignore[arg-type]
        check_keys(cfg, fields_, where)
        values = {name: f.metadata["check"](cfg[name], f"{where}.{name}") for name, f in fields_.items()
                  if name in cfg and "check" in f.metadata}
        return cls(**values)

    def as_config(self) -> dict[str, Any]:
        """The effective values as a plain mapping (tuples as lists), as run.json prints them."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclass_fields(self)}  # type: ignore[arg-type]


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Params):
        return value.as_config()
    return value
