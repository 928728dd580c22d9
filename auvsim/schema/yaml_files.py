"""Reading a scenario or vehicle YAML file with the limits of what such a file may be: a regular
file of at most MAX_FILE_BYTES, UTF-8 without NUL or control characters, valid YAML without
duplicate keys, at most MAX_NESTING levels deep, aliases adding at most MAX_ALIAS_NODES nodes,
a mapping at the top level."""
from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import yaml

from auvsim.schema.base import ScenarioError


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects a key given twice in one mapping (plain YAML keeps the last one)."""

    def flatten_mapping(self, node):
        # Checked once per node, before merge keys (<<) are expanded into it: a key a merge
        # brings in may be overridden, a key written twice may not.
        checked = self.__dict__.setdefault("_checked", set())
        if id(node) not in checked:
            checked.add(id(node))
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = self.construct_object(key_node)
                first = seen.setdefault(key, key_node)
                if first is not key_node:
                    raise _DuplicateKey(key, first.start_mark.line + 1, key_node.start_mark.line + 1)
        super().flatten_mapping(node)


# YAML 1.1 (PyYAML) reads a number with an exponent but no point (1e-3) or no sign in the
# exponent (2.5e1) as text; YAML 1.2 and every user read it as a number. The scenario loader
# (and --set values) take it as one.
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def yaml_value(text: str):
    """One value as scenario files read it (a --set value): YAML, numbers like 1e-3 included."""
    return yaml.load(text, Loader=_UniqueKeyLoader)


class _DuplicateKey(Exception):
    def __init__(self, key, first_line: int, line: int):
        super().__init__(key)
        self.key, self.first_line, self.line = key, first_line, line


# Limits of what a scenario or vehicle file may be. The shipped files are 2-6 KB: 1 MiB is far
# above any real one and still read and parsed in about a second (PyYAML reads some 0.7 MB/s).
MAX_FILE_BYTES = 1 << 20
# Mappings and lists inside each other: the deepest shipped field is 6 levels down
# (vehicle.overrides.thrusters.<name>.lag.type). The composer recurses per level, and Python's
# recursion limit (1000 frames) gave a RecursionError at 494 levels of flow lists.
MAX_NESTING = 50
# Nodes that aliases may add to a file when expanded. An anchor reused a few times (a thruster
# model's fields) adds tens of nodes; "billion laughs" (9 levels of 9 aliases) adds 387 million,
# which every later step (merging the overrides, validation, an error's repr) would expand.
MAX_ALIAS_NODES = 10_000


class _Refused(Exception):
    """A file the loader stops reading: `mark` is where (or None), `message` what was expected."""

    def __init__(self, message: str, mark=None):
        super().__init__(message)
        self.message, self.mark = message, mark


class _BoundedLoader(_UniqueKeyLoader):
    """Counts while it composes: the nesting depth, and the nodes every alias stands for (the size
    of its anchor's subtree); refuses past MAX_NESTING or MAX_ALIAS_NODES before anything expands."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._alias_nodes = 0
        self._size: dict[int, int] = {}  # id(node) -> nodes in its expanded subtree
        self._open: list[int] = []       # the nodes being composed (innermost last): children's sizes

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            node = super().compose_node(parent, index)
            size = self._size.get(id(node))
            if size is None:
                raise _Refused(f"alias '*{event.anchor}' refers to the list or mapping it is in (a structure that "
                               f"holds itself): expected a tree of values", event.start_mark)
            self._alias_nodes += size
            if self._alias_nodes > MAX_ALIAS_NODES:
                raise _Refused(f"aliases expand to more than {MAX_ALIAS_NODES} nodes (at '*{event.anchor}', "
                               f"{self._alias_nodes} so far; nested aliases, \"billion laughs\", expand "
                               f"exponentially): expected at most {MAX_ALIAS_NODES} nodes added by aliases",
                               event.start_mark)
            if self._open:
                self._open[-1] += size
            return node
        container = self.check_event(yaml.SequenceStartEvent, yaml.MappingStartEvent)
        self._depth += container
        if self._depth > MAX_NESTING:
            raise _Refused(f"nested deeper than {MAX_NESTING} levels of mappings and lists: expected at most "
                           f"{MAX_NESTING} (a scenario needs fewer than 10)", self.peek_event().start_mark)
        self._open.append(0)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= container
            children = self._open.pop()
        size = 1 + children
        self._size[id(node)] = size
        if self._open:
            self._open[-1] += size
        return node


def _file_kind(mode: int) -> str:
    for test, kind in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def _read_bytes(path: Path) -> bytes:
    """The bytes of a regular file of at most MAX_FILE_BYTES; `_Refused` otherwise, before it reads
    anything it should not: a folder, a FIFO (opening one for reading blocks until a writer comes),
    a device (/dev/zero never ends), a file over the limit (refused by its size)."""
    def refuse_kind(mode: int) -> None:
        kind = _file_kind(mode)
        if kind == "a folder":
            raise _Refused("is a folder, not a file: expected a YAML file")
        raise _Refused(f"is {kind}, not a regular file: expected a YAML file")

    try:
        st = os.stat(path)
    except OSError as e:
        raise _Refused(f"cannot read: {e.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        refuse_kind(st.st_mode)
    try:  # O_NONBLOCK: should the path have become a FIFO since the stat, the open does not block
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    except OSError as e:
        raise _Refused(f"cannot read: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            refuse_kind(st.st_mode)
        too_big = (f"bytes is more than the 1 MiB ({MAX_FILE_BYTES} bytes) a scenario or vehicle file may have "
                   f"(the shipped ones have a few KB): expected a file of at most 1 MiB")
        if st.st_size > MAX_FILE_BYTES:
            raise _Refused(f"{st.st_size} {too_big}")
        chunks, size = [], 0
        while size <= MAX_FILE_BYTES:  # a file growing while read is cut at the limit, not read on
            chunk = os.read(fd, MAX_FILE_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > MAX_FILE_BYTES:
            raise _Refused(f"more than {MAX_FILE_BYTES} {too_big}")
        return b"".join(chunks)
    except OSError as e:
        raise _Refused(f"cannot read: {e.strerror}") from None
    finally:
        os.close(fd)


def _parse_yaml(path: Path) -> dict:
    """A YAML file as a mapping; `_Refused` (with the position where there is one) if it cannot
    be read, is not UTF-8, not valid YAML, over a limit, not a mapping, or holds a key twice."""
    data = _read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise _Refused(f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}): expected a YAML file in "
                       f"UTF-8") from None
    try:
        loader = _BoundedLoader(text)  # the reader checks the characters here: a NUL raises at once
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        column = e.position - (text.rfind("\n", 0, e.position) + 1) + 1
        name = " (NUL)" if e.character == 0 else ""
        raise _Refused(f"line {line}, column {column}: character 0x{e.character:02x}{name} is not allowed in a "
                       f"YAML file: expected printable UTF-8 text (a NUL byte: a binary file, or one cut short "
                       f"by a crash?)" if e.character == 0 else
                       f"line {line}, column {column}: character 0x{e.character:02x} is not allowed in a YAML "
                       f"file: expected printable UTF-8 text (control characters other than tab and newline "
                       f"may not appear, quoted or not; write them as \\x escapes in double quotes)") from None
    loader.name = str(path)  # the marks of its errors name the file, not "<unicode string>"
    try:
        data = loader.get_single_data()
    except _Refused as e:
        if e.mark is not None:
            raise _Refused(f"line {e.mark.line + 1}, column {e.mark.column + 1}: {e.message}") from None
        raise
    except _DuplicateKey as e:
        raise _Refused(f"line {e.line}: key '{e.key}' is given twice in one mapping (first on line "
                       f"{e.first_line}); each key may appear once") from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        context = f" ({e.context} on line {e.context_mark.line + 1})" if e.context and e.context_mark else ""
        raise _Refused(f"{where}not valid YAML: {e.problem or e.context}{context}") from None
    except yaml.YAMLError as e:
        raise _Refused(f"not valid YAML: {e}") from None
    except RecursionError:  # the nesting limit is far below the recursion limit: not expected
        raise _Refused(f"nested too deep to read: expected at most {MAX_NESTING} levels of mappings and "
                       f"lists") from None
    finally:
        loader.dispose()
    if data is None:
        raise _Refused("the file is empty (or holds only comments): expected a mapping of fields at the top level")
    if not isinstance(data, dict):
        raise _Refused(f"expected a mapping of fields at the top level, not {_yaml_kind(data)}")
    return data


def _yaml_kind(value) -> str:
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a text"
    return f"a single value ({value!r})"


def read_yaml(path: Path) -> dict:
    """A YAML file as a mapping; ScenarioError (naming the file, and the line and column where there
    is one) if unreadable, not a regular file, over MAX_FILE_BYTES, not UTF-8, invalid YAML, nested
    deeper than MAX_NESTING, expanding aliases beyond MAX_ALIAS_NODES, not a mapping, or holding a
    key twice."""
    try:
        return _parse_yaml(Path(path))
    except _Refused as e:
        raise ScenarioError(f"{path}: {e.message}") from None


def deep_merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out
