"""Strict YAML -> frozen dataclasses, with file:line in every error.

Any frozen dataclass is a schema: YAML keys are its field names, nested dataclasses
are nested mappings, `tuple[X, ...]` is a list, `Literal[...]` an enumeration,
`X | None` optional. Unknown keys, wrong types, missing required keys, duplicate
keys, tabs in the indentation and values a dataclass's __post_init__ rejects all
raise `ConfigError` naming the file, the line and the dotted key; every error of a
file at once (`.errors`, sorted by line). yaml.safe_load semantics only (YAML 1.1).

__post_init__ convention: raise ValueError("FIELD: what is wrong") with FIELD one of the
dataclass's fields or a dotted path below it ("faults.3.start_s: ..."), so the error points
at that key's line. Overrides (`apply_override`, `--set key=value`) edit the parsed data
before conversion and are validated like the file (errors say `--set`). Hostile input is
bounded: MAX_FILE_BYTES, MAX_NODES (alias expansions counted), MAX_DEPTH; non-standard tags
are refused. The rules in full: docs/scenarios.md, "How the strict loader works".
"""
from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import re
import stat
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

import yaml

OVERRIDE_SOURCE = "--set"
_DOTTED = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))*$")
_KEY_ON_LINE = re.compile(r"^\s*(?:-\s+)?([A-Za-z_][A-Za-z0-9_]*)\s*:")
_LOOKS_NUMERIC = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

MAX_FILE_BYTES = 1 << 20      # 1 MiB: the largest example scenario is a few KiB
MAX_NODES = 100_000           # YAML nodes constructed, alias and merge expansions included
MAX_DEPTH = 64                # nesting of mappings and lists
_STANDARD_TAGS = {"tag:yaml.org,2002:" + t for t in ("str", "int", "float", "bool", "null",
                                                     "timestamp", "map", "seq")}
_TIMESTAMP_TAG = "tag:yaml.org,2002:timestamp"


class ConfigError(ValueError):
    """Bad configuration. str() is 'file:line: key: what is wrong'; for several errors
    (`errors`, sorted by line) one such line per error, joined by newlines. `where`,
    `key` and `message` are those of the first error."""

    def __init__(self, where: str, key: str, message: str,
                 errors: "list[ConfigError] | None" = None):
        self.where, self.key, self.message = where, key, message
        self.errors: list[ConfigError] = list(errors) if errors else [self]
        super().__init__("\n".join(e.text for e in self.errors) if errors else self.text)

    @property
    def text(self) -> str:
        """This error's own line (without the others)."""
        w, k, m = self.where, self.key, self.message
        return f"{w}: {k}: {m}" if k else f"{w}: {m}"

    @property
    def line(self) -> int | None:
        """The line number in `where` ('file:12' -> 12), None if there is none."""
        head, _, tail = self.where.rpartition(":")
        return int(tail) if head and tail.isdigit() else None

    @classmethod
    def of(cls, errors: "list[ConfigError]") -> "ConfigError":
        """One ConfigError holding all of `errors` (each may hold several): duplicates
        dropped, sorted by line (errors without a line, e.g. '--set', after them)."""
        flat, seen = [], set()
        for e in errors:
            for one in e.errors:
                if one.text not in seen:
                    seen.add(one.text)
                    flat.append(one)
        flat.sort(key=lambda e: (e.line is None, e.line or 0))
        if len(flat) == 1:
            return flat[0]
        first = flat[0]
        return cls(first.where, first.key, first.message, flat)


class _Tree:
    """Plain data parsed from YAML plus the line of each dotted path."""

    def __init__(self, source: str):
        self.source = source
        self.lines: dict[tuple, str] = {}
        self.merged: dict[int, int] = {}
        self.nodes = 0                           # nodes constructed so far (MAX_NODES)
        self.overrides: dict[tuple, str] = {}    # path -> the --set assignment that gave it
        self.active: set[int] = set()            # ids of the collections being built

    def where(self, path: tuple) -> str:
        p = path
        while p not in self.lines and p:
            p = p[:-1]
        return self.lines.get(p, self.source)


def _tag_text(tag: str) -> str:
    std = "tag:yaml.org,2002:"
    return "!!" + tag[len(std):] if tag.startswith(std) else tag


