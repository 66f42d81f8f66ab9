"""The CUDA backend against the CPU backend under the Numba CUDA simulator
(NUMBA_ENABLE_CUDASIM=1 must be set before numba is imported: each check runs in a subprocess).
The same script runs unchanged on a real GPU (without the variable; scripts/gpu_check.sh).

Two Simulations of the same case, one per backend, start from the same state; then every stage
is run on both from that state and every array it writes is compared (float64: 1e-12 relative,
the issue's bound), and last a short run of whole steps is compared field by field (the
particles matched by id).  The cases run in two processes side by side, each compiling the CPU path once.
Cases: a 2D drop on the heated wall with an open top, point particles (Brownian, with the wedge
probe) and a rigid body, on a wettability patch with a hysteresis contact line pinned from the
first check (every stage there is, the line's hold too), and the same drop in the variational
cohesive mode (its gather sums, own ranges and phi terms on the patch and at the open top); the
same drop with Korteweg stress and the adaptive long range with its grad-h term (the gradient
pass's other branch); a 3D periodic box with a fixed sphere (periodic wrap, 3D children); and the
Korteweg drop again with the pair passes as cell tiles through shared memory
(numerics.gpu_strategy: tiles), stage by stage.  Last, on the cases with an open top, its
exchange with work of every kind (particles leaving, entering,
deleted and added), from the same state on both."""

from ..helpers import run_under_cudasim

