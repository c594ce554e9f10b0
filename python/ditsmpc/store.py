"""The on-disk store of long studies: ``monte_carlo(..., store=PATH)``, ``sweep(..., store=PATH)``
and ``open_store(PATH)``. See docs/STORE.md.

Format: Apache Parquet through ``pyarrow``, one file per chunk of seeds. Parquet because the
results are a table (one row per seed, a handful of scalar columns), because every usual tool
reads it (pandas, polars, DuckDB, R, Spark) with exact float64 columns, and because one
immutable file per chunk makes an atomic write trivial: write a temporary file, ``fsync``, rename
(POSIX ``rename`` is atomic), ``fsync`` the folder. Zarr would mean resizing arrays and
rewriting their metadata on every append: several files changed per chunk, none of them atomic
together, which is what a kill must not catch half done.

Layout of a Monte Carlo store::

    PATH/
      manifest.json            the study: identity (below), its sha256, seeds count, chunk size,
                               method, scenario name and controller config (written once, atomically)
      seeds.parquet            the seeds, in order (one uint64 column ``seed``)
      chunks/
        00000000-<h>.parquet   chunk 0: rows for seeds[0:K]; <h> = first 16 hex digits of the
        00000001-<h>.parquet   sha256 of the file's bytes, checked before the file is read
        .tmp-...               a write in progress (or killed): never read, removed on resume
      corrupt/                 chunks that failed their checks, moved aside, then recomputed
      .lock                    held (flock) by the one process writing the study

A sweep store holds ``manifest.json`` (kind ``"sweep"``: base controller, scenario, grid, seeds,
chunk size, version) and ``configs/000000/``, ``configs/000001/``, ...: one Monte Carlo store per
configuration, in the order of the grid's combinations.

Study identity (a different one on an existing store is refused, naming what differs): the
controller's configuration and plant (``_controller_identity``), the scenario's JSON, the seeds
(count and sha256), ``chunk_size``, the package version, and for a sweep the grid. Not part of
it: ``n_threads``, ``executor``, ``progress``, which do not change a row.

Every chunk is checked before it is used: its name's checksum against its bytes, the Parquet
footer and schema, the study's sha256 and the chunk index in its key-value metadata, its row
count and its seeds against the manifest's seeds. A chunk that fails is never read as data: the
writer moves it to ``corrupt/`` and recomputes it, ``open_store`` skips it with a warning. Each
seed belongs to exactly one chunk and a chunk is used once (a second valid file for the same
chunk is ignored), so no seed is ever lost or counted twice, whatever retries an executor made.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import hashlib
import itertools
import json
import os
import re
import sys
import time
import uuid
import warnings
from pathlib import Path
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ditsmpc import _core
from ditsmpc import _validate as check
from ditsmpc import batch as _batch
from ditsmpc.scenario import Scenario

FORMAT = "ditsmpc-store"
FORMAT_VERSION = 1

#: Seeds per chunk (the write unit, and the executor's unit) when ``chunk_size`` is not given.
#: A chunk of 1000 seeds is about 40 KiB on disk; writing it (fsync included) took about 11 ms,
#: 0.16 % of computing it on paper_main (benches/bench_store.py, BENCHMARKS.md). Part of a
#: study's identity.
DEFAULT_CHUNK_SIZE = 1000

#: Test hook: seconds to sleep between writing (and fsyncing) a chunk's temporary file and
#: renaming it, after printing ``PAUSED-BEFORE-RENAME <path>`` to stderr, so that a test can kill
#: the process exactly inside a write. Unset in normal use.
PAUSE_ENV = "DITSMPC_STORE_PAUSE_BEFORE_RENAME"

_COLUMNS: Tuple[Tuple[str, str], ...] = (
    ("seed", "uint64"),
    *((m, "float64") for m in _batch.METRICS),
    ("steps", "int64"),
    ("success", "bool"),
    ("failed_step", "int64"),
)
_CHUNK_NAME = re.compile(r"^(\d{8})-([0-9a-f]{16})\.parquet$")
_OWNED = {"manifest.json", "seeds.parquet", "chunks", "corrupt", "configs", ".lock"}


def _pa() -> Tuple[Any, Any]:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("store=: the on-disk store needs pyarrow: pip install 'ditsmpc[store]'") from exc
    return pa, pq


# ---------------------------------------------------------------------------------------------
# Identity


def _controller_identity(controller: _core.Controller) -> Dict[str, Any]:
    """The controller's configuration document, plant and user model included, without its
    memory (what changes a run: ``simulate`` works on a reset copy)."""
    return json.loads(controller.to_json())


def _jsonable(name: str, value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_jsonable(name, v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise _core.ParameterError(f"{name}: with store=, values must be numbers, strings or lists of them, got {type(value).__name__}")


def _seeds_identity(seeds: Sequence[int]) -> Dict[str, Any]:
    arr = np.asarray(seeds, dtype=np.uint64)
    return {"count": int(arr.size), "sha256": hashlib.sha256(arr.astype("<u8").tobytes()).hexdigest()}


def _digest(identity: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()


def _short(value: Any) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 60 else text[:57] + "..."


def _differences(stored: Any, given: Any, prefix: str = "") -> List[str]:
    if isinstance(stored, dict) and isinstance(given, dict) and prefix != "seeds":
        out = []
        for key in sorted(set(stored) | set(given), key=str):
            where = f"{prefix}.{key}" if prefix else str(key)
            if key not in stored:
                out.append(f"{where} (not in the stored study)")
            elif key not in given:
                out.append(f"{where} (only in the stored study)")
            else:
                out += _differences(stored[key], given[key], where)
        return out
    if stored == given:
        return []
    if prefix == "seeds":
        return [f"seeds (stored: {stored.get('count')} seeds, sha256 {str(stored.get('sha256'))[:12]}; given: {given.get('count')} seeds, sha256 {str(given.get('sha256'))[:12]})"]
    return [f"{prefix} (stored {_short(stored)}, given {_short(given)})"]


def _path(store: Any) -> Path:
    if isinstance(store, bool) or not isinstance(store, (str, os.PathLike)):
        raise _core.ParameterError(f"store: expected a path (str or os.PathLike), got {type(store).__name__}")
    path = Path(os.fspath(store))
    if str(path) == "":
        raise _core.ParameterError("store: expected a path, got an empty string")
    if path.exists() and not path.is_dir():
        raise _core.ParameterError(f"store: {path} exists and is not a folder")
    return path


# ---------------------------------------------------------------------------------------------
# Atomic files


def _fsync_dir(path: Path) -> None:
    if os.name != "posix":  # pragma: no cover - Windows cannot open a folder
        return
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _atomic_write(final: Path, data: bytes, pause: bool = False) -> None:
    """Write ``data`` to ``final`` so that ``final`` is either absent or whole: a temporary file
    in the same folder, fsync, rename, fsync of the folder."""
    tmp = final.parent / f".tmp-{final.name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    delay = os.environ.get(PAUSE_ENV) if pause else None
    if delay:
        print(f"PAUSED-BEFORE-RENAME {tmp}", file=sys.stderr, flush=True)
        time.sleep(float(delay))
    os.replace(tmp, final)
    _fsync_dir(final.parent)


def _schema(names: Sequence[str]) -> Any:
    pa, _ = _pa()
    kinds = dict(_COLUMNS)
    return pa.schema([(name, getattr(pa, "bool_" if kinds[name] == "bool" else kinds[name])()) for name in names])


def _arrow(pa: Any, values: np.ndarray, kind: Any) -> Any:
    """An Arrow array sharing the bytes of ``values`` (``pa.array`` would import pandas: 0.3 s)."""
    if kind == pa.bool_():
        data = np.packbits(values.astype(bool), bitorder="little")
    else:
        data = np.ascontiguousarray(values, dtype=kind.to_pandas_dtype())
    return pa.Array.from_buffers(kind, len(values), [None, pa.py_buffer(data)])


def _numpy(array: Any) -> np.ndarray:
    """A copy of an Arrow array without nulls as NumPy (``to_numpy`` would import pandas)."""
    pa, _ = _pa()
    n, offset, data = len(array), array.offset, array.buffers()[1]
    if array.type == pa.bool_():
        bits = np.unpackbits(np.frombuffer(data, dtype=np.uint8), bitorder="little")
        return bits[offset : offset + n].astype(bool)
    dtype = np.dtype(array.type.to_pandas_dtype()).newbyteorder("<")
    return np.frombuffer(data, dtype=dtype, count=n, offset=offset * dtype.itemsize).astype(dtype.newbyteorder("="))


def _parquet_bytes(columns: Mapping[str, Any], metadata: Mapping[str, str]) -> bytes:
    pa, pq = _pa()
    schema = _schema([name for name, _ in _COLUMNS if name in columns]).with_metadata({k.encode(): v.encode() for k, v in metadata.items()})
    table = pa.Table.from_arrays([_arrow(pa, np.asarray(columns[f.name]), f.type) for f in schema], schema=schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="zstd")
    return bytes(sink.getvalue().to_pybytes())


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: no lock, one writer is the user's duty
        yield
        return
    fd = os.open(path / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise _core.ParameterError(f"store: {path} is being written by another running study") from None
        yield
    finally:
        os.close(fd)  # releases the lock (the kernel also releases it when a process dies)


# ---------------------------------------------------------------------------------------------
# Reading chunks


def _read_manifest(path: Path) -> Optional[Dict[str, Any]]:
    try:
        text = (path / "manifest.json").read_text()
    except FileNotFoundError:
        return None
    try:
        manifest = json.loads(text)
        ok = manifest.get("format") == FORMAT
    except (ValueError, AttributeError):
        ok = False
    if not ok:
        raise _core.ParameterError(f"store: {path / 'manifest.json'} is not a ditsmpc store manifest")
    if manifest.get("format_version") != FORMAT_VERSION:
        raise _core.ParameterError(f"store: {path} has format version {manifest.get('format_version')}, this ditsmpc reads {FORMAT_VERSION}")
    return dict(manifest)


def _read_seeds(path: Path) -> np.ndarray:
    _, pq = _pa()
    return _numpy(pq.ParquetFile(path / "seeds.parquet").read().column("seed").combine_chunks())


def _check_chunk(file: Path, manifest: Mapping[str, Any], seeds: np.ndarray) -> Tuple[int, Dict[str, np.ndarray]]:
    """(chunk index, columns) of a chunk file, or ValueError saying why it cannot be used."""
    pa, pq = _pa()
    match = _CHUNK_NAME.match(file.name)
    if match is None:
        raise ValueError("not a chunk name")
    index, checksum = int(match.group(1)), match.group(2)
    data = file.read_bytes()
    if hashlib.sha256(data).hexdigest()[:16] != checksum:
        raise ValueError("checksum mismatch (corrupt or truncated)")
    try:
        table = pq.ParquetFile(pa.BufferReader(data)).read()
    except Exception as exc:  # pyarrow raises several types for a bad footer or page
        raise ValueError(f"unreadable Parquet: {exc}") from None
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    if meta.get("ditsmpc.study") != manifest["study"] or meta.get("ditsmpc.chunk") != str(index):
        raise ValueError("belongs to another study or chunk")
    size = int(manifest["chunk_size"])
    expected = seeds[index * size : (index + 1) * size]
    if index >= int(manifest["n_chunks"]) or table.num_rows != len(expected):
        raise ValueError("wrong row count")
    names = [name for name, _ in _COLUMNS]
    if not table.schema.remove_metadata().equals(_schema(names)):
        raise ValueError("wrong columns")
    if any(table.column(name).null_count for name in names):
        raise ValueError("missing values")
    columns = {name: _numpy(table.column(name).combine_chunks()) for name in names}
    if not np.array_equal(columns["seed"], expected):
        raise ValueError("its seeds are not the chunk's seeds")
    return index, columns


def _scan(path: Path, manifest: Mapping[str, Any], seeds: np.ndarray, quarantine: bool) -> Dict[int, Dict[str, np.ndarray]]:
    """The valid chunks of a store (index -> columns). A bad chunk is moved to ``corrupt/``
    (``quarantine``, by the writer) or skipped, with a warning; temporary files are ignored."""
    chunks: Dict[int, Dict[str, np.ndarray]] = {}
    folder = path / "chunks"
    if not folder.is_dir():
        return chunks
    for file in sorted(folder.iterdir()):
        if file.name.startswith("."):
            continue
        try:
            index, columns = _check_chunk(file, manifest, seeds)
        except (ValueError, OSError) as exc:
            if isinstance(exc, FileNotFoundError):
                continue  # removed meanwhile
            action = "moved to corrupt/, to be recomputed" if quarantine else "skipped"
            warnings.warn(f"store: chunk {file.name} of {path} cannot be used ({exc}); {action}", RuntimeWarning, stacklevel=3)
            if quarantine:
                (path / "corrupt").mkdir(exist_ok=True)
                os.replace(file, path / "corrupt" / f"{file.name}.{uuid.uuid4().hex[:8]}")
            continue
        chunks.setdefault(index, columns)  # a second valid copy of a chunk is the same seeds: once
    return chunks


def _result(manifest: Mapping[str, Any], chunks: Mapping[int, Mapping[str, np.ndarray]]) -> _batch.MonteCarloResult:
    merged: Dict[str, Any] = _batch._merge([chunks[i] for i in sorted(chunks)])
    info = manifest["result"]
    return _batch.MonteCarloResult(**merged, method=info["method"], scenario=info["scenario"], config=dict(info["config"]))


# ---------------------------------------------------------------------------------------------
# Writing a Monte Carlo study


def _refuse_foreign(path: Path) -> None:
    """A folder without a manifest is taken as a new store only if it holds nothing else."""
    if path.is_dir() and not (path / "manifest.json").exists():
        foreign = sorted(p.name for p in path.iterdir() if p.name not in _OWNED and not p.name.startswith(".tmp-"))
        if foreign:
            raise _core.ParameterError(f"store: {path} is a folder that is not a ditsmpc store (it holds {', '.join(foreign[:3])})")


def _prepare(path: Path, identity: Dict[str, Any], extra: Dict[str, Any], seeds: Optional[np.ndarray]) -> Dict[str, Any]:
    """The store's manifest: the existing one if it holds ``identity``, else a new store (a
    different study is refused, naming what differs)."""
    manifest = _read_manifest(path)
    if manifest is not None:
        if manifest.get("identity") != identity:
            diff = _differences(manifest.get("identity", {}), identity)
            raise _core.ParameterError(f"store: {path} holds a different study; it differs in: {'; '.join(diff[:6])}")
        return manifest
    _refuse_foreign(path)
    path.mkdir(parents=True, exist_ok=True)
    if seeds is not None:
        _atomic_write(path / "seeds.parquet", _parquet_bytes({"seed": seeds}, {}))
    manifest = {"format": FORMAT, "format_version": FORMAT_VERSION, "study": _digest(identity), "identity": identity, **extra,
                "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    # The manifest last: a store with a manifest has everything it names.
    _atomic_write(path / "manifest.json", json.dumps(manifest, indent=1, sort_keys=True).encode())
    _fsync_dir(path.parent)
    return manifest


def monte_carlo(
    store: Any,
    controller: _core.Controller,
    scenario: Scenario,
    seeds: List[int],
    n_threads: Optional[int],
    executor: Any,
    progress: Any,
    chunk_size: Optional[int],
    trajectories: bool,
    lanes: str = "auto",
) -> _batch.MonteCarloResult:
    """``batch.monte_carlo`` with ``store=``: computes the chunks the store lacks, writes each as
    it completes and returns the whole study, read from the store and the new chunks."""
    path = _path(store)
    if trajectories:
        raise _core.ParameterError(
            "trajectories: not stored; with store= only the per-seed metrics are kept. A seed's time "
            "series is simulate(controller, scenario, seed), bit-identical to its row: rerun the seeds you need"
        )
    size = DEFAULT_CHUNK_SIZE if chunk_size is None else chunk_size
    seed_arr = np.asarray(seeds, dtype=np.uint64)
    n_chunks = (len(seeds) + size - 1) // size
    text = scenario.to_json()
    identity = {
        "kind": "monte_carlo",
        "controller": _controller_identity(controller),
        "scenario": json.loads(text),
        "seeds": _seeds_identity(seeds),
        "chunk_size": size,
        "version": _core.__version__,
    }
    extra = {"kind": "monte_carlo", "n_seeds": len(seeds), "n_chunks": n_chunks, "chunk_size": size,
             "result": {"method": controller.method, "scenario": scenario.name, "config": controller.config}}
    _refuse_foreign(path)
    path.mkdir(parents=True, exist_ok=True)
    with _locked(path):
        manifest = _prepare(path, identity, extra, seed_arr)
        (path / "chunks").mkdir(exist_ok=True)
        for stale in [*path.glob(".tmp-*"), *(path / "chunks").glob(".tmp-*")]:
            stale.unlink()  # a write that was killed; we hold the lock, so nobody else is writing
        chunks = _scan(path, manifest, seed_arr, quarantine=True)
        _compute(path, manifest, chunks, controller, text, seeds, size, n_threads, executor, progress, lanes)
    return _result(manifest, chunks)


def _write_chunk(path: Path, manifest: Mapping[str, Any], index: int, raw: Mapping[str, Any]) -> Dict[str, np.ndarray]:
    columns = {name: np.asarray(raw[name], dtype=kind if kind != "bool" else bool) for name, kind in _COLUMNS}
    data = _parquet_bytes(columns, {"ditsmpc.study": manifest["study"], "ditsmpc.chunk": str(index)})
    _atomic_write(path / "chunks" / f"{index:08d}-{hashlib.sha256(data).hexdigest()[:16]}.parquet", data, pause=True)
    return columns


def _compute(
    path: Path,
    manifest: Mapping[str, Any],
    chunks: Dict[int, Dict[str, np.ndarray]],
    controller: _core.Controller,
    text: str,
    seeds: List[int],
    size: int,
    n_threads: Optional[int],
    executor: Any,
    progress: Any,
    lanes: str = "auto",
) -> None:
    missing = [i for i in range(int(manifest["n_chunks"])) if i not in chunks]
    resumed = len(seeds) - sum(len(seeds[i * size : (i + 1) * size]) for i in missing)
    own_bar = not hasattr(progress, "update")
    bar: Any = progress
    if own_bar and progress:
        from tqdm.auto import tqdm

        desc = f"{controller.method} on {scenario_name(manifest)}" + (f" ({resumed} resumed)" if resumed else "")
        bar = tqdm(total=len(seeds), initial=resumed, desc=desc, unit="seed", leave=False)
    elif own_bar:
        bar = None
    elif resumed:
        bar.update(resumed)
    futures: Dict[Any, int] = {}
    try:
        if executor is None:
            for i in missing:
                last = [0]

                def report(n: int) -> None:
                    bar.update(n - last[0])
                    last[0] = n

                part = seeds[i * size : (i + 1) * size]
                raw = _core.monte_carlo(controller, text, part, n_threads, report if bar is not None else None, False, lanes)
                chunks[i] = _write_chunk(path, manifest, i, raw)
                if bar is not None:
                    report(len(part))
        else:
            for i in missing:
                futures[_batch._submit(executor, controller, text, seeds[i * size : (i + 1) * size], n_threads, False, lanes)] = i
            for fut in concurrent.futures.as_completed(futures):
                i = futures.pop(fut)
                chunks[i] = _write_chunk(path, manifest, i, fut.result())
                if bar is not None:
                    bar.update(len(chunks[i]["seed"]))
    except KeyboardInterrupt as exc:
        # Counted on disk: a chunk renamed into place just before the interrupt counts too.
        on_disk = {int(m.group(1)) for m in map(_CHUNK_NAME.match, os.listdir(path / "chunks")) if m} | set(chunks)
        kept = sum(len(seeds[i * size : (i + 1) * size]) for i in on_disk)
        raise KeyboardInterrupt(
            f"monte_carlo interrupted: {kept} of {len(seeds)} seeds completed and kept in the store {path} "
            f"({len(on_disk)} of {manifest['n_chunks']} chunks); call again with the same arguments to resume"
        ) from exc
    finally:
        for fut in futures:
            fut.cancel()
        if bar is not None and own_bar:
            bar.close()


def scenario_name(manifest: Mapping[str, Any]) -> str:
    return str(manifest["result"]["scenario"] or "scenario")


# ---------------------------------------------------------------------------------------------
# Sweeps


class SweepStore:
    """The sweep's folder: ``config(i)`` is the Monte Carlo store of the i-th combination."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def config(self, i: int) -> Path:
        return self.path / "configs" / f"{i:06d}"


