"""The HTML of ``panovln replay RUN --html``: static pages, inline CSS/JS, every text escaped.

Pure string building (no I/O): :mod:`.report` gathers the data and writes the files. Pages work
from the file system (``file://``): no server, no CDN, relative links only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from html import escape
from typing import Any
from urllib.parse import quote

CSS = """
body{font:14px/1.4 system-ui,-apple-system,'Segoe UI',sans-serif;margin:0 auto;max-width:1280px;
  padding:16px 24px;color:#1b1b1b;background:#fafafa}
h1{font-size:22px;margin:4px 0 12px}h2{font-size:17px;margin:22px 0 8px}
a{color:#1f5ae6}code,pre{font:12px/1.35 ui-monospace,Menlo,Consolas,monospace}
pre.config{background:#fff;border:1px solid #ddd;padding:8px;max-height:340px;overflow:auto}
table{border-collapse:collapse;background:#fff}
th,td{border:1px solid #ddd;padding:3px 7px;text-align:right;vertical-align:middle}
th{background:#eef1f6;position:sticky;top:0}
td.l,th.l{text-align:left}
table.sortable th{cursor:pointer;user-select:none;white-space:nowrap}
table.sortable th[aria-sort=ascending]::after{content:' \\25B2'}
table.sortable th[aria-sort=descending]::after{content:' \\25BC'}
tr.ok td.sr{background:#dff3e1}tr.fail td.sr{background:#f8dede}
img.thumb{max-height:80px;max-width:120px;display:block;margin:auto}
.summary td:first-child{text-align:left;font-weight:600}
.controls{margin:8px 0;display:flex;gap:14px;align-items:center}
.controls input[type=search]{width:320px;padding:4px 6px}
.muted{color:#777}.act{display:inline-block;padding:0 3px;margin:1px;border-radius:3px;font:11px monospace}
.act.ex{outline:2px solid #1f5ae6}
img.fig{max-width:100%;border:1px solid #ddd;background:#fff}
.grid{display:flex;flex-wrap:wrap;gap:16px;align-items:flex-start}
"""

JS = """
(function(){
  function key(cell, num){
    var v = cell.hasAttribute('data-v') ? cell.getAttribute('data-v') : cell.textContent.trim();
    if (num) { var f = parseFloat(v); return isNaN(f) ? Infinity : f; }
    return v.toLowerCase();
  }
  function sortBy(table, i, th){
    var dir = th.getAttribute('aria-sort') === 'ascending' ? 'descending' : 'ascending';
    var ths = th.parentNode.children;
    for (var j = 0; j < ths.length; j++) ths[j].removeAttribute('aria-sort');
    th.setAttribute('aria-sort', dir);
    var num = th.getAttribute('data-type') === 'num', sign = dir === 'ascending' ? 1 : -1;
    var body = table.tBodies[0], rows = Array.prototype.slice.call(body.rows);
    rows.sort(function(a, b){
      var x = key(a.cells[i], num), y = key(b.cells[i], num);
      return (x < y ? -1 : x > y ? 1 : 0) * sign;
    });
    rows.forEach(function(r){ body.appendChild(r); });
  }
  var tables = document.querySelectorAll('table.sortable');
  Array.prototype.forEach.call(tables, function(table){
    var ths = table.tHead.rows[0].cells;
    Array.prototype.forEach.call(ths, function(th, i){
      if (th.hasAttribute('data-nosort')) return;
      th.addEventListener('click', function(){ sortBy(table, i, th); });
    });
  });
  var box = document.getElementById('filter'), fails = document.getElementById('failures');
  var table = document.getElementById('episodes'), shown = document.getElementById('shown');
  function filter(){
    if (!table) return;
    var q = box ? box.value.trim().toLowerCase() : '', n = 0, rows = table.tBodies[0].rows;
    for (var i = 0; i < rows.length; i++){
      var r = rows[i];
      var hide = (q && r.textContent.toLowerCase().indexOf(q) < 0) ||
                 (fails && fails.checked && r.className.indexOf('fail') < 0);
      r.hidden = !!hide; if (!hide) n++;
    }
    if (shown) shown.textContent = n + ' of ' + rows.length + ' episodes shown';
  }
  if (box) box.addEventListener('input', filter);
  if (fails) fails.addEventListener('change', filter);
  filter();
})();
"""

# index table: (heading, record key, number format, sort type)
EPISODE_COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("SR", "success", "{:.0f}", "num"),
    ("NE", "ne", "{:.2f}", "num"),
    ("SPL", "spl", "{:.2f}", "num"),
    ("nDTW", "ndtw", "{:.2f}", "num"),
    ("steps", "steps", "{:d}", "num"),
    ("calls", "calls", "{:d}", "num"),
    ("collisions", "collisions", "{:d}", "num"),
)
SUMMARY_ORDER = ("episodes", "invalid", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "PL", "steps", "calls")


def e(x: Any) -> str:
    """Escaped text for element content and attribute values."""
    return escape(str(x), quote=True)


def href(path: str) -> str:
    """A relative URL (``/``-separated path) quoted for an ``href``/``src`` attribute."""
    return e(quote(path, safe="/._-"))


def fmt(value: Any, spec: str = "{:.2f}") -> str:
    if value is None:
        return "—"
    try:
        if spec == "{:d}":
            return str(int(value))
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞"
    out = spec.format(v)
    return out[1:] if out.startswith("-") and not out.strip("-0.") else out  # no "-0.00"


def sort_value(value: Any) -> str:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return ""
    return "" if math.isnan(v) else ("Infinity" if math.isinf(v) else repr(v))


def page(title: str, body: str) -> str:
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        f"<title>{e(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n{body}\n"
        f"<script>{JS}</script>\n</body>\n</html>\n"
    )


def summary_table(summary: Mapping[str, Any], note: str | None = None) -> str:
    keys = [k for k in SUMMARY_ORDER if k in summary] + sorted(
        k for k in summary if k not in SUMMARY_ORDER and k != "run" and not isinstance(summary[k], (dict, list))
    )
    head = "".join(f"<th>{e(k)}</th>" for k in keys)
    vals = "".join(
        f"<td>{e(fmt(summary[k], '{:d}' if isinstance(summary[k], int) else '{:.2f}'))}</td>" for k in keys
    )
    cap = f"<p class=\"muted\">{e(note)}</p>" if note else ""
    return (
        f"{cap}<table id=\"summary\"><thead><tr>{head}</tr></thead>"
        f"<tbody><tr>{vals}</tr></tbody></table>"
    )


def episode_rows(rows: Sequence[Mapping[str, Any]], numeric_ids: bool) -> str:
    out = []
    for r in rows:
        m = r["metrics"]
        ok = bool(m.get("success"))
        link = r.get("page")
        eid = e(r["episode_id"])
        id_cell = f"<a href=\"{href(link)}\">{eid}</a>" if link else eid
        thumb = (
            f"<a href=\"{href(link)}\"><img class=\"thumb\" src=\"{href(r['thumb'])}\" "
            f"alt=\"top-down map of episode {eid}\"></a>"
            if link and r.get("thumb")
            else "<span class=\"muted\">not rendered</span>"
        )
        vid = sort_value(r["episode_id"]) if numeric_ids else e(r["episode_id"])
        cells = [
            f"<td class=\"l\">{thumb}</td>",
            f"<td class=\"l\" data-v=\"{vid}\">{id_cell}</td>",
            f"<td class=\"l\">{e(r['scene'])}</td>",
        ]
        for _, key, spec, _ in EPISODE_COLUMNS:
            cls = " class=\"sr\"" if key == "success" else ""
            cells.append(f"<td{cls} data-v=\"{e(sort_value(m.get(key)))}\">{e(fmt(m.get(key), spec))}</td>")
        stop = bool(r.get("stop_called"))
        cells.append(f"<td data-v=\"{int(stop)}\">{'yes' if stop else 'no'}</td>")
        out.append(f"<tr class=\"{'ok' if ok else 'fail'}\">{''.join(cells)}</tr>")
    return "\n".join(out)


def index_page(
    *,
    title: str,
    run_path: str,
    meta: Mapping[str, Any],
    summary: Mapping[str, Any],
    summary_note: str | None,
    config_yaml: str,
    rows: Sequence[Mapping[str, Any]],
    numeric_ids: bool,
    rendered: int,
) -> str:
    head = (
        "<th class=\"l\" data-nosort>map</th>"
        f"<th class=\"l\" data-type=\"{'num' if numeric_ids else 'text'}\">episode</th>"
        "<th class=\"l\" data-type=\"text\">scene</th>"
        + "".join(f"<th data-type=\"{t}\">{e(h)}</th>" for h, _, _, t in EPISODE_COLUMNS)
        + "<th data-type=\"num\">stop called</th>"
    )
    meta_line = " · ".join(
        f"{k} {e(meta[k])}" for k in ("version", "git_revision", "start_time", "host") if meta.get(k) is not None
    )
    cmd = meta.get("command")
    cmd_s = " ".join(map(str, cmd)) if isinstance(cmd, list) else (str(cmd) if cmd else "")
    body = f"""<h1>{e(title)}</h1>
<p class="muted">{e(run_path)}{' · ' + meta_line if meta_line else ''}</p>
{f'<p><code>{e(cmd_s)}</code></p>' if cmd_s else ''}
<h2>Summary</h2>
{summary_table(summary, summary_note)}
<h2>Episodes</h2>
<p class="muted">{rendered} of {len(rows)} episodes rendered (maps, strips, pages); click a header to sort.</p>
<div class="controls"><input type="search" id="filter" placeholder="filter: id, scene, …" aria-label="filter episodes">
<label><input type="checkbox" id="failures"> failures only</label><span id="shown" class="muted"></span></div>
<table class="sortable" id="episodes"><thead><tr>{head}</tr></thead>
<tbody>
{episode_rows(rows, numeric_ids)}
</tbody></table>
<h2>Config</h2>
<pre class="config" id="config">{e(config_yaml)}</pre>"""
    return page(title, body)


def _act_style(u: float, umax: float) -> str:
    """Background from white (certain) to orange (uncertain), by u / umax."""
    t = 0.0 if umax <= 0 or not math.isfinite(u) else max(0.0, min(1.0, u / umax))
    r, g, b = 255, int(255 - 120 * t), int(255 - 220 * t)
    return f"background:rgb({r},{g},{b})"


def plans_table(plans: Sequence[Mapping[str, Any]]) -> str:
    if not plans:
        return "<p class=\"muted\">no policy calls recorded</p>"
    umax = max((float(u) for p in plans for u in p.get("uncertainty") or [] if math.isfinite(float(u))), default=1.0)
    rows = []
    for k, p in enumerate(plans):
        ex = int(p.get("executed", 0))
        acts, us = list(p.get("actions") or []), [float(u) for u in p.get("uncertainty") or []]
        spans = "".join(
            f"<span class=\"act{' ex' if i < ex else ''}\" style=\"{_act_style(us[i] if i < len(us) else 0.0, umax)}\" "
            f"title=\"u = {e(fmt(us[i] if i < len(us) else None, '{:.3f}'))}\">{e(a)}</span>"
            for i, a in enumerate(acts)
        )
        u_txt = " ".join(fmt(u, "{:.2f}") for u in us)
        lat = p.get("latency_s")
        rows.append(
            f"<tr><td>{k}</td><td>{e(fmt(p.get('step'), '{:d}'))}</td><td>{ex}</td>"
            f"<td class=\"l\">{spans}</td><td class=\"l\"><code>{e(u_txt)}</code></td>"
            f"<td>{e(fmt(lat, '{:.3f}'))}</td></tr>"
        )
    return (
        "<table class=\"sortable\" id=\"plans\"><thead><tr><th data-type=\"num\">call</th>"
        "<th data-type=\"num\">step</th><th data-type=\"num\">E</th><th class=\"l\" data-nosort>planned actions "
        "(outlined: executed; shade: uncertainty)</th><th class=\"l\" data-nosort>uncertainty u<sub>i</sub></th>"
        "<th data-type=\"num\">latency s</th></tr></thead><tbody>" + "\n".join(rows) + "</tbody></table>"
    )


def episode_page(
    *,
    run_title: str,
    episode_id: str,
    scene: str,
    instruction: str,
    metrics: Mapping[str, Any],
    stop_called: bool,
    images: Mapping[str, str],
    video: str | None,
    plans: Sequence[Mapping[str, Any]],
    index_href: str,
    prev_href: str | None,
    next_href: str | None,
) -> str:
    title = f"episode {episode_id} · {run_title}"
    nav = [f"<a href=\"{href(index_href)}\">← all episodes</a>"]
    if prev_href:
        nav.append(f"<a href=\"{href(prev_href)}\" id=\"prev\">previous</a>")
    if next_href:
        nav.append(f"<a href=\"{href(next_href)}\" id=\"next\">next</a>")
    mrow = "".join(
        f"<tr><td>{e(h)}</td><td>{e(fmt(metrics.get(k), spec))}</td></tr>" for h, k, spec, _ in EPISODE_COLUMNS
    ) + f"<tr><td>stop called</td><td>{'yes' if stop_called else 'no'}</td></tr>"
    figs = []
    if "topdown" in images:
        figs.append(
            f"<figure><img class=\"fig\" id=\"topdown\" src=\"{href(images['topdown'])}\" "
            "alt=\"top-down map: executed path blue, reference green, goal red\"></figure>"
        )
    figs.append(f"<table class=\"summary\" id=\"metrics\"><tbody>{mrow}</tbody></table>")
    strip = (
        f"<h2>Panoramas</h2><img class=\"fig\" id=\"strip\" src=\"{href(images['strip'])}\" "
        "alt=\"panorama strip at the numbered positions\">"
        if "strip" in images
        else ""
    )
    vid = (
        f"<h2>Video</h2><video id=\"video\" controls preload=\"metadata\" style=\"max-width:100%\" "
        f"src=\"{href(video)}\"></video>"
        if video
        else ""
    )
    body = f"""<p>{' · '.join(nav)}</p>
<h1>{e(title)}</h1>
<p class="muted">scene {e(scene)}</p>
<p id="instruction">{e(instruction)}</p>
<div class="grid">{''.join(figs)}</div>
{strip}
{vid}
<h2>Policy calls</h2>
{plans_table(plans)}"""
    return page(title, body)
