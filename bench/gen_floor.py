#!/usr/bin/env python3
"""A random office floor as a hybridmap world file (TOML), for benchmarks on floors no one
tuned on.

The corridor (1.8-2.4 m wide) is straight or bent into an L; rooms of random widths
(3-6 m) and depths (4-7 m) line it on both sides, each with a door of 0.9-1.2 m onto it,
and some neighbours share an opening of 1.6-2.0 m. Every room is furnished by rejection
sampling, clear of its doors: pieces of every kind against the walls (sideboard, shelf,
cabinet, kitchenette, fridge, workbench, box), free-standing tables and desks with chairs,
free chairs and boxes; some rooms get two tables of nearly the same height near each
other, or a table beside a sideboard of nearly its height. Two people walk the corridor
(`simulate --people`). The whole building is turned by a random angle. Scan stops are
left to the simulator (the most open place of each room).

Usage: bench/gen_floor.py SEED [straight|L] > floor.toml   (default: the seed chooses)
"""
import math
import random
import sys

WALL = 0.12          # inner walls
OUTER = 0.24         # outer walls
AGAINST_WALL = ["sideboard", "shelf", "cabinet", "kitchenette", "fridge", "workbench", "box"]
SIZES = {  # length, depth, height (the world's defaults, heights varied a little)
    "table": (1.6, 0.8, 0.74), "desk": (1.6, 0.8, 0.74), "chair": (0.46, 0.46, 0.9),
    "cabinet": (1.0, 0.45, None), "sideboard": (1.6, 0.45, 0.75), "shelf": (1.0, 0.35, 1.8),
    "workbench": (2.0, 0.8, 0.9), "kitchenette": (2.4, 0.6, 0.9), "fridge": (0.6, 0.65, 1.8),
    "box": (0.5, 0.4, 0.4),
}