def sweep_store(
    store: Any,
    controller: _core.Controller,
    scenario: Scenario,
    names: Sequence[str],
    columns: Sequence[Sequence[Any]],
    seeds: Any,
    chunk_size: Optional[int],
) -> SweepStore:
    """Opens (or creates) the store of ``sweep(..., store=PATH)``; refuses a different sweep."""
    path = _path(store)
    values = [_jsonable(f"grid[{n}]", list(c)) for n, c in zip(names, columns)]
    size = DEFAULT_CHUNK_SIZE if chunk_size is None else check.integer("chunk_size", chunk_size, 1)
    identity = {
        "kind": "sweep",
        "controller": _controller_identity(controller),
        "scenario": json.loads(scenario.to_json()),
        "grid": {"names": list(names), "values": values},
        "seeds": _seeds_identity(_batch._seed_list(seeds)),
        "chunk_size": size,
        "version": _core.__version__,
    }
    n_configs = int(np.prod([len(v) for v in values])) if values else 1
    _refuse_foreign(path)
    path.mkdir(parents=True, exist_ok=True)
    with _locked(path):
        _prepare(path, identity, {"kind": "sweep", "n_configs": n_configs, "chunk_size": size,
                                  "result": {"names": list(names), "values": values}}, None)
    return SweepStore(path)