def _too_many(tree: _Tree, path: tuple, what: str) -> ConfigError:
    # the expansion's own path (a5.0.3.3.7) means nothing to a user: name the top-level key
    top = path[:1]
    return ConfigError(tree.where(top), _dotted(top) or "(top level)",
                       f"too many aliases/nodes: {what} more than "
                       f"{MAX_NODES:,} YAML nodes once aliases and merges are expanded "
                       "(the limit of a scenario file; an alias bomb?)")


def _flat_size(node: yaml.MappingNode, memo: dict, line: str, path: tuple) -> int:
    """How many entries `node` has once its `<<` merges are flattened (without
    flattening: PyYAML would build the whole list first)."""
    got = memo.get(id(node))
    if got is not None:
        if got < 0:
            raise ConfigError(line, _dotted(path), "recursive alias (a node that contains itself)")
        return got
    memo[id(node)] = -1
    n = 0
    for knode, vnode in node.value:
        if knode.tag == "tag:yaml.org,2002:merge":
            subs = vnode.value if isinstance(vnode, yaml.SequenceNode) else [vnode]
            for sub in subs:
                n += _flat_size(sub, memo, line, path) if isinstance(sub, yaml.MappingNode) else 1
        else:
            n += 1
        if n > MAX_NODES:
            break
    memo[id(node)] = n
    return n


def _construct(node: yaml.Node, tree: _Tree, path: tuple, loader: yaml.SafeLoader,
               depth: int = 0):
    line = f"{tree.source}:{node.start_mark.line + 1}"
    tree.lines.setdefault(path, line)
    tree.nodes += 1
    if tree.nodes > MAX_NODES:
        raise _too_many(tree, path, "the document has")
    if id(node) in tree.active:
        raise ConfigError(line, _dotted(path), "recursive alias (a node that contains itself)")
    if depth >= MAX_DEPTH:
        raise ConfigError(tree.where(path[:1]), _dotted(path[:1]) or "(top level)",
                          f"nested more than {MAX_DEPTH} levels deep (the limit of a scenario file)")
    if node.tag not in _STANDARD_TAGS:
        raise ConfigError(line, _dotted(path), f"YAML tag {_tag_text(node.tag)} is not allowed "
                          "(only plain strings, numbers, booleans, null, mappings and lists)")
    if isinstance(node, yaml.MappingNode):
        if id(node) not in tree.merged:         # an aliased node is flattened once
            if _flat_size(node, {}, line, path) > MAX_NODES:
                raise _too_many(tree, path, "this mapping's merges (<<) give")
            n_own = len(node.value)
            loader.flatten_mapping(node)        # resolves `<<` merge keys (SafeLoader)
            tree.merged[id(node)] = len(node.value) - n_own   # merged entries come first
        n_merged = tree.merged[id(node)]
        entries = []
        first_line: dict = {}
        for idx, (knode, vnode) in enumerate(node.value):
            line = f"{tree.source}:{knode.start_mark.line + 1}"
            if not isinstance(knode, yaml.ScalarNode):
                raise ConfigError(line, _dotted(path), "keys must be plain strings, got a "
                                  + ("mapping" if isinstance(knode, yaml.MappingNode) else "list"))
            if knode.tag not in _STANDARD_TAGS:
                raise ConfigError(line, _dotted(path), f"YAML tag {_tag_text(knode.tag)} is not "
                                                       "allowed on a key")
            key = loader.construct_object(knode, deep=True)
            if not isinstance(key, str):
                hint = " (YAML 1.1 reads yes/no/on/off as booleans: quote it)" \
                    if isinstance(key, bool) else ""
                raise ConfigError(line, _dotted(path), f"keys must be strings, got {key!r}{hint}")
            if idx >= n_merged:
                if key in first_line:
                    raise ConfigError(line, _dotted(path + (key,)),
                                      f"duplicate key (first given at line {first_line[key]})")
                first_line[key] = knode.start_mark.line + 1
            entries.append((key, vnode, line))
        last = {key: i for i, (key, _, _) in enumerate(entries)}
        out: dict = {}
        tree.active.add(id(node))
        for i, (key, vnode, line) in enumerate(entries):
            if last[key] != i:                  # a merged value overridden later: not built
                continue
            sub = path + (key,)
            tree.lines[sub] = line
            out[key] = _construct(vnode, tree, sub, loader, depth + 1)
            tree.lines[sub] = line
        tree.active.discard(id(node))
        return out
    if isinstance(node, yaml.SequenceNode):
        tree.active.add(id(node))
        out_list = [_construct(n, tree, path + (i,), loader, depth + 1)
                    for i, n in enumerate(node.value)]
        tree.active.discard(id(node))
        return out_list
    if node.tag == _TIMESTAMP_TAG:              # YAML 1.1 datetime: keep the text written
        return node.value
    return loader.construct_object(node, deep=True)