class Floor:
    def __init__(self, rng):
        self.rng = rng
        self.rooms = []      # (name, kind, polygon as [(x, y)])
        self.doors = []      # (x, y, width, "door" | "opening")
        self.pieces = []     # (kind, x, y, yaw_deg, (l, d, h) or None)
        self.people = []     # [(x, y), ...]

    def rect_room(self, name, kind, x0, y0, x1, y1):
        self.rooms.append((name, kind, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
        return (x0, y0, x1, y1)


def split(rng, length, lo=3.0, hi=6.0):
    """Widths summing to `length`, each in [lo, hi] where the length allows."""
    n = max(1, round(length / rng.uniform(lo, hi)))
    cuts = sorted(rng.uniform(0.0, 1.0) for _ in range(n - 1))
    widths, last = [], 0.0
    for c in cuts + [1.0]:
        widths.append((c - last) * length)
        last = c
    # Even out pieces below `lo`.
    while len(widths) > 1 and min(widths) < lo:
        k = widths.index(min(widths))
        small = widths.pop(k)
        widths[max(k - 1, 0)] += small
    return widths


def row_of_rooms(f, prefix, along_x, fixed0, fixed1, start, widths, door_line, corridor_span):
    """Rooms side by side along x (or y) between `fixed0` and `fixed1` across, from `start`;
    each gets a door on the line `door_line` within `corridor_span`. Returns the rooms."""
    out, pos = [], start
    for k, w in enumerate(widths):
        a0, a1 = pos, pos + w
        if along_x:
            rect = f.rect_room(f"{prefix}{k + 1}", "office", a0, min(fixed0, fixed1), a1, max(fixed0, fixed1))
        else:
            rect = f.rect_room(f"{prefix}{k + 1}", "office", min(fixed0, fixed1), a0, max(fixed0, fixed1), a1)
        lo, hi = max(a0, corridor_span[0]) + 0.7, min(a1, corridor_span[1]) - 0.7
        dw = f.rng.uniform(0.9, 1.2)
        if hi - lo > dw:
            d = f.rng.uniform(lo + dw / 2, hi - dw / 2)
            x, y = (d, door_line) if along_x else (door_line, d)
            f.doors.append((x, y, dw, "door"))
        elif k > 0:
            # Too little of it on the corridor: a door into its neighbour instead.
            mid = (fixed0 + fixed1) / 2
            x, y = (a0, mid) if along_x else (mid, a0)
            f.doors.append((x, y, dw, "door"))
        out.append(rect)
        # An opening to the next room on this side.
        if k + 1 < len(widths) and f.rng.random() < 0.3 and abs(fixed1 - fixed0) > 3.5:
            ow = f.rng.uniform(1.6, 2.0)
            mid = (fixed0 + fixed1) / 2 + f.rng.uniform(-0.4, 0.4)
            x, y = (a1, mid) if along_x else (mid, a1)
            f.doors.append((x, y, ow, "opening"))
        pos = a1
    return out


def layout(rng, shape):
    f = Floor(rng)
    c = rng.uniform(1.8, 2.4)
    ds, dn = rng.uniform(4.0, 7.0), rng.uniform(4.0, 7.0)
    la = rng.uniform(12.0, 24.0)
    if shape == "straight":
        f.rooms.append(("corridor", "hallway", [(0, ds), (la, ds), (la, ds + c), (0, ds + c)]))
        row_of_rooms(f, "room_s", True, 0.0, ds, 0.0, split(rng, la), ds, (0.0, la))
        row_of_rooms(f, "room_n", True, ds + c, ds + c + dn, 0.0, split(rng, la), ds + c, (0.0, la))
        f.people.append([(0.6, ds + c / 2), (la - 0.6, ds + c / 2)])
        return f, (la, ds + c + dn)
    # An L: corridor A along x, corridor B north from A's east end.
    lb = rng.uniform(7.0, 16.0)
    de = rng.uniform(4.0, 6.5)
    f.rooms.append(("corridor", "hallway", [
        (0, ds), (la + c, ds), (la + c, ds + c + lb), (la, ds + c + lb), (la, ds + c), (0, ds + c)]))
    row_of_rooms(f, "room_s", True, 0.0, ds, 0.0, split(rng, la + c + de), ds, (0.0, la + c))
    row_of_rooms(f, "room_n", True, ds + c, ds + c + dn, 0.0, split(rng, la), ds + c, (0.0, la))
    row_of_rooms(f, "room_e", False, la + c, la + c + de, ds, split(rng, c + lb), la + c, (ds + c, ds + c + lb))
    if lb - dn >= 3.0:
        dw_ = rng.uniform(4.0, 6.0)
        row_of_rooms(f, "room_w", False, la - dw_, la, ds + c + dn, split(rng, lb - dn), la, (ds + c + dn, ds + c + lb))
    f.people.append([(0.6, ds + c / 2), (la + c / 2, ds + c / 2), (la + c / 2, ds + c + lb - 0.6)])
    return f, (la + c + de, ds + c + max(dn, lb))


def walls_of(f):
    """The rooms' edges as walls: collinear overlapping edges merged, an edge only one room
    has outer (thick)."""
    lines = {}  # (axis, coordinate) -> list of (a, b)
    for _, _, poly in f.rooms:
        for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1]):
            if abs(y0 - y1) < 1e-9:
                lines.setdefault(("h", round(y0, 6)), []).append((min(x0, x1), max(x0, x1)))
            else:
                lines.setdefault(("v", round(x0, 6)), []).append((min(y0, y1), max(y0, y1)))
    walls = []
    for (axis, k), spans in lines.items():
        cuts = sorted({v for s in spans for v in s})
        pieces = []
        for a, b in zip(cuts, cuts[1:]):
            n = sum(1 for s in spans if s[0] <= a + 1e-9 and s[1] >= b - 1e-9)
            if n:
                thick = OUTER if n == 1 else WALL
                if pieces and abs(pieces[-1][1] - a) < 1e-9 and pieces[-1][2] == thick:
                    pieces[-1][1] = b
                else:
                    pieces.append([a, b, thick])
        for a, b, thick in pieces:
            walls.append(((a, k), (b, k), thick) if axis == "h" else ((k, a), (k, b), thick))
    return walls


