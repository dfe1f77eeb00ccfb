"""The schedule's charts as SVG, written directly: a Gantt chart and the PERT network.

Vector output stays legible at a thousand steps (a raster chart that tall is neither
cheap to draw nor readable), takes milliseconds to write, diffs as text and is the same
bytes on every run. Any browser shows it.
"""

from __future__ import annotations

from html import escape

CRITICAL, NORMAL, SLACK, GRID = "#c0392b", "#5d8aa8", "#999999", "#dddddd"
FONT = 'font-family="DejaVu Sans, Helvetica, Arial, sans-serif"'


def _nice_step(span: float, ticks: int = 10) -> float:
    """A 1-2-5 tick spacing giving about ``ticks`` ticks over ``span``."""
    raw = max(span, 1e-9) / ticks
    power = 10.0 ** int(f"{raw:e}".split("e")[1])
    return next(m * power for m in (1, 2, 5, 10) if m * power >= raw)


def _svg(width: float, height: float, body: list[str]) -> str:
    head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
            f'viewBox="0 0 {width:.0f} {height:.0f}" {FONT} font-size="11">')
    return "\n".join([head, '<rect width="100%" height="100%" fill="white"/>', *body, "</svg>"]) + "\n"


def gantt_svg(rows: list[dict], title: str,
              legend: str = "time (s); red: critical path, hatched: slack") -> str:
    """One bar a step from its earliest start, red on the critical path, with its slack
    hatched after it. ``rows`` carry step, operator, parts, duration_s, earliest_start,
    earliest_finish, slack and critical; a row with ``setup`` (a tool change, a turn of
    the work) is drawn grey."""
    label_w, plot_w, row_h, top = 300.0, 640.0, 18.0, 48.0
    end = max((r["earliest_finish"] + max(r["slack"], 0.0) for r in rows), default=1.0) or 1.0
    scale = plot_w / end
    height = top + row_h * len(rows) + 40
    x0 = label_w
    body = ['<defs><pattern id="slack" width="6" height="6" patternUnits="userSpaceOnUse" '
            'patternTransform="rotate(45)"><line x1="0" y1="0" x2="0" y2="6" '
            f'stroke="{SLACK}" stroke-width="1.5"/></pattern></defs>',
            f'<text x="{(label_w + plot_w) / 2 + 10:.1f}" y="22" text-anchor="middle" font-size="14">'
            f'{escape(title)}</text>']
    step = _nice_step(end)
    bottom = top + row_h * len(rows)
    k = 0
    while k * step <= end + 1e-9:
        x = x0 + k * step * scale
        body.append(f'<line x1="{x:.1f}" y1="{top:.1f}" x2="{x:.1f}" y2="{bottom:.1f}" stroke="{GRID}"/>')
        body.append(f'<text x="{x:.1f}" y="{bottom + 14:.1f}" text-anchor="middle">{k * step:g}</text>')
        k += 1
    body.append(f'<text x="{x0 + plot_w / 2:.1f}" y="{bottom + 32:.1f}" text-anchor="middle">'
                f'{escape(legend)}</text>')
    for i, r in enumerate(rows):
        y = top + i * row_h
        label = escape(f"{r['step']} {r['operator']} {r['parts'][:40]}")
        body.append(f'<text x="{label_w - 8:.1f}" y="{y + 13:.1f}" text-anchor="end">{label}</text>')
        colour = CRITICAL if r["critical"] else SLACK if r.get("setup") else NORMAL
        body.append(f'<rect x="{x0 + r["earliest_start"] * scale:.2f}" y="{y + 3:.1f}" '
                    f'width="{max(r["duration_s"] * scale, 0.5):.2f}" height="{row_h - 6:.1f}" fill="{colour}">'
                    f'<title>{label}: {r["duration_s"]:g} s from {r["earliest_start"]:g} s</title></rect>')
        if r["slack"] > 0:
            body.append(f'<rect x="{x0 + r["earliest_finish"] * scale:.2f}" y="{y + 3:.1f}" '
                        f'width="{r["slack"] * scale:.2f}" height="{row_h - 6:.1f}" fill="url(#slack)" '
                        f'stroke="{SLACK}"/>')
    return _svg(label_w + plot_w + 20, height, body)