def _key_on_line(text: str, line: int) -> str:
    lines = text.splitlines()
    if 1 <= line <= len(lines):
        m = _KEY_ON_LINE.match(lines[line - 1].replace("\t", " "))
        if m:
            return m.group(1)
    return ""


#: PyYAML's libyaml composer (yaml.CSafeLoader; None without libyaml): it composes the
#: node tree of a scenario about ten times faster than the Python composer (docs/speed.md
#: "Start-up"). The answer is always the Python composer's (tests/test_yaml_compose.py):
#: whatever libyaml refuses, or whatever fails on its tree, is parsed again by the Python
#: composer, and a text with a tab or a '?' goes to it directly (libyaml accepts tabs and
#: a '?' in a flow collection where the Python scanner refuses them).
FAST_LOADER = getattr(yaml, "CSafeLoader", None)
_NOT_FOR_FAST = re.compile(r"[\t?]")


def _parse_fast(text: str, source: str) -> tuple[Any, _Tree] | None:
    """parse_yaml's result through FAST_LOADER, or None: no libyaml, a text that goes to the
    Python composer (_NOT_FOR_FAST), or one that is refused or fails on the way (any error:
    the Python composer says it canonically)."""
    if FAST_LOADER is None or _NOT_FOR_FAST.search(text):
        return None
    loader = FAST_LOADER(text)
    try:
        node = loader.get_single_node()
        tree = _Tree(source)
        return (None if node is None else _construct(node, tree, (), loader)), tree
    except Exception:        # any: the Python composer gives the canonical answer
        return None
    finally:
        loader.dispose()


def parse_yaml(text: str, source: str) -> tuple[Any, _Tree]:
    """Parse YAML text (safe loader) into plain data and a line map."""
    tree = _Tree(source)
    if text.startswith("\ufeff"):
        text = text[1:]
    try:
        loader = yaml.SafeLoader(text)          # the reader checks every character here
    except yaml.reader.ReaderError as e:
        line = text[:e.position].count("\n") + 1
        what = f"character {e.character!r}" if isinstance(e.character, str) \
            else f"character #x{e.character:04x}"
        raise ConfigError(f"{source}:{line}", _key_on_line(text, line),
                          f"not valid YAML: {what} is not allowed (a control character: "
                          "is this really a YAML scenario?)") from None
    fast = _parse_fast(text, source)
    if fast is not None:
        loader.dispose()
        return fast
    try:
        try:
            node = loader.get_single_node()
        except yaml.MarkedYAMLError as e:
            raise _yaml_error(e, text, source) from None
        except yaml.YAMLError as e:
            raise ConfigError(source, "", f"not valid YAML: {e}") from None
        except RecursionError:                  # PyYAML's composer recurses per level
            raise ConfigError(source, "", f"nested more than {MAX_DEPTH} levels deep "
                                          "(the limit of a scenario file)") from None
        if node is None:
            return None, tree
        try:
            return _construct(node, tree, (), loader), tree
        except yaml.MarkedYAMLError as e:
            raise _yaml_error(e, text, source) from None
        except yaml.YAMLError as e:
            raise ConfigError(source, "", f"not valid YAML: {e}") from None
        except RecursionError:                  # merges of merges (PyYAML's flatten recurses)
            raise ConfigError(source, "", f"nested more than {MAX_DEPTH} levels deep "
                                          "(the limit of a scenario file)") from None
    finally:
        loader.dispose()


