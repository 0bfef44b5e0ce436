"""The results of an ensemble's chunks: put together in run order, and kept in a store.

A chunk's results are the dict of the native chunk runner (``_simulate_chunk``), a
``_chunk.Chunk``, whose declaration gives each key's layout. Here they
travel flattened: the arrays with one row per run (a dict of them stacked into one array),
the layout that turns them back into the dict, and the two per-run lists (messages and
events). :class:`Assembly` puts chunks together into one such dict; :class:`Store` keeps
them on disk for ``simulate_many(store=...)``.

The store is a zarr 3 group in a directory of the local file system (format
``STORE_FORMAT``), written with numpy alone (zarr and xarray read it; springsat needs
neither):

* ``zarr.json``: the root group; its attribute ``springsat_ensemble`` holds the format, the
  springsat version, the fingerprint of every argument that determines the results, the
  number of runs and the chunk size.
* one array per quantity (``y``, ``separation``, ``status``, ...; see ``RUN_ARRAYS``) of
  shape (N, ...), the runs along the first axis in zarr chunks of ``chunk_size`` runs (one
  zarr chunk per chunk of the ensemble, one file ``<name>/c.<index>.0...`` each), in the
  simplest layout of the zarr 3 specification (a regular chunk grid, the ``bytes`` codec,
  little-endian, no compression), with xarray's dimension names;
* ``chunks/<index>/zarr.json``: one group per chunk done, whose attribute
  ``springsat_chunk`` is its record: its runs, its layout, the SHA-256 digest of each of
  its arrays' values, its messages and events; and ``springsat_digest``, the digest of the
  record itself. A chunk is done once its record is written, after its arrays.

Every file is written whole to a temporary name (``<name>.<32 hex digits>.partial``) and
renamed, and no file is trusted without its digest: a chunk whose record or arrays do not
match their digests (a file removed, truncated or changed) is computed again, with a
RuntimeWarning naming it; a chunk without a record (a write interrupted) is computed again
silently. While a call uses the store it holds an exclusive lock on the store's directory
(``flock``), so that a second process is refused instead of mixing its writes with the
first's; the lock goes with the process, however it ends. The temporary files a killed
process leaves are removed on the next open.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from springsat._chunk import LAYOUTS, Chunk, PerRun, PerRunList, Shared, entries, from_entries
from springsat._springsat import InvalidSettingError, __version__

Arrays = dict[str, NDArray[Any]]
Layout = dict[str, Any]

#: The arrays of a chunk that hold one row per run (``PerRun`` in the chunk contract), with
#: the names of their other dimensions (in the store, for xarray). A dict of such arrays
#: (``first_event_t``: event name -> (N,), ``extremes``: quantity -> (N, 4)) is stacked
#: along the second axis, its keys kept in the layout.
RUN_ARRAYS: dict[str, tuple[str, ...]] = {
    key: layout.dims for key, layout in LAYOUTS.items() if isinstance(layout, PerRun)
}
#: The entries of a chunk that are lists of one item per run.
RUN_LISTS = tuple(key for key, layout in LAYOUTS.items() if isinstance(layout, PerRunList))
#: The entries shared by every run (the output grid), not stored per chunk.
SHARED = tuple(key for key, layout in LAYOUTS.items() if isinstance(layout, Shared))

#: The layout version of a store written by simulate_many (3: the extremes include the
#: tension; 4: an array ``stiff_at``, each run's stiffness).
STORE_FORMAT = 4
#: The group of the chunks' records.
RECORDS = "chunks"
#: The digits of a record's name (its chunk's index), at least.
INDEX_DIGITS = 7
#: The temporary files of an interrupted write (zarr's and this module's): the name, a dot,
#: 32 hex digits and ".partial".
PARTIAL = re.compile(r"\.[0-9a-f]{32}\.partial$")
#: The least interval between two progress reports while a store is read, s.
REPORT_INTERVAL = 0.1


# ---------------------------------------------------------------------------------------
# Flattened chunks


def flatten(chunk: Chunk) -> tuple[Arrays, Layout]:
    """A chunk's per-run arrays (dicts of them stacked) and the layout that restores them."""
    arrays: Arrays = {}
    layout: Layout = {"absent": [], "keys": {}}
    for key, value in entries(chunk).items():
        if key in SHARED or key in RUN_LISTS:
            continue
        if value is None:
            layout["absent"].append(key)
        elif isinstance(value, dict):
            names = list(value)
            layout["keys"][key] = names
            if names:
                arrays[key] = np.stack([np.asarray(value[name]) for name in names], axis=1)
        else:
            arrays[key] = np.asarray(value)
    return arrays, layout


