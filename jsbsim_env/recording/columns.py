"""Arrow columns for rerun chunks, built from numpy arrays.

An episode is sent as one chunk per entity (``rerun.chunk.Chunk.from_columns``) whose columns are
built here from whole-episode numpy arrays: rerun's archetype classes are costly per call in
Python, so they are used only to learn each component's descriptor and Arrow type, and for the
static archetypes, built once per process and cached.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import Chunk

_KINDS: dict = {}  # component name -> (descriptor, arrow list type, fixed-size items?)
_UNIFORM: dict = {}  # (items, items per row) -> list offsets
_MEMO: dict = {}  # memo()
_STATIC: dict = {}  # static()


class Column:
    """A component column for Chunk.from_columns: a descriptor and an arrow list array (one list per row)."""

    __slots__ = ("descriptor", "array")

    def __init__(self, descriptor, array):
        self.descriptor, self.array = descriptor, array

    def component_descriptor(self):
        return self.descriptor

    def as_arrow_array(self):
        return self.array


class TimeIndex:
    """A duration index column (seconds) for Chunk.from_columns, like rerun.TimeColumn(duration=...)."""

    __slots__ = ("name", "array")

    def __init__(self, name: str, seconds):
        self.name = name
        self.array = pa.array(np.round(np.asarray(seconds, float) * 1e9).astype("timedelta64[ns]"), pa.duration("ns"))

    def timeline_name(self) -> str:
        return self.name

    def as_arrow_array(self):
        return self.array


def _kind(name: str):
    """(descriptor, arrow list type, fixed-size items?) of a temporal component, e.g. "Scalars:scalars",
    learnt from rerun."""
    if not _KINDS:
        z3 = np.zeros((1, 3))
        for c in (
            *rr.Transform3D.columns(translation=z3, quaternion=[[0.0, 0.0, 0.0, 1.0]]),
            *rr.Scalars.columns(scalars=np.zeros((1, 1))),
            *rr.LineStrips3D.columns(strips=[z3], colors=[[0, 0, 0, 0]], radii=[1.0], labels=["x"]),
            *rr.TextLog.columns(text=["x"], level=["INFO"]),
            *rr.Ellipsoids3D.columns(centers=z3),
            *rr.Arrows3D.columns(origins=z3, vectors=z3),
        ):
            typ = c.as_arrow_array().type
            _KINDS[str(c.component_descriptor())] = (
                c.component_descriptor(),
                typ,
                pa.types.is_fixed_size_list(typ.value_type),
            )
    return _KINDS[name]


def offsets(lengths) -> pa.Array:
    """Arrow int32 list offsets of consecutive lists of the given lengths."""
    off = np.zeros(len(lengths) + 1, np.int32)
    np.cumsum(lengths, out=off[1:])
    return pa.array(off)


def column(name: str, values, per_row: int = 1, lengths=None) -> Column:
    """Column `name` from the flat values of all rows (numpy: a (n, k) array for fixed-size items, a
    list of strings, or an arrow array), `per_row` items in every row or the given row `lengths`."""
    descriptor, typ, fixed = _kind(name)
    if not isinstance(values, pa.Array):
        if fixed:
            values = pa.FixedSizeListArray.from_arrays(
                pa.array(np.asarray(values, np.float32).ravel()), type=typ.value_type
            )
        else:
            values = pa.array(np.ravel(values) if isinstance(values, np.ndarray) else values, type=typ.value_type)
    if lengths is not None:
        off = offsets(lengths)
    else:
        off = _UNIFORM.get((len(values), per_row))
        if off is None:
            if len(_UNIFORM) > 256:
                _UNIFORM.clear()
            off = _UNIFORM[len(values), per_row] = pa.array(np.arange(0, len(values) + 1, per_row, dtype=np.int32))
    return Column(descriptor, pa.ListArray.from_arrays(off, values, type=typ))


def memo(key, make):
    """make(), kept per process under key (arrays and columns that depend on shapes and names only)."""
    v = _MEMO.get(key)
    if v is None:
        if len(_MEMO) > 1024:
            _MEMO.clear()
        v = _MEMO[key] = make()
    return v


def strips(pts: np.ndarray, strip_offsets) -> pa.Array:
    """The inner LineStrip3D arrow array of consecutive strips from points (n, 3); strip_offsets: the
    arrow int32 offsets of the strips (from offsets())."""
    strip = _kind("LineStrips3D:strips")[1].value_type  # list<fixed_size_list<float, 3>>
    vecs = pa.FixedSizeListArray.from_arrays(pa.array(np.asarray(pts, np.float32).ravel()), type=strip.value_type)
    return pa.ListArray.from_arrays(strip_offsets, vecs, type=strip)


def rgba32(colors) -> np.ndarray:
    """(n, 4) uint8 RGBA -> rerun's packed 0xRRGGBBAA uint32."""
    c = np.asarray(colors, np.uint32)
    return (c[:, 0] << 24) | (c[:, 1] << 16) | (c[:, 2] << 8) | c[:, 3]


def repeated(archetype, rows: int) -> list[Column]:
    """An archetype's component batches as columns of `rows` rows, the whole batch in every row."""
    out = []
    for b in archetype.as_component_batches():
        arr = b.as_arrow_array()
        n = len(arr)
        out.append(
            Column(
                b.component_descriptor(),
                pa.ListArray.from_arrays(
                    pa.array(np.arange(0, n * rows + 1, n, dtype=np.int32)),
                    arr.take(pa.array(np.tile(np.arange(n), rows))),
                ),
            )
        )
    return out


def static(key, make, chunk: bool = True):
    """Static archetypes, the same in every episode, built once per process: make() returns one or a
    tuple of archetypes, key holds everything they are made of. Returns a static chunk, to be moved
    to each episode's entity (Chunk.with_entity_path: a new chunk id, the same row), or, with
    chunk=False, its one-row columns."""
    a = _STATIC.get((key, chunk))
    if a is None:
        if len(_STATIC) > 1024:
            _STATIC.clear()
        made = make()
        cols = []
        for archetype in made if isinstance(made, tuple) else (made,):
            for b in archetype.as_component_batches():
                arr = b.as_arrow_array()
                cols.append(
                    Column(b.component_descriptor(), pa.ListArray.from_arrays(pa.array([0, len(arr)], pa.int32()), arr))
                )
        a = _STATIC[key, chunk] = Chunk.from_columns("/static_template", (), cols) if chunk else cols
    return a