SCRIPT = r"""
import sys
import numpy as np
from coffeering.config import Case
from coffeering.sim import Simulation
from coffeering.validation.wall import sessile_case
from coffeering.validation.particles import flow_case

pinned_ke = []

def pin_ring(sim):
    # a hold ring through the drop's wall layer (passes.pin_particle)
    info = sim.info
    c = list(info.get("centre", [0.0, 0.0, 0.0])) + [0.0, 0.0, 0.0]
    mid = 0.5 * (info["rho_l_binodal"] + info["rho_v_binodal"])
    # and its barrier beyond 0.4 D, up to 4 dx, on everything denser than a tenth of the mid density
    return (float(c[0]), float(c[1]), float(c[2]), 0.3 * info.get("diameter", 4.0), 2.0 * info["dx"], mid,
            float(sim.domain.wall_pos), sim.case.dim - 1, 0.4 * info.get("diameter", 4.0), 4.0 * info["dx"], 0.1 * mid)

def check(which, steps):
    global cpu, gpu, worst
    which, _, strategy = which.partition(":")  # "case:tiles" runs the GPU's pair passes as cell tiles
    if which == "flow3d":
        # 6^3 lattice sites (eps_k 1.3 keeps the reach inside half the box; parity needs no accuracy)
        case = flow_case(3, 0.625, 3.75, 0.0, smoothing=1.3)
    else:
        # the Korteweg case's adaptive long range (and the variational one) reaches 4 h of the vapour: a
        # denser vapour keeps it in the box
        ratio, D = (0.05, 6.0) if which in ("korteweg", "variational") else (0.008, 8.0)
        case = sessile_case(0.5, D, 0.3, "neutral", vapour={"ratio": ratio}, height_factor=3.0,
                             relax_steps=2 if which == "wall" else 0, long_range={"mode": "fixed"})
        d = case.model_dump(mode="json")
        d["particles"]["points"] = {"count": 20, "seed": 3}
        d["particles"]["rigid"] = [{"count": 1, "diameter": 1.5}]
        if which in ("wall", "variational"):  # the patch's image pairs, and the line pinned from the first check
            d["wall"]["pattern"] = {"radius": 2.0, "inside": 1.5, "outside": 0.6}
            d["wall"]["contact_line"] = {"model": "hysteresis", "pinning": "hold", "receding_angle": 5.0,
                                         "advancing_angle": 175.0, "check_every": 1}
        if which == "variational":  # its gather sums, own ranges and phi terms, on the patch and at the top
            d["numerics"]["long_range"] = {"mode": "variational", "factor": 2.0}
        if which == "korteweg":
            d["fluid"]["korteweg"] = 0.5
            d["numerics"]["long_range"] = {"mode": "adaptive", "factor": 2.0, "grad_h": True}
        case = Case.model_validate(d)
    cpu = Simulation(case, backend_name="cpu")
    gpu = Simulation(case, backend_name="cuda", allow_simulator=True)
    assert gpu.backend.name == "cuda"
    if strategy:
        # built by the gather (its relaxation's passes are the ones the stage checks repeat: under
        # the simulator the tiles' barriers make every pair pass some ten times slower)
        gpu.backend.strategy = strategy
    worst = {}

    def rel(x, y):
        x, y = np.asarray(x, float), np.asarray(y, float)
        return float(np.abs(x - y).max() / max(np.abs(x).max(), 1e-300)) if x.size else 0.0

    def compare(stage, names=None, points=False, extra=None):
        a, b = cpu.state, gpu.state
        n = a.n
        assert b.n == n
        err = 0.0
        for k in names or ("pos", "vel", "rho", "rho_lr", "T", "e", "u", "h", "acc", "dedt", "dudt", "S", "C", "chi",
                           "grad_rho", "lap_rho", "q_wall", "p_wall", "p_top", "p_solid", "pairs", "pid"):
            err = max(err, rel(getattr(a, k)[..., :n], getattr(b, k)[..., :n]))
        if points and cpu.points is not None:
            for k in ("pos", "vel", "u", "rho_f", "mu_f", "T_f", "h", "rho_s", "grad_rho", "rho_w", "liquid", "state"):
                err = max(err, rel(getattr(cpu.points, k), getattr(gpu.points, k)))
        if extra is not None:
            err = max(err, rel(*extra))
        worst[stage] = err
        # both go on from the CPU's arrays: each stage is judged alone
        for k in ("pos", "vel", "rho", "rho_lr", "T", "e", "u", "h", "acc", "dedt", "dudt", "S", "C", "chi", "grad_rho",
                  "lap_rho", "q_wall", "p_wall", "p_top", "p_solid", "pairs", "pid", "kind", "m", "body", "ref"):
            getattr(b, k)[...] = getattr(a, k)
        gpu.push()

    # stage by stage, from the built (and relaxed) state
    compare("initial state", points=True)
    dt = cpu.dt
    g = np.array([0.0, -1.0, 0.0])  # a g to weigh m g.v
    books = [sim.backend.book_sums(sim._state, g) for sim in (cpu, gpu)]
    # sums that cancel (a box's net momentum): judged against the sum of the terms' magnitudes
    st = cpu.state
    fl = st.kind[:st.n] == 0
    scale = max(np.abs(st.q_wall[:st.n]).sum(), np.abs(st.p_wall[:st.n]).sum(), np.abs(st.p_top[:st.n]).sum(),
                np.abs(st.m[:st.n] * (g @ st.vel[:, :st.n]))[fl].sum(), np.abs(st.p_solid[:st.n]).sum())
    worst["book_sums"] = float(np.abs(np.subtract(*books)).max() / scale)
    for name, call in [
            ("kick", lambda s: s.backend.kick(s._state, 0.5 * dt)),
            ("bodies_velocity", lambda s: s.backend.bodies_velocity(s._state, s.bodies)),
            ("drift", lambda s: s.backend.drift(s._state, dt)),
            ("bodies_place", lambda s: s.backend.bodies_place(s._state, s.bodies)),
            ("sort", lambda s: s.backend.sort(s._state)),
            ("density", lambda s: s.backend.density(s._state, update_h=True, iterations=1)),
            ("buffer", lambda s: s.backend.buffer(s._state)),
            ("predict+temperature", lambda s: (s.backend.predict(s._state, 0.5 * dt),
                                               s.backend.temperature(s._state, "predicted"))),
            ("rates", lambda s: s._rates("predicted")),
            ("temperature", lambda s: s.backend.temperature(s._state)),
            ("pin", lambda s: pinned_ke.append(s.backend.pin(s._state, pin_ring(s)) if s.domain.wall else 0.0)),
            ("damp", lambda s: s.backend.damp(s._state, 0.98))]:
        for sim in (cpu, gpu):
            call(sim)
            sim._host_stale = True
        extra = None
        if name == "rates" and cpu.bodies is not None:
            extra = (np.r_[cpu.bodies.force.ravel(), cpu.bodies.torque.ravel()],
                     np.r_[gpu.bodies.force.ravel(), gpu.bodies.torque.ravel()])
        if name == "pin":
            extra = (pinned_ke[-2:-1], pinned_ke[-1:])
        compare(name, extra=extra)
        if name == "sort":
            cpu.backend.sort(cpu._state)  # both grids built from the same arrays again
            gpu.backend.sort(gpu._state)
            gpu._host_stale = True
            compare("sort (again)")
    for label, f in [("probe", lambda s: s.backend.probe(s._state)),
                     ("extent", lambda s: np.r_[s.backend.extent(s._state)]),
                     ("step_limits", lambda s: s.backend.step_limits(s._state, s.case.numerics))]:
        worst[label] = rel(f(cpu), f(gpu))
    # the particle that sets the step: mirror twins of the symmetric drop tie to rounding, and a GPU
    # rounds otherwise (fused multiply-adds): its choice must hold the smallest limit, to 1e-12
    i, j = cpu.backend.limit_index, gpu.backend.limit_index
    worst["limit_index"] = rel(cpu.backend.limits[i], cpu.backend.limits[j])
    if cpu.domain.top:  # the CPU runs the exchange every step: the device's flag against the host's truth
        st, dom = cpu.state, cpu.domain
        y, buf = st.pos[dom.normal_axis, :st.n], st.kind[:st.n] == 2
        outside = (y < dom.top_pos) | (y >= dom.top_pos + dom.buffer) | (st.vel[dom.normal_axis, :st.n] < 0.0)
        truth = bool(np.any(~buf & (y >= dom.top_pos)) or np.any(buf & outside))
        worst["top_pending"] = float(truth != bool(gpu.backend.top_pending(gpu._state, gpu.domain, True)))
    if cpu.points is not None:
        for sim in (cpu, gpu):
            sim.backend.points_sample(sim._state, sim._points)
            sim.backend.points_update(sim._points, dt, 0.0, sim.domain, cpu.step + 7)  # Brownian: on by default
            sim._points_stale = True
        compare("points", points=True)
        gpu.backend.points_upload(cpu.points)

    # whole steps from here, each backend on its own
    cpu.run(steps=steps)
    gpu.run(steps=steps)
    a, b = cpu.state, gpu.state
    oa, ob = np.argsort(a.pid[:a.n]), np.argsort(b.pid[:b.n])
    assert a.n == b.n
    run = 0.0
    for k in ("pos", "vel", "rho", "T", "e", "h", "acc", "dedt"):
        run = max(run, rel(getattr(a, k)[..., :a.n][..., oa], getattr(b, k)[..., :b.n][..., ob]))
    if cpu.points is not None:
        run = max(run, rel(cpu.points.pos, gpu.points.pos), rel(cpu.points.state, gpu.points.state))
    if cpu.bodies is not None:
        run = max(run, rel(cpu.bodies.X, gpu.bodies.X), rel(cpu.bodies.V, gpu.bodies.V))
    run = max(run, rel([cpu.t, cpu.budget.wall_heat, cpu.totals()["total_energy"]],
                       [gpu.t, gpu.budget.wall_heat, gpu.totals()["total_energy"]]))
    worst[f"{steps} steps"] = run

    if cpu.domain.top and not strategy:
        # the open top's exchange with work of every kind, from the CPU's state: the three highest
        # fluid particles just above the plane (they leave), the two lowest buffer particles just
        # below it (they enter), the outer half of the buffer layer over half the box's width
        # beyond the layer (deleted: the inflow refills the gap, the buffer moving in)
        st, dom = cpu.state, cpu.domain
        n, nax = st.n, dom.normal_axis
        y = st.pos[nax, :n]
        fl, buf = np.flatnonzero(st.kind[:n] == 0), np.flatnonzero(st.kind[:n] == 2)
        by = buf[np.argsort(y[buf])]
        st.pos[nax, fl[np.argsort(y[fl])[-3:]]] = dom.top_pos + 0.1 * dom.buffer
        st.pos[nax, by[:2]] = dom.top_pos - 1e-3
        gap = buf[(y[buf] >= dom.top_pos + 0.5 * dom.buffer) & (st.pos[0, buf] < dom.lo[0] + 0.5 * dom.length[0])]
        st.pos[nax, gap] = dom.top_pos + dom.buffer + 0.01
        st.vel[nax, buf] = -np.abs(st.vel[nax, buf]) - 1e-3
        gb = gpu.state
        for k in ("pos", "vel", "rho", "rho_lr", "T", "e", "u", "h", "acc", "dedt", "dudt", "S", "C", "chi", "grad_rho",
                  "lap_rho", "q_wall", "p_wall", "p_top", "p_solid", "pairs", "pid", "kind", "m", "body", "ref"):
            getattr(gb, k)[...] = getattr(st, k)
        gpu.push()
        pid0 = cpu.next_pid
        for sim in (cpu, gpu):
            sim._exchange_top()
        books = ("energy_out", "energy_in", "mass_out", "mass_in", "n_out", "n_in")
        added = cpu.next_pid - pid0
        print(f"open top: {n} -> {cpu.state.n} particles, {cpu.budget.n_out} out, {cpu.budget.n_in} in, {added} added")
        assert cpu.budget.n_out >= 3 and cpu.budget.n_in >= 2 and added > 0, \
            "the exchange case has no work of some kind"
        assert (gpu.state.n, gpu.next_pid) == (cpu.state.n, cpu.next_pid)
        compare("open top", names=("pos", "vel", "rho", "rho_lr", "T", "e", "u", "h", "acc", "dedt", "dudt", "S", "C",
                                   "chi", "grad_rho", "lap_rho", "q_wall", "p_wall", "p_top", "p_solid", "pid", "kind",
                                   "m", "body", "ref"),
                extra=([getattr(cpu.budget, k) for k in books], [getattr(gpu.budget, k) for k in books]))
        # more new particles than the arrays have room for: both grow by State.reserve's rule
        st = cpu.state
        k = st.capacity - st.n + 2
        donors = np.arange(k, dtype=np.int64) % st.n
        at = st.pos[:, donors] + 0.01
        for sim in (cpu, gpu):
            sim.backend.top_append(sim._state, donors, at, np.arange(k, dtype=np.int64) + sim.next_pid)
            sim._host_stale = True
        assert gpu.state.capacity == cpu.state.capacity > cpu.state.n
        compare("append past capacity", names=("pos", "vel", "rho", "h", "e", "pid", "kind", "m", "S"))
    for k, v in worst.items():
        print(f"{which + ':' + (strategy or 'gather'):16s} n={a.n:5d} {k:22s} {v:.3g}")
    print("pairs cpu", cpu.backend.pair_counts, "cuda", gpu.backend.pair_counts)
    print("WORST", max(worst.values()))

    return max(worst.values()), cpu.backend.pair_counts == gpu.backend.pair_counts

results = [check(w, int(k)) for w, k in zip(sys.argv[1::2], sys.argv[2::2])]
sys.exit(0 if all(e <= 1e-12 and same for e, same in results) else 1)
"""


def test_cuda_backend_matches_the_cpu_stage_by_stage_and_over_steps():
    # two processes, one per strategy (the simulator runs on one core): the gather's three cases in
    # one, so the CPU path compiles once, and the tiles' case beside it.  Whole steps: two of the
    # wall case (a step and the hand-over to the next; each costs ~19 s under the simulator), one
    # of the others, none of the box and the tiles, whose stages are compared one by one
    from concurrent.futures import ThreadPoolExecutor

    runs = [["wall", "2", "korteweg", "1", "flow3d", "0"], ["korteweg:tiles", "0", "variational", "1"]]
    with ThreadPoolExecutor(len(runs)) as pool:
        results = list(pool.map(lambda args: run_under_cudasim(SCRIPT, timeout=900, args=args), runs))
    for args, r in zip(runs, results, strict=True):
        assert r.returncode == 0, r.stdout + r.stderr[-4000:]
        assert r.stdout.count("WORST") == len(args) // 2, r.stdout