def network_svg(rows: list[dict], edges: list, critical: list[int], title: str) -> str:
    """The steps as nodes in columns by depth (the longest chain of predecessors), the
    precedence as arrows; the critical path in red."""
    succ: dict[int, list[int]] = {r["step"]: [] for r in rows}
    pred: dict[int, list[int]] = {r["step"]: [] for r in rows}
    for u, v in edges:
        succ[u].append(v)
        pred[v].append(u)
    depth: dict[int, int] = {}
    for n in _topological(succ, pred):
        depth[n] = 1 + max((depth[p] for p in pred[n]), default=-1)
    columns: dict[int, list[int]] = {}
    for n in sorted(depth):
        columns.setdefault(depth[n], []).append(n)
    col_w, row_h, r, top = 110.0, 76.0, 31.0, 50.0
    tallest = max((len(c) for c in columns.values()), default=1)
    pos = {}
    for d, col in columns.items():
        offset = (tallest - len(col)) * row_h / 2
        for k, n in enumerate(col):
            pos[n] = (60.0 + d * col_w, top + r + offset + k * row_h)
    width = 60.0 + max(columns, default=0) * col_w + 60
    height = top + tallest * row_h + 10
    crit = set(critical)
    by_step = {row["step"]: row for row in rows}
    body = ['<defs>' + "".join(
        f'<marker id="{name}" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" markerHeight="7" '
        f'orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="{colour}"/></marker>'
        for name, colour in (("arrow", "#888888"), ("crit", CRITICAL))) + '</defs>',
        f'<text x="{width / 2:.1f}" y="24" text-anchor="middle" font-size="14">{escape(title)}</text>']
    for u, v in sorted(tuple(e) for e in edges):
        (x1, y1), (x2, y2) = pos[u], pos[v]
        length = max(((x2 - x1) ** 2 + (y2 - y1) ** 2) ** 0.5, 1e-9)
        dx, dy = (x2 - x1) / length * r, (y2 - y1) / length * r
        on_path = u in crit and v in crit
        body.append(f'<line x1="{x1 + dx:.1f}" y1="{y1 + dy:.1f}" x2="{x2 - dx:.1f}" y2="{y2 - dy:.1f}" '
                    f'stroke="{CRITICAL if on_path else "#888888"}" stroke-width="1.2" '
                    f'marker-end="url(#{"crit" if on_path else "arrow"})"/>')
    for n, (x, y) in sorted(pos.items()):
        row = by_step[n]
        body.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r:.0f}" fill="{CRITICAL if n in crit else NORMAL}">'
                    f'<title>{escape(row["parts"])}</title></circle>')
        for k, text in enumerate((str(n), row["operator"], f"{row['duration_s']:g}s")):
            body.append(f'<text x="{x:.1f}" y="{y - 7 + 11 * k:.1f}" text-anchor="middle" '
                        f'font-size="{9 if k != 1 else 8}" fill="white">{escape(text)}</text>')
    return _svg(width, height, body)


def _topological(succ: dict[int, list[int]], pred: dict[int, list[int]]) -> list[int]:
    """Kahn's order, smallest step first among the ready ones (a plan's steps are a DAG)."""
    import heapq

    indeg = {n: len(p) for n, p in pred.items()}
    ready = [n for n, k in indeg.items() if k == 0]
    heapq.heapify(ready)
    out = []
    while ready:
        n = heapq.heappop(ready)
        out.append(n)
        for m in succ[n]:
            indeg[m] -= 1
            if indeg[m] == 0:
                heapq.heappush(ready, m)
    return out