def _yaml_error(e: yaml.MarkedYAMLError, text: str, source: str) -> ConfigError:
    mark = e.problem_mark or e.context_mark
    if mark is None:
        return ConfigError(source, "", f"not valid YAML: {e.problem or e}")
    line = mark.line + 1
    lines = text.splitlines()
    here = lines[line - 1] if 1 <= line <= len(lines) else ""
    if "\t" in (e.problem or "") or ("\t" in here[:len(here) - len(here.lstrip())]):
        key = _key_on_line(text, line)
        return ConfigError(f"{source}:{line}", key,
                           "tab character in the indentation: YAML indents with spaces only")
    msg = f"not valid YAML: {e.problem or e}"
    if e.context and e.context_mark is not None and e.context_mark.line + 1 != line:
        msg += f" ({e.context} started at line {e.context_mark.line + 1})"
    return ConfigError(f"{source}:{line}", _key_on_line(text, line), msg)


def load_yaml_file(path: str | Path) -> tuple[Any, _Tree]:
    """Read and parse a YAML file; ConfigError if unreadable or malformed."""
    p = Path(path)
    limit = MAX_FILE_BYTES
    size = f"{limit / (1 << 20):g} MiB" if limit >= 1 << 20 else f"{limit} bytes"
    too_big = f"larger than {size}, the limit of a scenario file: is this really a YAML scenario?"
    try:
        st = p.stat()
        if stat.S_ISREG(st.st_mode) and st.st_size > limit:
            raise ConfigError(str(p), "", f"{too_big} ({st.st_size:,} bytes)")
        with open(p, "rb") as f:                # bounded: /dev/zero, FIFOs, devices
            raw = f.read(limit + 1)
    except FileNotFoundError:
        raise ConfigError(str(p), "", "no such file") from None
    except IsADirectoryError:
        raise ConfigError(str(p), "", "is a folder, not a file") from None
    except OSError as e:
        raise ConfigError(str(p), "", f"cannot read: {e.strerror or e}") from None
    if len(raw) > limit:
        raise ConfigError(str(p), "", too_big)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise ConfigError(f"{p}:{line}", "", "not a text file (not UTF-8): "
                                             "is this really a YAML scenario?") from None
    if "\x00" in text:
        line = text[:text.index("\x00")].count("\n") + 1
        raise ConfigError(f"{p}:{line}", "", "not a text file (NUL byte)")
    return parse_yaml(text, str(p))


def _dotted(path: tuple | list) -> str:
    return ".".join(str(k) for k in path)


def _type_name(tp) -> str:
    if get_origin(tp) is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    return getattr(tp, "__name__", str(tp))


def _quote_hint(value) -> str:
    if isinstance(value, bool):
        return " (YAML 1.1 reads yes/no/on/off/true/false as booleans: quote it)"
    if value is None:
        return " (an empty value is null)"
    return ""


