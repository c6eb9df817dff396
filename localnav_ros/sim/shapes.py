"""Objects as small composites of boxes (a chair is legs, a seat and a back), so they read as
what they are in depth and RGB while staying a few dozen triangles each."""

from __future__ import annotations

Bounds = tuple[tuple[float, float, float], tuple[float, float, float]]


def _rear(x0: float, y0: float, x1: float, y1: float, front: tuple[int, int], depth: float) -> tuple[float, float, float, float]:
    """The strip of a footprint furthest from its front, depth metres deep."""
    fx, fy = front
    if fx > 0:
        return x0, y0, x0 + depth, y1
    if fx < 0:
        return x1 - depth, y0, x1, y1
    if fy > 0:
        return x0, y0, x1, y0 + depth
    return x0, y1 - depth, x1, y1


def _front(x0: float, y0: float, x1: float, y1: float, front: tuple[int, int], depth: float) -> tuple[float, float, float, float]:
    """The strip of a footprint nearest its front, depth metres deep."""
    return _rear(x0, y0, x1, y1, (-front[0], -front[1]), depth)


def _box(r: tuple[float, float, float, float], z0: float, z1: float) -> Bounds:
    return (r[0], r[1], z0), (r[2], r[3], z1)


def _legs(x0: float, y0: float, x1: float, y1: float, z0: float, z1: float, t: float = 0.05) -> list[Bounds]:
    return [_box((x, y, x + t, y + t), z0, z1) for x in (x0, x1 - t) for y in (y0, y1 - t)]


def object_boxes(
    label: str,
    footprint: tuple[float, float, float, float],
    z0: float,
    height: float,
    front: tuple[int, int],
    sitting: bool = False,
) -> list[Bounds]:
    """The boxes of one object standing on z0 inside footprint (x0, y0, x1, y1), front facing `front`.

    front is a unit axis (+-1, 0) or (0, +-1): the side a person would use (a chair's seat edge,
    a sofa's open side). A 'person' with sitting=True is posed on a seat 0.45 m high.
    """
    x0, y0, x1, y1 = footprint
    top = z0 + height
    if label in ("table", "stool"):
        return [_box(footprint, top - 0.04, top), *_legs(x0, y0, x1, y1, z0, top - 0.04)]
    if label == "chair":
        seat = z0 + 0.45
        return [
            _box(footprint, seat - 0.04, seat),
            _box(_rear(*footprint, front, 0.06), seat, top),
            *_legs(x0, y0, x1, y1, z0, seat - 0.04),
        ]
    if label == "sofa":
        w = 0.18
        arms = [(x0, y0, x0 + w, y1), (x1 - w, y0, x1, y1)] if front[1] else [(x0, y0, x1, y0 + w), (x0, y1 - w, x1, y1)]
        return [
            _box(footprint, z0, z0 + 0.45),
            _box(_rear(*footprint, front, 0.2), z0 + 0.45, top),
            *(_box(a, z0 + 0.45, z0 + 0.62) for a in arms),
        ]
    if label == "bed":
        return [_box(footprint, z0, top), _box(_rear(*footprint, front, 0.08), top, top + 0.45)]
    if label == "piano":
        return [_box(_rear(*footprint, front, 0.35), z0, top), _box(footprint, z0 + 0.65, z0 + 0.75)]
    if label in ("plant", "lighting"):
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        stem = (cx - 0.1, cy - 0.1, cx + 0.1, cy + 0.1)
        split = z0 + (0.35 if label == "plant" else height - 0.35)
        return [_box(stem, z0, split), _box(footprint, split, top)]
    if label == "toilet":
        return [_box(_front(*footprint, front, 0.45), z0, z0 + 0.42), _box(_rear(*footprint, front, 0.2), z0, top)]
    if label == "person":
        if not sitting:
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            head = (cx - 0.1, cy - 0.1, cx + 0.1, cy + 0.1)
            return [_box(footprint, z0, z0 + 0.85), _box(footprint, z0 + 0.85, top - 0.25), _box(head, top - 0.25, top)]
        seat = z0 + 0.45
        torso = _rear(*footprint, front, 0.25)
        cx, cy = (torso[0] + torso[2]) / 2, (torso[1] + torso[3]) / 2
        head = (cx - 0.1, cy - 0.1, cx + 0.1, cy + 0.1)
        shins = _front(*footprint, front, 0.12)
        return [
            _box(torso, seat, seat + 0.6),
            _box(head, seat + 0.6, seat + 0.85),
            _box(footprint, seat, seat + 0.15),
            _box(shins, z0, seat),
        ]
    return [_box(footprint, z0, top)]
