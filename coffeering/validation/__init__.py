"""Validation cases, registered by name.  Each returns a result dict and writes
``DIR/NAME.json`` ({"name", "passed", "metrics", "reference", "tolerance", ...}) and a PNG."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

REGISTRY: dict[str, Callable] = {}

#: The cohesive range of the quick (CI-sized) runs of the validations whose subject is the wall, the
#: contact line, the drop's flow or the surface tension's two definitions rather than the fluid's
#: coexistence: `fixed`, named, so that CI's minutes do not go on the default range's sparse-vapour
#: sums (the variational range costs 2.5-5 times as much per step and needs boxes twice as wide:
#: docs/validation.md, "The default cohesive range").  Their full runs take the default range; the
#: quick runs of coexistence, conservation, drop_stability, brownian and flow_past_sphere do too.
QUICK_RANGE = {"mode": "fixed"}


#: whether the validation running now took QUICK_RANGE (run_validation writes its JSON's
#: "long_range_mode" from it)
_TOOK_QUICK_RANGE = [False]


def quick_range(quick: bool) -> dict | None:
    """numerics.long_range for a validation's case: QUICK_RANGE when quick, else None (the schema's
    default)."""
    if quick:
        _TOOK_QUICK_RANGE[0] = True
        return dict(QUICK_RANGE)
    return None


def register(name: str):
    def deco(fn):
        REGISTRY[name] = fn
        return fn

    return deco


def run_validation(name: str, quick: bool, out: Path) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    _TOOK_QUICK_RANGE[0] = False
    result = REGISTRY[name](quick=quick, out=out)
    result["name"] = name
    result["quick"] = quick
    from ..config import Case

    result["long_range_mode"] = QUICK_RANGE["mode"] if _TOOK_QUICK_RANGE[0] else Case().numerics.long_range.mode
    result["wall_seconds"] = time.perf_counter() - t0
    from ..jsonio import dumps

    (out / f"{name}.json").write_text(dumps(result))
    return result


def fmt_value(v) -> str:
    if isinstance(v, (int, float)):
        return f"{v:.6g}"
    return str(v)


def machine() -> dict:
    """What ran the validation: host, CPU, cores, numba threads, versions."""
    import os
    import platform

    import numba
    import numpy

    from .. import __version__

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "coffeering": __version__,
        "python": platform.python_version(),
        "numba": numba.__version__,
        "numpy": numpy.__version__,
        "platform": platform.platform(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
    }


def row_verdict(row: dict) -> str:
    """A table row's own verdict: its ``passed`` if it has one, else read from a tolerance of the
    form '< x', '<= x', '> x', '>= x' (against the value), 'N %' / 'within N %' (against the
    reference; a reference of 0: the value is a relative error) or a bare number (|value -
    reference| at most that); 'reported' rows and tolerances in words are '-' (judged with the
    case)."""
    import math
    import re

    if "passed" in row:
        return "pass" if row["passed"] else "FAIL"
    tol, v, ref = str(row.get("tolerance", "")).strip(), row.get("value"), row.get("reference")
    try:
        v = float(v)
    except (TypeError, ValueError):
        return "-"
    if not math.isfinite(v):
        return "FAIL" if tol and tol != "reported" else "-"
    m = re.fullmatch(r"(<=|>=|<|>)\s*(-?[0-9.eE+-]+)", tol)
    if m:
        x = float(m.group(2))
        ok = {"<": v < x, "<=": v <= x, ">": v > x, ">=": v >= x}[m.group(1)]
        return "pass" if ok else "FAIL"
    try:
        r = float(ref)
    except (TypeError, ValueError):
        r = math.nan
    m = re.fullmatch(r"(?:within\s+)?([0-9.]+)\s*%", tol)
    if m and math.isfinite(r):
        # against a reference of 0 the value is itself a relative error
        err = abs(v) if r == 0 else abs(v / r - 1.0)
        return "pass" if err <= float(m.group(1)) / 100.0 else "FAIL"
    m = re.fullmatch(r"(?:within\s+)?([0-9.eE+-]+)", tol)
    if m and math.isfinite(r):
        try:
            return "pass" if abs(v - r) <= float(m.group(1)) else "FAIL"
        except ValueError:
            return "-"
    return "-"


def write_report(results: list[dict], out: Path, quick: bool) -> Path:
    """DIR/report.md: one table row per metric of every case (measured, reference, tolerance,
    verdict), then per case its run time, figure and what it checks; machine and version."""
    import datetime

    out = Path(out)
    m = machine()
    total = sum(r["wall_seconds"] for r in results)
    passed = sum(1 for r in results if r["passed"])
    lines = [
        f"# coffeering validation report ({'quick' if quick else 'full'})",
        "",
        f"{datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}; coffeering "
        f"{m['coffeering']}, Python {m['python']}, numba {m['numba']}, numpy {m['numpy']}; {m['cpu']}, "
        f"{m['cores']} cores, {m['numba_threads']} numba threads; {m['platform']}.",
        "",
        f"**{passed} of {len(results)} cases pass**; total run time {total:.0f} s.",
        "",
        "The case's verdict stands beside its name; each metric's own verdict is in the last column but one "
        "('-': judged with the case, not alone).",
        "",
        "| case | metric | measured | reference | tolerance | verdict | run time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        verdict = "pass" if r["passed"] else "**FAIL**"
        rows = r.get("table") or {"(no table)": {"value": "-", "reference": "-", "tolerance": "-"}}
        for i, (key, row) in enumerate(rows.items()):
            rv = row_verdict(row)
            lines.append(
                f"| {r['name'] + ' (' + verdict + ')' if i == 0 else ''} | {key} | {fmt_value(row['value'])} "
                f"| {fmt_value(row['reference'])} | {row['tolerance']} | {'**FAIL**' if rv == 'FAIL' else rv} | "
                f"{format(r['wall_seconds'], '.1f') if i == 0 else ''} |"
            )
    lines.append("")
    for r in results:
        lines += [f"## {r['name']}: {'pass' if r['passed'] else 'FAIL'} ({r['wall_seconds']:.0f} s)", ""]
        doc = (REGISTRY[r["name"]].__doc__ or "").strip()
        if doc:
            lines += [" ".join(doc.split()), ""]
        if r.get("reference"):
            lines += [f"Reference: {r['reference']}", ""]
        tol = r.get("tolerance")
        if tol:
            tol = ", ".join(f"{k}: {v}" for k, v in tol.items()) if isinstance(tol, dict) else tol
            lines += [f"Tolerance: {tol}", ""]
        fig = r.get("figure")
        if fig:
            lines += [f"![{r['name']}]({fig})", ""]
        lines += [f"Data: [{r['name']}.json]({r['name']}.json)", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


# each module registers its cases (at the end: they import this module's register): fluid
# (coexistence, conservation, drop_stability), particles (flow_past_sphere, deposition_pattern,
# brownian), surface (surface_tension), wall (contact_angle, sessile_evaporation, droplet_flow,
# pinned_evaporation, evaporation_flux)
from . import evaporation, fluid, particles, surface, wall  # noqa: E402, F401
