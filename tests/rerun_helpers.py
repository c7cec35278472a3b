"""Reading ``.rrd`` recordings back with the Rerun SDK in tests (its reading API changed across
versions: ``rerun.chunk.RrdReader`` in recent ones, ``rerun.dataframe.load_recording`` in older)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Entity:
    static: bool = False
    steps: list[int] = field(default_factory=list)  # one per logged row, sorted
    values: dict[str, list] = field(default_factory=dict)  # component -> values per row (step order)
    timelines: set[str] = field(default_factory=set)


def load_rrd(path: str | Path) -> dict[str, Entity]:
    """Entity path (no leading '/') -> what was logged there, on the ``step`` timeline."""
    try:
        from rerun.chunk import RrdReader
    except ImportError:  # rerun-sdk < 0.4x
        return _load_dataframe(path)
    out: dict[str, Entity] = {}
    for chunk in RrdReader(str(path)).stream().collect().stream():
        name = chunk.entity_path.lstrip("/")
        if name.startswith("__properties"):
            continue
        ent = out.setdefault(name, Entity())
        ent.timelines.update(chunk.timeline_names)
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if chunk.is_static:
            ent.static = True
            steps = [None] * batch.num_rows
        else:
            steps = batch.column("step").to_pylist() if "step" in names else [None] * batch.num_rows
        comps = [n for n in names if ":" in n]
        rows = list(zip(steps, *[batch.column(c).to_pylist() for c in comps]))
        for row in rows:
            if row[0] is not None:
                ent.steps.append(int(row[0]))
            for c, v in zip(comps, row[1:]):
                ent.values.setdefault(c.split(":", 1)[1], []).append(v)
    for ent in out.values():
        order = sorted(range(len(ent.steps)), key=ent.steps.__getitem__)
        ent.steps = [ent.steps[i] for i in order]
        if len(order) and all(len(v) == len(order) for v in ent.values.values()):
            ent.values = {k: [v[i] for i in order] for k, v in ent.values.items()}
    return out


# component names of the old dataframe API -> the archetype field names of the new one
_OLD_NAMES = {"position2d": "positions", "vector2d": "vectors", "scalar": "scalars", "imagebuffer": "buffer",
              "text": "text", "tensordata": "values", "linestrip2d": "strips"}


def _load_dataframe(path: str | Path) -> dict[str, Entity]:
    import rerun.dataframe as df

    rec = df.load_recording(str(path))
    names = sorted({c.entity_path for c in rec.schema().component_columns()})
    timelines = {c.name for c in rec.schema().index_columns()}
    out: dict[str, Entity] = {}
    for e in names:
        if e.startswith("/__properties"):
            continue
        view = rec.view(index="step", contents=e)
        ent = Entity()
        table = view.select_static().read_all()
        if table.num_rows and any(c.startswith(e + ":") for c in table.schema.names):
            ent.static = True
        else:
            table = view.select().read_all()
            ent.steps = [int(s) for s in table.column("step").to_pylist()]
            ent.timelines = {t for t in timelines if t in table.schema.names}
        for c in table.schema.names:
            if c.startswith(e + ":") and not c.endswith("Indicator"):
                comp = c.split(":", 1)[1].lower()
                ent.values[_OLD_NAMES.get(comp, comp)] = table.column(c).to_pylist()
        out[e.lstrip("/")] = ent
    return out


def scalars(ent: Entity) -> list[float]:
    """The values of a Scalars entity, one per row."""
    vals = ent.values.get("scalars") or ent.values.get("scalar") or []
    return [float(v[0]) if isinstance(v, list) else float(v) for v in vals]