def layout_svg(slots: list[dict], stations: dict[str, tuple], base, reach: float, title: str) -> str:
    """A top view of the cell in millimetres: the robot's reach, the stations and the
    tray slots. ``slots`` are ``{center, radius, label, beside}`` (``beside``: the label
    goes right of the slot, for small shared feeder slots)."""
    base = (float(base[0]), float(base[1]))
    xs = [s["center"][0] for s in slots] + [base[0]] + [p[0] for p in stations.values()]
    ys = [s["center"][1] for s in slots] + [base[1]] + [p[1] for p in stations.values()]
    lo_x, hi_x, lo_y, hi_y = min(xs) - 60, max(xs) + 60, min(ys) - 80, max(ys) + 60
    plot_w, margin_l, margin_t = 760.0, 70.0, 50.0
    scale = plot_w / (hi_x - lo_x)
    plot_h = (hi_y - lo_y) * scale
    width, height = margin_l + plot_w + 30, margin_t + plot_h + 60

    def at(x, y):                             # mm in the cell frame to SVG pixels (y up)
        return margin_l + (x - lo_x) * scale, margin_t + (hi_y - y) * scale

    body = [f'<text x="{width / 2:.1f}" y="24" text-anchor="middle" font-size="14">{escape(title)}</text>',
            f'<defs><clipPath id="plot"><rect x="{margin_l:.1f}" y="{margin_t:.1f}" width="{plot_w:.1f}" '
            f'height="{plot_h:.1f}"/></clipPath></defs>',
            f'<rect x="{margin_l:.1f}" y="{margin_t:.1f}" width="{plot_w:.1f}" height="{plot_h:.1f}" '
            f'fill="none" stroke="#444444"/>']
    step = _nice_step(max(hi_x - lo_x, hi_y - lo_y), 8)
    for k in range(int(lo_x // step) + 1, int(hi_x // step) + 1):
        x, y = at(k * step, lo_y)
        body.append(f'<line x1="{x:.1f}" y1="{y:.1f}" x2="{x:.1f}" y2="{y + 5:.1f}" stroke="#444444"/>'
                    f'<text x="{x:.1f}" y="{y + 18:.1f}" text-anchor="middle">{k * step:g}</text>')
    for k in range(int(lo_y // step) + 1, int(hi_y // step) + 1):
        x, y = at(lo_x, k * step)
        body.append(f'<line x1="{x - 5:.1f}" y1="{y:.1f}" x2="{x:.1f}" y2="{y:.1f}" stroke="#444444"/>'
                    f'<text x="{x - 8:.1f}" y="{y + 4:.1f}" text-anchor="end">{k * step:g}</text>')
    body.append(f'<text x="{margin_l + plot_w / 2:.1f}" y="{height - 14:.1f}" text-anchor="middle">'
                'x (mm, cell frame)</text>')
    body.append(f'<text transform="translate(16 {margin_t + plot_h / 2:.1f}) rotate(-90)" '
                'text-anchor="middle">y (mm)</text>')
    body.append('<g clip-path="url(#plot)">')
    bx, by = at(*base)
    body.append(f'<circle cx="{bx:.1f}" cy="{by:.1f}" r="{reach * scale:.1f}" fill="none" stroke="#888888" '
                'stroke-dasharray="6 4"/>')
    rx, ry = at(base[0] + reach * 0.7, base[1] + reach * 0.72)
    body.append(f'<text x="{rx:.1f}" y="{ry:.1f}" fill="#666666">reach</text>')
    body.append(f'<rect x="{bx - 4:.1f}" y="{by - 4:.1f}" width="8" height="8" fill="black"/>'
                f'<text x="{bx:.1f}" y="{by + 40 * scale:.1f}" text-anchor="middle">robot</text>')
    for name, pos in sorted(stations.items()):
        sx, sy = at(pos[0], pos[1])
        body.append(f'<path d="M {sx:.1f} {sy - 7:.1f} L {sx + 6:.1f} {sy + 5:.1f} L {sx - 6:.1f} {sy + 5:.1f} z" '
                    f'fill="#cc0000"/><text x="{sx:.1f}" y="{sy - 12:.1f}" text-anchor="middle" '
                    f'fill="#cc0000">station {escape(name)}</text>')
    for s in slots:
        cx, cy = at(s["center"][0], s["center"][1])
        r = s["radius"] * scale
        body.append(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="{r:.1f}" fill="#e8c26a" stroke="#7a5a10"/>')
        if s["beside"]:
            body.append(f'<text x="{cx + r + 3:.1f}" y="{cy + 3:.1f}" font-size="8">{escape(s["label"])}</text>')
        else:
            body.append(f'<text x="{cx:.1f}" y="{cy + 3:.1f}" text-anchor="middle" font-size="8">'
                        f'{escape(s["label"])}</text>')
    body.append("</g>")
    return _svg(width, height, body)