def unflatten(arrays: Arrays, layout: Layout, lists: dict[str, list[Any]], t: Any) -> Chunk:
    """The chunk's dict of `flatten`'s arrays and layout, its per-run lists and its grid."""
    chunk: dict[str, Any] = {"t": t, **lists}
    for key in layout["absent"]:
        chunk[key] = None
    for key, names in layout["keys"].items():
        stacked = arrays.get(key)
        chunk[key] = (
            {} if stacked is None else {name: stacked[:, j].copy() for j, name in enumerate(names)}
        )
    for key, value in arrays.items():
        if key not in layout["keys"]:
            chunk[key] = value
    return from_entries(chunk)


class Assembly:
    """The chunks of an ensemble put together, in run order, into one chunk's dict.

    A single chunk is kept as it is; several are copied into arrays of N rows, allocated
    when the first chunk arrives (numpy raises MemoryError if they do not fit).
    """

    def __init__(self, runs: int, bounds: list[tuple[int, int]]) -> None:
        self.runs = runs
        self.bounds = bounds
        self.only: Chunk | None = None
        self.arrays: Arrays | None = None
        self.layout: Layout | None = None
        self.lists: dict[str, list[Any]] = {key: [None] * runs for key in RUN_LISTS}

    def put(self, index: int, chunk: Chunk) -> None:
        """Puts chunk `index`'s dict in its place."""
        if len(self.bounds) == 1:
            self.only = chunk
            return
        arrays, layout = flatten(chunk)
        self.put_flat(index, arrays, layout, {key: entries(chunk)[key] for key in RUN_LISTS})

    def put_flat(
        self, index: int, arrays: Arrays, layout: Layout, lists: dict[str, list[Any]]
    ) -> None:
        """Puts chunk `index`, flattened, in its place."""
        start, stop = self.bounds[index]
        if self.arrays is None:
            self.layout = layout
            self.arrays = {
                key: np.empty((self.runs, *value.shape[1:]), dtype=value.dtype)
                for key, value in arrays.items()
            }
        if layout != self.layout or set(arrays) != set(self.arrays):
            raise RuntimeError(
                f"simulate_many: chunk {index} has another layout than the first chunk: "
                f"{sorted(arrays)} against {sorted(self.arrays)}"
            )
        for key, value in arrays.items():
            self.arrays[key][start:stop] = value
        for key, values in lists.items():
            self.lists[key][start:stop] = values

    def chunk(self, t: Any) -> Chunk:
        """The ensemble's dict, once every chunk was put."""
        if self.only is not None:
            return self.only
        if self.arrays is None or self.layout is None:
            raise RuntimeError("simulate_many: no chunk was computed")
        return unflatten(self.arrays, self.layout, self.lists, t)


def digest(value: NDArray[Any]) -> str:
    """The SHA-256 of an array's dtype, shape and values (in C order), as hex digits."""
    contiguous = np.ascontiguousarray(value)
    h = hashlib.sha256(f"{contiguous.dtype.str}{contiguous.shape}".encode())
    h.update(contiguous.data.cast("B"))
    return h.hexdigest()


