"""Reference drag of a periodic array of discs (2D) or spheres (3D), Stokes and Oseen, by a
regularised-Stokeslet immersed-boundary solution on a periodic FFT grid (the method and its
checks: coffeering/validation/array_drag.py).  Prints a table and writes JSON (``--json PATH``).

    python scripts/periodic_array_drag.py --dim 2 --grids 256 512
    python scripts/periodic_array_drag.py --dim 3 --grids 48 64
"""

from __future__ import annotations

import argparse
import json

from coffeering.validation.array_drag import array_drag, hasimoto


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--box", type=float, default=10.0)
    ap.add_argument("--diameter", type=float, default=2.5)
    ap.add_argument("--re", type=float, default=1.0, help="Reynolds number rho U D / mu of the Oseen solution")
    ap.add_argument("--grids", type=int, nargs=2, default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    dim, L, a = args.dim, args.box, 0.5 * args.diameter
    grids = args.grids or ([256, 512] if dim == 2 else [48, 64])
    rho_u = args.re / args.diameter  # mu = U = 1
    rows = []
    for N in grids:
        s = array_drag(dim, L, a, N, 0.0)
        o = array_drag(dim, L, a, N, rho_u)
        rows.append({"grid": N, "spacing": L / N, "stokes": s, "oseen": o, "ratio": o / s})
        print(
            f"N = {N:4d}  h = {L / N:.4f}  F/(mu U): Stokes {s:.4f}  Oseen(Re = {args.re:g}) {o:.4f}  "
            f"ratio {o / s:.4f}",
            flush=True,
        )
    (h1, r1), (h2, r2) = [(r["spacing"], r) for r in rows]
    ext = {k: r2[k] + (r2[k] - r1[k]) * h2 / (h1 - h2) for k in ("stokes", "oseen", "ratio")}
    ref = hasimoto(dim, L, a)
    print(
        f"extrapolated: Stokes {ext['stokes']:.4f} (Hasimoto {ref:.4f}, {ext['stokes'] / ref - 1:+.2%}), "
        f"Oseen/Stokes {ext['ratio']:.4f}"
    )
    out = {
        "dim": dim,
        "box": L,
        "diameter": args.diameter,
        "re": args.re,
        "rows": rows,
        "extrapolated": ext,
        "hasimoto": ref,
    }
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