def _convert(value, tp, tree: _Tree, path: tuple):
    where = tree.where(path)
    key = _dotted(path)
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return _convert(value, rest[0], tree, path)
        messages = []
        for a in rest:
            try:
                return _convert(value, a, tree, path)
            except ConfigError as e:
                messages.append(e.message)
        raise ConfigError(where, key, "; ".join(messages))
    if origin is Literal:
        allowed = get_args(tp)
        ok = any(value == a and type(value) is type(a) for a in allowed)
        if not ok:
            close = [a for a in allowed if isinstance(a, str) and isinstance(value, str)
                     and _similar(value.replace("-", "_"), a)]
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(where, key, f"must be one of {', '.join(repr(a) for a in allowed)}, "
                                          f"got {_show(value)}{hint}")
        return value
    if origin is tuple:
        args = get_args(tp)
        if value is None and len(args) == 2 and args[1] is Ellipsis:
            return ()                            # `faults:` with nothing under it
        if not isinstance(value, list):
            raise ConfigError(where, key, f"must be a list, got {_kind(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            items = [(v, args[0]) for v in value]
        elif len(value) != len(args):
            raise ConfigError(where, key, f"must be a list of {len(args)} values, got {len(value)}")
        else:
            items = list(zip(value, args))
        out: list = []
        errors: list[ConfigError] = []
        for i, (v, a) in enumerate(items):       # every item's errors, not only the first
            try:
                out.append(_convert(v, a, tree, path + (i,)))
            except ConfigError as e:
                errors.append(e)
        if errors:
            raise ConfigError.of(errors)
        return tuple(out)
    if dataclasses.is_dataclass(tp):
        return from_data(tp, value, tree, path)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint = ""
            if isinstance(value, str) and _LOOKS_NUMERIC.match(value.strip()):
                v = value.strip()
                if re.match(r"^[-+]?\d+[eE]", v):
                    hint = (" (text, not a number: YAML 1.1 needs a dot in exponent "
                            "notation, e.g. 1.0e+3)")
                elif re.match(r"^[-+]?(\d+\.\d*|\.\d+)[eE]\d", v):
                    signed = re.sub(r"([eE])", r"\1+", v, count=1)
                    hint = (" (YAML 1.1 reads an exponent without its sign as text: write "
                            f"{signed}, or remove the quotes if there are some)")
                else:
                    hint = " (text, not a number: remove the quotes)"
            raise ConfigError(where, key, f"must be a number, got {_show(value)}{hint or _quote_hint(value)}")
        try:
            f = float(value)
        except OverflowError:
            raise ConfigError(where, key, "number too large") from None
        if not math.isfinite(f):
            raise ConfigError(where, key, f"must be finite, got {_show(value)}")
        return f
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            hint = " (no decimal point)" if isinstance(value, float) else _quote_hint(value)
            raise ConfigError(where, key, f"must be an integer, got {_show(value)}{hint}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(where, key, f"must be true or false, got {_show(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            if isinstance(value, (dict, list)):
                raise ConfigError(where, key, f"must be a string, got {_kind(value)}")
            raise ConfigError(where, key, f"must be a string, got {_show(value)}"
                                          f"{_quote_hint(value) or ' (quote it)'}")
        return value
    if tp is typing.Any:
        return value
    raise TypeError(f"schema type {tp!r} at {key} is not supported")


def _show(value, width: int = 60) -> str:
    """repr(value), shortened to about `width` characters (a 5000-item list in a message
    helps nobody)."""
    text = repr(value)
    return text if len(text) <= width else text[:width - 5] + " ... " + text[-1]


def _kind(value) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "nothing (null)"
    return f"{type(value).__name__} {_show(value)}"


@functools.lru_cache(maxsize=512)
def _hints(cls) -> dict:
    """typing.get_type_hints(cls), evaluated once per class (the annotations are strings:
    each evaluation compiles them again). Read only."""
    return get_type_hints(cls)


def from_data(cls, data, tree: _Tree, path: tuple = ()):
    """Build dataclass `cls` from parsed data, strictly. Raises one ConfigError holding
    every error found below `path` (see the module docstring). An unknown key listed in
    `cls.KEY_HINTS` ({name elsewhere: field}) is suggested as that field, not accepted."""
    where = tree.where(path)
    key = _dotted(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(where, key or "(top level)", f"must be a mapping of keys, got {_kind(data)}")
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    errors: list[ConfigError] = []
    meant: set[str] = set()        # fields an unknown key was probably meant to set
    unknown = [k for k in data if k not in fields]
    missing = [n for n, f in fields.items() if n not in data
               and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    for k in data:
        if k not in fields:
            close = getattr(cls, "KEY_HINTS", {}).get(k) or _suggest(k, fields)
            if close is None and len(unknown) == 1 and len(missing) == 1:
                close = missing[0]  # the one unknown key is the one required key left out
            hint = f" (did you mean {close!r}?)" if close else ""
            if close:
                meant.add(close)
            errors.append(ConfigError(tree.where(path + (k,)), _dotted(path + (k,)),
                                      f"unknown key{hint}; allowed: {', '.join(sorted(fields))}"))
    kwargs = {}
    complete = True                # every required field converted: __post_init__ may run
    rejected: set[str] = set()     # fields with a default whose value was rejected
    for name, f in fields.items():
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if name in data:
            try:
                kwargs[name] = _convert(data[name], hints[name], tree, path + (name,))
            except ConfigError as e:
                errors.append(e)
                if required:
                    complete = False
                else:
                    rejected.add(name)
        elif required:
            if name not in meant:  # else the unknown key's error says it
                errors.append(ConfigError(where, _dotted(path + (name,)), "required key is missing"))
            complete = False
    obj = None
    if complete:
        # a rejected field is left at its default: of __post_init__'s errors then, only
        # those of one plain field that name no other field (a range, the seed) are kept
        obj, post = _build(cls, kwargs, tree, path, fields, meant | rejected)
        if rejected:
            post = [e for e in post if _independent(e, path, fields, hints)]
        errors.extend(post)
    if errors:
        raise ConfigError.of(errors)
    return obj


def _build(cls, kwargs: dict, tree: _Tree, path: tuple, fields: dict, meant: set):
    """cls(**kwargs) and the errors of its __post_init__: after each error that names one
    of the given fields, that field is set back to its default and cls is built again, so
    that every field it rejects is reported. An error naming a field already rejected or
    in `meant` is a consequence of an earlier error and is left out."""
    errors: list[ConfigError] = []
    suspect = set(meant)
    kw = dict(kwargs)
    while True:
        try:
            obj = cls(**kw)
            return (obj if not errors and not suspect - meant else None), errors
        except ConfigError as e:
            errors.append(e)
            return None, errors
        except (ValueError, TypeError, Exception, SystemExit, KeyboardInterrupt) as e:
            if getattr(e, "signum", None) is not None:   # a real signal (the CLI's Interrupted)
                raise
            # anything else a plug-in's Params.__post_init__ raises: its type, at the key
            msg = str(e) if isinstance(e, (ValueError, TypeError)) else \
                f"{type(e).__name__}: {e}" if not isinstance(e, SystemExit) else \
                f"sys.exit({e.code!r}) in __post_init__"
            if isinstance(e, KeyboardInterrupt):
                msg = "KeyboardInterrupt raised in __post_init__"
            err = error_at(tree, path, msg, fields)
            head, sep, _ = msg.partition(":")
            field = head.strip().split(".")[0] if sep and _DOTTED.match(head.strip()) else None
            if field not in fields:
                field = None
            if not any(re.search(rf"\b{re.escape(n)}\b", msg) for n in suspect):
                errors.append(err)
            if field is None or field not in kw:
                return None, errors
            suspect.add(field)
            del kw[field]
            f = fields[field]
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                return None, errors


def _independent(err: ConfigError, path: tuple, fields: dict, hints: dict) -> bool:
    """Whether `err` (of a __post_init__ of the mapping at `path`) is about one plain
    (not a section) field alone: it names that field and mentions no other one."""
    head = err.key.split(".")
    if head[:len(path)] != [str(p) for p in path] or len(head) != len(path) + 1:
        return False
    name = head[-1]
    if name not in fields or dataclasses.is_dataclass(hints.get(name)):
        return False
    return not any(re.search(rf"\b{re.escape(n)}\b", err.message) for n in fields if n != name)


def error_at(tree: _Tree, path: tuple, msg: str, fields=None) -> ConfigError:
    """A ConfigError for message `msg` raised about the mapping at `path`, following the
    'field[.sub...]: message' convention (see the module docstring). When the key named is
    the file's but the message names a field of the mapping that a `--set` gave, the error
    is that override's ('--set sim_rate_hz=333: control_rate_hz: ...'): it is what changed."""
    head, sep, rest = msg.partition(":")
    head = head.strip()
    if sep and rest.strip() and _DOTTED.match(head):
        parts = tuple(int(p) if p.isdigit() else p for p in head.split("."))
        if fields is None or parts[0] in fields:
            sub = path + parts
            return ConfigError(_blamed(tree, path, sub, rest, fields), _dotted(sub), rest.strip())
    return ConfigError(tree.where(path), _dotted(path) or "(top level)", msg)


def _blamed(tree: _Tree, path: tuple, sub: tuple, msg: str, fields) -> str:
    """Where the error about `sub` (message `msg`, of the mapping at `path`) comes from: the
    key's own place, or the --set assignment of another field of the mapping that `msg`
    names when the key itself is the file's."""
    where = tree.where(sub)
    if where == OVERRIDE_SOURCE or not fields or not tree.overrides:
        return where
    for name in fields:
        given = tree.overrides.get(path + (name,))
        if given is not None and name != sub[len(path)] \
                and re.search(rf"\b{re.escape(name)}\b", msg):
            return f"{OVERRIDE_SOURCE} {given}"
    return where


def _similar(a: str, b: str) -> bool:
    if a.lower() == b.lower():
        return True
    if abs(len(a) - len(b)) > 3:
        return False
    return difflib.SequenceMatcher(None, a.lower(), b.lower()).ratio() >= 0.8


def _suggest(word: str, names) -> str | None:
    """The field name an unknown key most probably meant, or None: same name in another
    case, a unit suffix left out or mistyped (airspeed -> airspeed_mps, duration_sec ->
    duration_s), or a close spelling (magnitud -> magnitude)."""
    w = word.lower().replace("-", "_")
    best, score = None, 0.0
    for n in names:
        low = n.lower()
        if w == low:
            return n
        if len(w) >= 3 and (low.startswith(w + "_") or w.startswith(low + "_")
                            or (w.startswith(low) and len(low) >= 4)):
            # a unit suffix dropped, added or changed: the longer the shared part, the better
            r = 0.9 + 0.09 * min(len(w), len(low)) / max(len(w), len(low))
        else:
            r = difflib.SequenceMatcher(None, w, low).ratio()
            stem_w, stem_n = w.split("_")[0], low.split("_")[0]
            if len(stem_w) >= 4 and stem_w == stem_n and stem_w != w:
                r = max(r, 0.85)   # same word, different unit (altitude_ft -> altitude_m)
        if r > score:
            best, score = n, r
    return best if score >= 0.8 else None


def apply_override(data: dict, tree: _Tree, assignment: str) -> None:
    """Apply `dotted.key=value` (value parsed as YAML) to the parsed data in place.

    List items are addressed by index (`faults.0.magnitude=0.5`); an index equal to
    the list's length appends (`faults.2={target: elevator, kind: stuck, start_s: 5}`).
    Missing intermediate mappings are created (and then validated like the file).
    """
    src = OVERRIDE_SOURCE
    if "=" not in assignment:
        raise ConfigError(src, assignment, "expected KEY=VALUE, e.g. --set duration_s=20")
    dotted, _, text = assignment.partition("=")
    dotted = dotted.strip()
    if not dotted:
        raise ConfigError(src, assignment, "empty key (expected KEY=VALUE)")
    if not _DOTTED.match(dotted):
        raise ConfigError(src, dotted, "not a dotted key (e.g. initial.airspeed_mps or "
                                       "faults.0.magnitude)")
    try:
        value, _ = parse_yaml(text, src)
    except ConfigError as e:
        raise ConfigError(src, dotted, e.message) from None
    parts: list = [int(p) if p.isdigit() else p for p in dotted.split(".")]
    node: Any = data
    for i, part in enumerate(parts):
        here = ".".join(map(str, parts[:i + 1]))
        last = i == len(parts) - 1
        if isinstance(part, int):
            if not isinstance(node, list):
                raise ConfigError(src, here, f"{_dotted(parts[:i]) or 'the top level'} "
                                             "is not a list")
            if part > len(node) or (part == len(node) and not last):
                raise ConfigError(src, here, f"no such list item (the list has {len(node)})")
            if last:
                if part == len(node):
                    node.append(value)
                else:
                    node[part] = value
            else:
                node = node[part]
        else:
            if not isinstance(node, dict):
                raise ConfigError(src, here, f"{_dotted(parts[:i])} is not a mapping")
            if last:
                node[part] = value
            else:
                if node.get(part) is None:    # create it (a list if an index follows)
                    node[part] = [] if isinstance(parts[i + 1], int) else {}
                node = node[part]
    # keys the override created (absent from the file) come from the command line
    for i in range(1, len(parts)):
        tree.lines.setdefault(tuple(parts[:i]), src)
    # everything at and below an override comes from the command line
    target = tuple(parts)
    for k in list(tree.lines):
        if k[:len(target)] == target:
            del tree.lines[k]
    tree.lines[target] = src
    for k in list(tree.overrides):
        if k[:len(target)] == target:
            del tree.overrides[k]
    tree.overrides[target] = f"{dotted}={text.strip()}"