def furnish(f, rect, keep_out):
    """Pieces in the room `rect` (x0, y0, x1, y1), none within 1 m of a point of `keep_out`."""
    rng = f.rng
    x0, y0, x1, y1 = rect
    ix0, iy0, ix1, iy1 = x0 + WALL / 2, y0 + WALL / 2, x1 - WALL / 2, y1 - WALL / 2
    placed = []  # boxes (cx, cy, hx, hy) with their margins

    def free(cx, cy, hx, hy, margin):
        if cx - hx < ix0 - 1e-6 or cx + hx > ix1 + 1e-6 or cy - hy < iy0 - 1e-6 or cy + hy > iy1 + 1e-6:
            return False
        for (px, py) in keep_out:
            if abs(px - cx) < hx + 1.0 and abs(py - cy) < hy + 1.0:
                return False
        for (bx, by, bhx, bhy, bm) in placed:
            m = max(margin, bm)
            if abs(bx - cx) < hx + bhx + m and abs(by - cy) < hy + bhy + m:
                return False
        return True

    def put(kind, cx, cy, yaw, size, margin):
        l, d = size[0], size[1]
        hx, hy = (l / 2, d / 2) if yaw % 180 == 0 else (d / 2, l / 2)
        if not free(cx, cy, hx, hy, margin):
            return False
        placed.append((cx, cy, hx, hy, margin))
        f.pieces.append((kind, cx, cy, yaw, size))
        return True

    def size_of(kind, height=None):
        l, d, h = SIZES[kind]
        return (l, d, height if height is not None else h)

    def against_wall(kind, height=None, tries=40):
        size = size_of(kind, height)
        for _ in range(tries):
            side = rng.choice("snew")
            l, d = size[0], size[1]
            # yaw: the piece's -y side (its front) faces the room.
            if side == "s":
                cx, cy, yaw = rng.uniform(ix0 + l / 2, ix1 - l / 2), iy0 + d / 2 + 0.02, 0
            elif side == "n":
                cx, cy, yaw = rng.uniform(ix0 + l / 2, ix1 - l / 2), iy1 - d / 2 - 0.02, 180
            elif side == "w":
                cx, cy, yaw = ix0 + d / 2 + 0.02, rng.uniform(iy0 + l / 2, iy1 - l / 2), 270
            else:
                cx, cy, yaw = ix1 - d / 2 - 0.02, rng.uniform(iy0 + l / 2, iy1 - l / 2), 90
            if put(kind, cx, cy, yaw, size, 0.05):
                return (cx, cy, yaw, side)
        return None

    def free_standing(kind, height=None, tries=40, margin=0.8):
        size = size_of(kind, height)
        for _ in range(tries):
            yaw = rng.choice([0, 90, 180, 270])
            cx, cy = rng.uniform(ix0 + 0.9, ix1 - 0.9), rng.uniform(iy0 + 0.9, iy1 - 0.9)
            if put(kind, cx, cy, yaw, size, margin):
                return (cx, cy, yaw)
        return None

    def chair_at(table, size):
        cx, cy, yaw = table
        # In front of the table's long side (its -y side turned by yaw), facing it.
        off = size[1] / 2 + 0.3
        a = math.radians(yaw)
        px, py = cx + off * math.sin(a), cy - off * math.cos(a)
        px += rng.uniform(-0.4, 0.4) * math.cos(a)
        py += rng.uniform(-0.4, 0.4) * math.sin(a)
        put("chair", px, py, (yaw + 180) % 360, size_of("chair"), 0.02)

    for _ in range(rng.randint(1, 3)):
        against_wall(rng.choice(AGAINST_WALL))
    situation = rng.random()
    if situation < 0.3:
        # Two tables of nearly the same height, 0.3-1.0 m apart.
        h = rng.uniform(0.70, 0.86)
        t = free_standing("table", h, margin=0.8)
        if t:
            cx, cy, yaw = t
            gap = rng.uniform(0.3, 1.0)
            l, d = SIZES["table"][0], SIZES["table"][1]
            step = (l if yaw % 180 == 0 else d) + gap
            dx, dy = (step, 0) if rng.random() < 0.5 else (0, (d if yaw % 180 == 0 else l) + gap)
            for sgn in (1, -1):
                if put("table", cx + sgn * dx, cy + sgn * dy, yaw, size_of("table", h + rng.uniform(0.005, 0.02)), gap - 0.01):
                    break
            chair_at(t, size_of("table"))
    elif situation < 0.5:
        # A sideboard against a wall and a table beside it of nearly its height.
        h = rng.uniform(0.72, 0.76)
        s = against_wall("sideboard", h)
        if s:
            cx, cy, yaw, side = s
            gap = rng.uniform(0.3, 0.9)
            a = math.radians(yaw)
            off = SIZES["sideboard"][1] / 2 + gap + SIZES["table"][1] / 2
            put("table", cx + off * math.sin(a), cy - off * math.cos(a), yaw,
                size_of("table", h + rng.choice([-1, 1]) * rng.uniform(0.005, 0.02)), gap - 0.01)
    else:
        t = free_standing(rng.choice(["table", "desk"]))
        if t:
            chair_at(t, size_of("table"))
    for _ in range(rng.randint(0, 2)):
        free_standing("chair", margin=0.7)
    if rng.random() < 0.4:
        free_standing("box", margin=0.7)
    # The robot (0.3 m radius, 0.1 m to spare) must reach all of the room from its doors:
    # drop the last pieces until it does.
    first = len(f.pieces) - len(placed)
    while placed and not reachable(rect, placed, keep_out):
        placed.pop()
        f.pieces.pop()
    assert len(f.pieces) >= first