def _record_digest(body: dict[str, Any]) -> str:
    text = json.dumps(body, sort_keys=True, allow_nan=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _encode_lists(lists: dict[str, list[Any]]) -> dict[str, Any]:
    """The messages and events of a chunk's runs as JSON values (every float's digits kept:
    JSON's floats are Python's repr, which reads back to the same double)."""
    texts = list(dict.fromkeys(lists["message"]))
    code = {text: i for i, text in enumerate(texts)}
    names = list(dict.fromkeys(e[0] for run in lists["events"] for e in run))
    name_code = {name: i for i, name in enumerate(names)}
    events = [
        [i, name_code[e[0]], float(e[1]), np.asarray(e[2]).tolist(), np.asarray(e[3]).tolist()]
        for i, run in enumerate(lists["events"])
        for e in run
    ]
    return {
        "messages": texts,
        "message_codes": [code[m] for m in lists["message"]],
        "event_names": names,
        "events": events,
    }


def _decode_lists(encoded: dict[str, Any], runs: int) -> dict[str, list[Any]]:
    texts = encoded["messages"]
    messages = [str(texts[c]) for c in encoded["message_codes"]]
    if len(messages) != runs:
        raise ValueError(f"{len(messages)} messages for {runs} runs")
    names = encoded["event_names"]
    events: list[list[Any]] = [[] for _ in range(runs)]
    for run, code, t, y, relative in encoded["events"]:
        events[run].append(
            (str(names[code]), float(t), np.array(y, dtype=np.float64), np.array(relative))
        )
    return {"message": messages, "events": events}


# ---------------------------------------------------------------------------------------
# The store


def _atomic_write(path: str, data: bytes | memoryview) -> None:
    """Writes `data` to `path` whole: to a temporary file beside it, then renamed."""
    partial = f"{os.path.splitext(path)[0]}.{os.urandom(16).hex()}.partial"
    try:
        with open(partial, "wb") as file:
            file.write(data)
        os.replace(partial, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(partial)
        raise


def _group_document(attributes: dict[str, Any]) -> bytes:
    """A zarr 3 group's metadata document (zarr.json) with these attributes."""
    document = {"zarr_format": 3, "node_type": "group", "attributes": attributes}
    return json.dumps(document, allow_nan=True, separators=(",", ":")).encode()


class StoreDamage(Exception):
    """What is wrong with one chunk of a store (the reason it is computed again)."""


class Store:
    """An ensemble's store, locked while it is open (a context manager).

    ``Store(path, fingerprint, runs, chunk_size, default_chunk_size)`` opens the store at
    `path` for the arguments of digest `fingerprint`, creating it if the path does not
    exist or is an empty directory, and refuses (InvalidSettingError naming the store) a
    store of other arguments, of another format or springsat version, a directory that is
    not a store, and a store another process holds. ``chunk_size`` None takes the store's
    (or, for a new store, ``default_chunk_size``).

    The arrays are written as zarr 3 arrays of the simplest layout the specification has
    (a regular chunk grid, the ``bytes`` codec, little-endian, no compression, the default
    chunk keys with the separator ".", ``c.<i>.0...``), by numpy, without zarr: one file
    per chunk of runs and
    array, read back whole. zarr and xarray read the store as any zarr 3 group.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        fingerprint: str,
        runs: int,
        chunk_size: int | None,
        default_chunk_size: int,
    ) -> None:
        try:
            import fcntl
        except ImportError as error:  # not a POSIX system
            raise InvalidSettingError(
                "`store` needs a POSIX file system lock (fcntl.flock), which this platform lacks"
            ) from error
        self.fcntl: Any = fcntl
        self.path = os.fspath(path)
        self.runs = runs
        self.fd: int | None = None
        #: The arrays whose metadata this call wrote or checked: name -> (shape, dtype).
        self.arrays: dict[str, tuple[tuple[int, ...], np.dtype[Any]]] = {}
        self._lock()
        try:
            self._clean()
            self.chunk_size = self._header(fingerprint, chunk_size, default_chunk_size)
            self.bounds = [
                (a, min(a + self.chunk_size, runs)) for a in range(0, runs, self.chunk_size)
            ]
        except BaseException:
            self.close()
            raise

    # -- opening ---------------------------------------------------------------------

    def _refuse(self, rule: str) -> InvalidSettingError:
        return InvalidSettingError(f"`store` {self.path!r} {rule}")

    def _lock(self) -> None:
        if os.path.exists(self.path) and not os.path.isdir(self.path):
            raise self._refuse("is a file, not a store (a directory): choose a new path")
        try:
            os.makedirs(self.path, exist_ok=True)
            self.fd = os.open(self.path, os.O_RDONLY)
        except OSError as error:
            raise self._refuse(f"cannot be created or opened: {error}") from error
        try:
            self.fcntl.flock(self.fd, self.fcntl.LOCK_EX | self.fcntl.LOCK_NB)
        except OSError as error:
            os.close(self.fd)
            self.fd = None
            raise self._refuse(
                "is in use by another process (it holds the store's lock): two calls on one "
                "store would mix their chunks; wait for the other to finish (its chunks are "
                "then read back here), or choose another path"
            ) from error

    def close(self) -> None:
        """Releases the lock (closing the directory's descriptor)."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def _clean(self) -> None:
        """Removes the temporary files of writes a killed process did not finish."""
        for folder, _dirs, files in os.walk(self.path):
            for name in files:
                if PARTIAL.search(name):
                    with contextlib.suppress(FileNotFoundError):
                        os.unlink(os.path.join(folder, name))

    def _file(self, *parts: str) -> str:
        return os.path.join(self.path, *parts)

    def _header(self, fingerprint: str, chunk_size: int | None, default: int) -> int:
        """Checks the root's header against these arguments (or writes it): the chunk size."""
        root = self._file("zarr.json")
        if not os.path.exists(root):
            if os.listdir(self.path):
                raise self._refuse(
                    "exists and is not a store of simulate_many (no zarr.json, and files in "
                    "it): choose a new path"
                )
            size = chunk_size or default
            # The root first: a directory without it holds nothing of a store (a kill
            # before it leaves at most a temporary file, removed above).
            header = {
                "format": STORE_FORMAT,
                "springsat": __version__,
                "arguments": fingerprint,
                "runs": self.runs,
                "chunk_size": size,
            }
            _atomic_write(root, _group_document({"springsat_ensemble": header}))
            os.makedirs(self._file(RECORDS), exist_ok=True)
            _atomic_write(self._file(RECORDS, "zarr.json"), _group_document({}))
            return size
        try:
            with open(root, "rb") as file:
                document = json.loads(file.read())
            found = document["attributes"]["springsat_ensemble"]
            if not isinstance(found, dict):
                raise TypeError("springsat_ensemble is not a dict")
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise self._refuse(
                f"is not a store of simulate_many, or its zarr.json is damaged "
                f"({type(error).__name__}: {error}): choose a new path"
            ) from error
        if found.get("format") != STORE_FORMAT:
            raise self._refuse(
                f"has the layout of format {found.get('format')} (written by an earlier "
                f"springsat); this springsat {__version__} reads and writes format "
                f"{STORE_FORMAT}: its runs cannot be read back; choose a new path (or remove "
                "it, to compute them again)"
            )
        if found.get("springsat") != __version__:
            raise self._refuse(
                f"was written by springsat {found.get('springsat')}, and this is springsat "
                f"{__version__}, whose results may differ: finish it with springsat "
                f"{found.get('springsat')}, or choose a new path"
            )
        if found.get("arguments") != fingerprint or found.get("runs") != self.runs:
            raise self._refuse(
                f"holds an ensemble of different arguments (runs {found.get('runs')}, "
                f"fingerprint {str(found.get('arguments'))[:12]}...; these are runs "
                f"{self.runs}, {fingerprint[:12]}...): resume it with the arguments it was "
                "written with, or choose a new path"
            )
        stored = found.get("chunk_size")
        if not isinstance(stored, int) or isinstance(stored, bool) or stored < 1:
            raise self._refuse(f"has a damaged header (chunk_size {stored!r}): choose a new path")
        if chunk_size is not None and chunk_size != stored:
            raise self._refuse(
                f"is chunked by {stored} runs, and chunk_size is {chunk_size}: resume it with "
                f"chunk_size={stored} (or without chunk_size), or choose a new path"
            )
        if not os.path.exists(self._file(RECORDS, "zarr.json")):
            os.makedirs(self._file(RECORDS), exist_ok=True)
            _atomic_write(self._file(RECORDS, "zarr.json"), _group_document({}))
        return stored

    # -- the arrays' files -----------------------------------------------------------

    def _chunk_shape(self, shape: tuple[int, ...]) -> tuple[int, ...]:
        return (self.chunk_size, *(max(1, d) for d in shape[1:]))

    def _metadata(self, name: str, shape: tuple[int, ...], dtype: np.dtype[Any]) -> bytes:
        """The zarr 3 metadata document of array `name`."""
        dims = RUN_ARRAYS.get(name, tuple(f"{name}_{k}" for k in range(1, len(shape))))
        fill: Any = "NaN" if dtype.kind == "f" else (False if dtype.kind == "b" else 0)
        document = {
            "zarr_format": 3,
            "node_type": "array",
            "shape": list(shape),
            "data_type": dtype.name,
            "chunk_grid": {
                "name": "regular",
                "configuration": {"chunk_shape": list(self._chunk_shape(shape))},
            },
            "chunk_key_encoding": {"name": "default", "configuration": {"separator": "."}},
            "fill_value": fill,
            "codecs": [{"name": "bytes", "configuration": {"endian": "little"}}],
            "attributes": {},
            "dimension_names": ["run", *dims],
        }
        return json.dumps(document, indent=1).encode()

    def _has_array(self, name: str, shape: tuple[int, ...], dtype: np.dtype[Any]) -> bool:
        """Whether array `name`'s metadata is this layout's, byte for byte."""
        key = (shape, dtype)
        if self.arrays.get(name) == key:
            return True
        try:
            with open(self._file(name, "zarr.json"), "rb") as file:
                found = file.read()
        except OSError:
            return False
        if found != self._metadata(name, shape, dtype):
            return False
        self.arrays[name] = key
        return True

    def _chunk_file(self, name: str, index: int, ndim: int) -> str:
        """The file of chunk `index` of array `name`: zarr's default key ``c.<index>.0...``."""
        return self._file(name, ".".join(["c", str(index), *(["0"] * (ndim - 1))]))

    # -- reading ---------------------------------------------------------------------

    def _warn(self, index: int, why: str) -> None:
        start, stop = self.bounds[index]
        warnings.warn(
            f"simulate_many: `store` {self.path!r}: chunk {index} (runs {start} to "
            f"{stop - 1}) is damaged ({why}); it is computed again",
            RuntimeWarning,
            stacklevel=4,
        )

    def _records(self) -> dict[int, dict[str, Any]]:
        """The chunks' records that pass their checks (the others are warned of)."""
        folder = self._file(RECORDS)
        records: dict[int, dict[str, Any]] = {}
        for name in sorted(os.listdir(folder)):
            if name == "zarr.json":
                continue
            index = int(name) if name.isdigit() else -1
            if not (0 <= index < len(self.bounds) and name == f"{index:0{INDEX_DIGITS}d}"):
                raise self._refuse(
                    f"holds {RECORDS}/{name}, which is not the record of a chunk of this "
                    f"ensemble ({len(self.bounds)} chunks, {RECORDS}/"
                    f"{0:0{INDEX_DIGITS}d} to {len(self.bounds) - 1:0{INDEX_DIGITS}d}): it "
                    "was changed by something other than simulate_many; remove that entry, "
                    "or choose a new path"
                )
            if not os.path.exists(self._file(RECORDS, name, "zarr.json")):
                continue  # a write interrupted before its record: not done, nothing damaged
            try:
                records[index] = self._record(index)
            except StoreDamage as damage:
                self._warn(index, str(damage))
        return records

    def _record(self, index: int) -> dict[str, Any]:
        path = self._file(RECORDS, f"{index:0{INDEX_DIGITS}d}", "zarr.json")
        try:
            with open(path, "rb") as file:
                attributes = json.loads(file.read())["attributes"]
            body = attributes["springsat_chunk"]
            if attributes["springsat_digest"] != _record_digest(body):
                raise StoreDamage("its record does not match its digest")
            if body["runs"] != list(self.bounds[index]) or body["index"] != index:
                raise StoreDamage(f"its record is of runs {body['runs']}")
            lists = _decode_lists(body["lists"], self._runs_of(index))
            specs = {
                name: (tuple(spec["shape"]), np.dtype(spec["dtype"]), str(spec["sha256"]))
                for name, spec in body["arrays"].items()
            }
        except (OSError, ValueError, KeyError, TypeError, IndexError) as error:
            raise StoreDamage(f"its record cannot be read: {type(error).__name__}") from error
        return {"layout": body["layout"], "specs": specs, "lists": lists}

    def _runs_of(self, index: int) -> int:
        start, stop = self.bounds[index]
        return stop - start

    def read(
        self,
        put: Callable[[int, Arrays, Layout, dict[str, list[Any]]], None],
        report: Callable[[int], None] | None,
    ) -> set[int]:
        """Reads back every chunk done whose arrays match their digests, passing each to
        `put` and the runs read so far to `report` (at most every 0.1 s, and at the end);
        returns their indices. The others (damage warned of) are to be computed again."""
        records = self._records()
        done: set[int] = set()
        first: dict[str, Any] | None = None
        read = 0
        last_report = time.monotonic()
        for index in sorted(records):
            record = records[index]
            try:
                if first is not None and (
                    record["layout"] != first["layout"]
                    or {k: (v[0][1:], v[1]) for k, v in record["specs"].items()}
                    != {k: (v[0][1:], v[1]) for k, v in first["specs"].items()}
                ):
                    raise StoreDamage("its layout differs from the other chunks'")
                values = {
                    name: self._read_array(name, index, *spec)
                    for name, spec in record["specs"].items()
                }
            except StoreDamage as damage:
                self._warn(index, str(damage))
                continue
            first = first or record
            put(index, values, record["layout"], record["lists"])
            done.add(index)
            read += self._runs_of(index)
            if report is not None and time.monotonic() - last_report >= REPORT_INTERVAL:
                last_report = time.monotonic()
                report(read)
        if report is not None and done:
            report(read)
        return done

    def _read_array(
        self, name: str, index: int, shape: tuple[int, ...], dtype: np.dtype[Any], sha: str
    ) -> NDArray[Any]:
        """Chunk `index`'s rows of array `name`, checked against their digest `sha`."""
        rows = shape[0]
        full = (self.runs, *shape[1:])
        if rows != self._runs_of(index) or not self._has_array(name, full, dtype):
            raise StoreDamage(f"array {name!r} is missing or its metadata damaged")
        chunk_shape = self._chunk_shape(full)
        if 0 in shape:
            value: NDArray[Any] = np.empty(shape, dtype=dtype)
        else:
            buffer = np.empty(chunk_shape, dtype=dtype.newbyteorder("<"))
            path = self._chunk_file(name, index, len(shape))
            try:
                with open(path, "rb") as file:
                    got = file.readinto(buffer.data.cast("B"))
                    extra = file.read(1)
            except OSError as error:
                raise StoreDamage(
                    f"the file of array {name!r} cannot be read: {error.strerror}"
                ) from error
            if got != buffer.nbytes or extra:
                raise StoreDamage(
                    f"the file of array {name!r} has {'more' if extra else got} bytes, not "
                    f"{buffer.nbytes}"
                )
            value = buffer[:rows]
        if digest(value) != sha:
            raise StoreDamage(f"array {name!r} does not match its digest")
        return value

    # -- writing ---------------------------------------------------------------------

    def write(self, index: int, chunk: Chunk) -> None:
        """Writes chunk `index`: its arrays, then its record (which marks it done)."""
        start, stop = self.bounds[index]
        arrays, layout = flatten(chunk)
        record_dir = self._file(RECORDS, f"{index:0{INDEX_DIGITS}d}")
        record_path = os.path.join(record_dir, "zarr.json")
        # A record left from a damaged chunk goes first: the chunk is not done meanwhile.
        with contextlib.suppress(FileNotFoundError):
            os.unlink(record_path)
        specs: dict[str, Any] = {}
        for name, value in arrays.items():
            value = np.ascontiguousarray(value, dtype=value.dtype.newbyteorder("<"))
            self._write_array(name, index, value)
            specs[name] = {
                "shape": list(value.shape),
                "dtype": value.dtype.str,
                "sha256": digest(value),
            }
        body = {
            "index": index,
            "runs": [start, stop],
            "layout": layout,
            "arrays": specs,
            "lists": _encode_lists({key: entries(chunk)[key] for key in RUN_LISTS}),
        }
        os.makedirs(record_dir, exist_ok=True)
        attributes = {"springsat_chunk": body, "springsat_digest": _record_digest(body)}
        _atomic_write(record_path, _group_document(attributes))

    def _write_array(self, name: str, index: int, value: NDArray[Any]) -> None:
        """Writes `value`, chunk `index`'s rows of array `name` (its metadata first if it is
        missing or damaged: the chunks written before then fail their digests, and are
        computed again)."""
        full = (self.runs, *value.shape[1:])
        if not self._has_array(name, full, value.dtype):
            os.makedirs(self._file(name), exist_ok=True)
            _atomic_write(self._file(name, "zarr.json"), self._metadata(name, full, value.dtype))
            self.arrays[name] = (full, value.dtype)
        if value.size == 0:
            return
        chunk_shape = self._chunk_shape(full)
        if value.shape != chunk_shape:
            # The last chunk: zarr's chunks have their full shape, the rest filled.
            padded = np.full(chunk_shape, np.nan if value.dtype.kind == "f" else 0, value.dtype)
            padded[: value.shape[0]] = value
            value = padded
        _atomic_write(self._chunk_file(name, index, value.ndim), value.data.cast("B"))