# ---------------------------------------------------------------------------------------------
# Reading


def open_store(store: Any) -> Any:
    """The results held by a store, without computing anything: a ``MonteCarloResult`` of the
    completed chunks (in seed order) for ``monte_carlo(..., store=PATH)``, or the sweep's table
    (a pandas DataFrame, else a list of dicts) with one row per configuration that has completed
    chunks, for ``sweep(..., store=PATH)``. Usable while a study is still writing the store: a
    partial result has fewer seeds (``len(result.seed)``; the ``seeds`` column of a sweep row)
    than the study. Corrupt or truncated chunks are skipped with a warning, never read.

    Parameters
    ----------
    store
        The folder given as ``store=`` (``str`` or ``os.PathLike``).

    Returns
    -------
    MonteCarloResult or pandas.DataFrame or list of dict
        A sweep's table carries ``DataFrame.attrs["units"]`` as ``sweep``'s does.

    Raises
    ------
    ParameterError
        The folder is not a ditsmpc store (no ``manifest.json``).

    Examples
    --------
    >>> ctrl, sc = Controller.stable("ditsmpc"), scenarios.paper_main.replace(duration=1.0)
    >>> res = monte_carlo(ctrl, sc, 6, store=tmp_path / "mc", chunk_size=4, progress=False)
    >>> back = ditsmpc.open_store(tmp_path / "mc")
    >>> bool((back.iafv == res.iafv).all()), len(back.seed)
    (True, 6)
    """
    path = _path(store)
    manifest = _read_manifest(path)
    if manifest is None:
        raise _core.ParameterError(f"store: {path} is not a ditsmpc store (no manifest.json)")
    if manifest["kind"] == "monte_carlo":
        return _result(manifest, _scan(path, manifest, _read_seeds(path), quarantine=False))
    info = manifest["result"]
    rows = []
    for i, combo in enumerate(itertools.product(*info["values"])):
        sub = SweepStore(path).config(i)
        sub_manifest = _read_manifest(sub) if sub.is_dir() else None
        if sub_manifest is None:
            continue
        res = _result(sub_manifest, _scan(sub, sub_manifest, _read_seeds(sub), quarantine=False))
        if len(res.seed):
            rows.append({**dict(zip(info["names"], combo)), "method": res.method, **res.summary()})
    try:
        import pandas as pd
    except ImportError:
        return rows
    table = pd.DataFrame(rows)
    table.attrs["units"] = _batch.summary_units()
    return table


def status(store: Any) -> Dict[str, Any]:
    """How far a Monte Carlo store is: ``{"n_seeds", "seeds_done", "n_chunks", "chunks_done"}``."""
    path = _path(store)
    manifest = _read_manifest(path)
    if manifest is None or manifest["kind"] != "monte_carlo":
        raise _core.ParameterError(f"store: {path} is not a Monte Carlo store")
    chunks = _scan(path, manifest, _read_seeds(path), quarantine=False)
    return {"n_seeds": manifest["n_seeds"], "seeds_done": sum(len(c["seed"]) for c in chunks.values()),
            "n_chunks": manifest["n_chunks"], "chunks_done": len(chunks)}


__all__ = ["DEFAULT_CHUNK_SIZE", "open_store", "status"]