def reachable(rect, placed, doors, clearance=0.4, cell=0.1):
    """Whether the free space of the room `rect`, its walls and `placed` boxes grown by
    `clearance`, is one connected piece that reaches a door."""
    x0, y0, x1, y1 = rect
    nx, ny = int((x1 - x0) / cell), int((y1 - y0) / cell)
    inner = WALL / 2 + clearance

    def free(i, j):
        x, y = x0 + (i + 0.5) * cell, y0 + (j + 0.5) * cell
        # Doorways pierce the walls.
        near_door = any(abs(x - dx) < 0.5 and abs(y - dy) < 0.5 for dx, dy in doors)
        if not near_door and (x < x0 + inner or x > x1 - inner or y < y0 + inner or y > y1 - inner):
            return False
        return all(abs(x - bx) >= hx + clearance or abs(y - by) >= hy + clearance
                   for bx, by, hx, hy, _ in placed)

    cells = {(i, j) for i in range(nx) for j in range(ny) if free(i, j)}
    if not cells:
        return False
    start = next(iter(cells))
    seen, stack = {start}, [start]
    while stack:
        i, j = stack.pop()
        for n in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if n in cells and n not in seen:
                seen.add(n)
                stack.append(n)
    return len(seen) == len(cells)


def main():
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    rng = random.Random(seed)
    shape = sys.argv[2] if len(sys.argv) > 2 else rng.choice(["straight", "L"])
    f, _ = layout(rng, shape)
    yaw = rng.uniform(0.0, 2.0 * math.pi)
    cos, sin = math.cos(yaw), math.sin(yaw)

    def rot(x, y):
        return [round(cos * x - sin * y, 3), round(sin * x + cos * y, 3)]

    for name, kind, poly in f.rooms:
        if name == "corridor":
            continue
        xs, ys = [p[0] for p in poly], [p[1] for p in poly]
        rect = (min(xs), min(ys), max(xs), max(ys))
        keep = [(d[0], d[1]) for d in f.doors
                if rect[0] - 0.1 <= d[0] <= rect[2] + 0.1 and rect[1] - 0.1 <= d[1] <= rect[3] + 0.1]
        furnish(f, rect, keep)

    corridor = f.rooms[0][2]
    start = ((corridor[0][0] + 0.8), (corridor[0][1] + corridor[-1][1]) / 2)
    out = [
        f"# Generated by bench/gen_floor.py {seed}: a {shape} corridor and {len(f.rooms) - 1} rooms,"
        f" turned {math.degrees(yaw):.1f} degrees.",
        f'name = "floor_{seed}"',
        f"wall_thickness_m = {WALL}",
        "ceiling_z_m = 2.8",
        f"start = [{rot(*start)[0]}, {rot(*start)[1]}, {round(math.degrees(yaw), 2)}]",
        "",
    ]
    for name, kind, poly in f.rooms:
        out += ["[[rooms]]", f'name = "{name}"', f'kind = "{kind}"',
                f"polygon = {[rot(*p) for p in poly]}", ""]
    for a, b, thick in walls_of(f):
        out += ["[[walls]]", f"from = {rot(*a)}", f"to = {rot(*b)}"]
        if thick != WALL:
            out.append(f"thickness_m = {thick}")
        out.append("")
    for x, y, width, kind in f.doors:
        out += ["[[doors]]", f"center = {rot(x, y)}", f"width_m = {round(width, 3)}"]
        if kind != "door":
            out.append(f'kind = "{kind}"')
        out.append("")
    for kind, x, y, local_yaw, size in f.pieces:
        out += ["[[furniture]]", f'kind = "{kind}"', f"at = {rot(x, y)}",
                f"yaw_deg = {round(local_yaw + math.degrees(yaw), 2)}"]
        if size[2] is not None and abs(size[2] - SIZES[kind][2]) > 1e-9:
            out.append(f"size = [{size[0]}, {size[1]}, {round(size[2], 3)}]")
        out.append("")
    for path in f.people:
        out += ["[[people]]", f"path = {[rot(*p) for p in path]}", f"phase_s = {round(rng.uniform(0, 20), 1)}", ""]
    print("\n".join(out))


if __name__ == "__main__":
    main()
