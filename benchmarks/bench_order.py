"""Which routing solver orders the targets: LKH-3 (elkai), PyVRP, OR-Tools, on Dubins GTSPs;
and, with --end-to-end, what solve_mission(order="optimize") gives.

    python benchmarks/bench_order.py [--sizes 10,20,50] [--headings 8] [--budget 1.0] [--seed 0]
    python benchmarks/bench_order.py --end-to-end [--sizes 10,20] [--spacings 1,2,4] [--numpy-peer]
    python benchmarks/bench_order.py --held-karp [--repeat 3]

Held–Karp (--held-karp): exact_order (the C++ core, single thread and every core) against the
NumPy programme it replaced (:func:`numpy_exact_order`, kept in this script as the peer only)
on 8 and 10 targets x 32 and 64 headings with a depot, 8 closed; both must give the same
length. --numpy-peer runs the end-to-end rows with that NumPy programme in place of the core's.

End to end: targets uniform in a square of side s r sqrt(n) for each spacing s, start = goal =
origin; time and length of solve_mission(order="optimize"), its certified gap where it has
one, and how much shorter it is than the best straight-line order (LKH-3 on the Euclidean
distances) flown with optimal headings (solve_mission on that order); up to 10 targets, how far
it is above the exact optimum over orders (Held–Karp on 128 headings a target, flown with
optimal headings: the best order the samples can show).

Each instance: ``n`` targets uniform in a square of side 2 r sqrt(n) (about 2 r apart, where the
Dubins order differs most from the straight-line one), free headings, start = goal = origin
heading east; ``--headings`` sampled headings per target; the sampled graph is built once by
dubtour.order.build_graph. Every solver gets the same graph and the same time budget (LKH-3:
one run with TIME_LIMIT, which leaves out its set-up, so the others then get LKH's wall time
when it is longer; PyVRP: MaxRuntime; OR-Tools: guided local search with a time limit);
its order is priced the same way (the layered programme over the sampled headings, so a
solver's heading choice does not count, only its order). For n <= 12 the exact optimum over
orders (Held–Karp) is given too. Single thread for NumPy; the solvers are single-threaded.
"""

from __future__ import annotations

import argparse
import os
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from dubtour import Target  # noqa: E402
from dubtour.order import _lkh_order, build_graph, exact_order, order_cost  # noqa: E402

SCALE = 1000.0  # integer costs for PyVRP and OR-Tools: 1/1000 of a radius


def instance(n: int, seed: int):
    rng = np.random.default_rng(seed)
    side = 2.0 * np.sqrt(n)
    targets = [Target(*rng.uniform(-side / 2, side / 2, 2)) for _ in range(n)]
    start = np.array([0.0, 0.0, 0.0])
    return start, targets


def matrix(graph):
    """Depot 0, then the nodes: integer costs, a large number for the forbidden arcs."""
    N = len(graph.target)
    big = 10 ** 9
    W = np.full((N + 1, N + 1), big, dtype=np.int64)
    link = np.where(np.isfinite(graph.link), np.rint(graph.link * SCALE), big)
    W[1:, 1:] = link
    W[0, 1:] = np.rint(graph.first * SCALE)
    W[1:, 0] = np.rint(graph.last * SCALE)
    np.fill_diagonal(W, 0)
    return W


def decode(graph, nodes):
    seen = []
    for v in nodes:
        t = int(graph.target[v])
        if t not in seen:
            seen.append(t)
    return seen


def run_lkh(graph, budget, seed):
    return _lkh_order(graph, seed, runs=1, time_limit=budget)


def run_pyvrp(graph, budget, seed):
    import pyvrp
    from pyvrp.stop import MaxRuntime

    W = matrix(graph)
    N = len(graph.target)
    locations = [pyvrp.Location(0.0, 0.0) for _ in range(N + 1)]
    groups = [pyvrp.ClientGroup([int(v) for v in nodes]) for nodes in graph.nodes]
    clients = [pyvrp.Client(location=v + 1, required=False, group=int(graph.target[v]))
               for v in range(N)]
    data = pyvrp.ProblemData(locations, clients, [pyvrp.Depot(0)],
                             [pyvrp.VehicleType(1, start_depot=0, end_depot=0)],
                             [W], [np.zeros_like(W)], groups)
    res = pyvrp.solve(data, MaxRuntime(budget), seed=seed, display=False)
    route = res.best.routes()[0]
    return decode(graph, [a.idx for a in route if a.is_client()])


def run_ortools(graph, budget, seed):
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    W = matrix(graph)
    N = len(graph.target)
    manager = pywrapcp.RoutingIndexManager(N + 1, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    cb = routing.RegisterTransitMatrix(W.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    for nodes in graph.nodes:
        routing.AddDisjunction([manager.NodeToIndex(int(v) + 1) for v in nodes], 10 ** 12, 1)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH)
    params.time_limit.FromMilliseconds(int(budget * 1000))
    sol = routing.SolveWithParameters(params)
    index = routing.Start(0)
    visits = []
    while not routing.IsEnd(index):
        node = manager.IndexToNode(index)
        if node:
            visits.append(node - 1)
        index = sol.Value(routing.NextVar(index))
    return decode(graph, visits)


SOLVERS = {"lkh": run_lkh, "pyvrp": run_pyvrp, "ortools": run_ortools}


def straight_line_order(start, targets):
    """The shortest Euclidean tour from the start through the targets (LKH-3, depot 0)."""
    import elkai

    pts = np.array([start[:2]] + [[t.x, t.y] for t in targets])
    d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    tour = elkai.DistanceMatrix(np.rint(d * 1000).astype(int).tolist()).solve_tsp(runs=3)
    tour = tour[:-1]
    at = tour.index(0)
    tour = tour[at:] + tour[:at]
    return [i - 1 for i in tour[1:]]


def end_to_end(sizes, spacings, seed):
    from dubtour import solve_mission

    print(f"{'n':>4} {'spacing':>7} {'time s':>7} {'length':>10} {'gap':>7} "
          f"{'straight':>10} {'gain':>7} {'vs exact':>8}")
    for n in sizes:
        for spacing in spacings:
            rng = np.random.default_rng(seed)
            side = spacing * np.sqrt(n)
            targets = [Target(*rng.uniform(-side / 2, side / 2, 2)) for _ in range(n)]
            start = (0.0, 0.0, 0.0)
            t0 = time.perf_counter()
            res = solve_mission(start, None, targets, 1.0, order="optimize", seed=seed)
            dt = time.perf_counter() - t0
            order = straight_line_order(start, targets)
            flat = solve_mission(start, None, [targets[i] for i in order], 1.0)
            gap = "-" if res.gap is None else f"{100 * res.gap:.1f}%"
            gain = 100 * (1 - res.length / flat.length)
            exact = "-"
            if n <= EXACT_REFERENCE:
                best = exact_reference(start, targets)
                exact = f"{100 * (res.length / min(best, res.length) - 1):.2f}%"
            print(f"{n:>4} {spacing:>7g} {dt:>7.2f} {res.length:>10.4f} {gap:>7} "
                  f"{flat.length:>10.4f} {gain:>6.2f}% {exact:>8}")


#: Up to this many targets the end-to-end run also gives the exact optimum over orders.
EXACT_REFERENCE = 10


def exact_reference(start, targets) -> float:
    """The exact optimum over orders (Held–Karp on 128 headings a target, twice the
    search's 64), each order flown with optimal headings: the column
    "vs exact" is how far the search's tour is above it."""
    from dubtour import solve_mission
    from dubtour.order import build_graph, exact_order
    from dubtour.words import parse_words

    q = np.asarray(start, float)
    graph = build_graph(q, q, targets, 1.0, parse_words("all"), 128)
    order = exact_order(graph)[1]
    return solve_mission(start, None, [targets[i] for i in order], 1.0).length


# --- the peer: the NumPy Held–Karp that exact_order replaced ------------------------------


def numpy_exact_order(graph) -> tuple[float, list[int]]:
    """THE PEER, NOT THE LIBRARY: the NumPy Held–Karp that dubtour.order.exact_order was
    before the programme moved to the C++ core (integ 11619e9), kept here to time against.

    For a closed tour the first target is fixed (a cycle has no start) and the programme is
    run for each of its nodes at once.
    """
    n = graph.n
    t_of = graph.target
    bit = 1 << t_of
    if graph.first is not None:
        src = np.array([0])  # one source: the depot
        init = graph.first[None, :].copy()  # (S, N)
        close = graph.last[:, None]  # (N, S)
        mask0 = 0
        start_mask_of = bit  # each node starts its own subset
    else:
        src = graph.nodes[0]
        init = graph.link[src, :].copy()
        init[:, graph.nodes[0]] = np.inf
        close = graph.link[:, src]
        mask0 = 1
        start_mask_of = bit | 1
    S, N = init.shape
    full = (1 << n) - 1
    dp = np.full((1 << n, S, N), np.inf)
    par = np.full((1 << n, S, N), -1, dtype=np.int32)
    for v in range(N):
        if graph.first is None and t_of[v] == 0:
            continue
        dp[start_mask_of[v], :, v] = init[:, v]
    for mask in range(1, full + 1):
        if mask0 and not mask & 1:
            continue
        row = dp[mask]
        if not np.isfinite(row).any():
            continue
        inside = (mask >> t_of) & 1
        alive = np.flatnonzero(inside & np.isfinite(row).any(axis=0))
        out = np.flatnonzero(inside == 0)
        if out.size == 0 or alive.size == 0:
            continue
        cand = row[:, alive, None] + graph.link[np.ix_(alive, out)][None]  # (S, A, O)
        k = np.argmin(cand, axis=1)
        val = np.take_along_axis(cand, k[:, None, :], axis=1)[:, 0, :]
        new = mask | bit[out]
        cur = dp[new, :, out].T  # (S, O)
        better = val < cur
        ss, oo = np.nonzero(better)
        dp[new[oo], ss, out[oo]] = val[ss, oo]
        par[new[oo], ss, out[oo]] = alive[k[ss, oo]]
    final = dp[full] + close.T  # (S, N)
    if not np.isfinite(final).any():
        return np.inf, []
    s, v = np.unravel_index(int(np.argmin(final)), final.shape)
    length = float(final[s, v])
    seq, mask = [int(v)], full
    while True:
        u = int(par[mask, s, seq[-1]])
        mask ^= 1 << int(t_of[seq[-1]])
        if u < 0:
            break
        seq.append(u)
    seq.reverse()
    order = [int(t_of[u]) for u in seq]
    if graph.first is None:
        order = [0] + order
    return length + graph.fixed, order


def held_karp(repeat: int, seed: int) -> None:
    """exact_order (the core) against numpy_exact_order, same graphs, best of ``repeat``."""
    print(f"{'n':>4} {'k':>4} {'tour':>6} {'numpy s':>8} {'core 1t s':>9} {'core s':>7} "
          f"{'ratio 1t':>8} {'ratio':>7}")
    cases = [(8, 32, False), (8, 64, False), (10, 32, False), (10, 64, False), (8, 32, True)]
    for n, k, closed in cases:
        start, targets = instance(n, seed)
        graph = build_graph(None if closed else start, None if closed else start, targets,
                            1.0, "all", k)
        times = {}
        for name, fn in (("numpy", numpy_exact_order),
                         ("core1", lambda g: exact_order(g, workers=1)),
                         ("core", exact_order)):
            best, length = np.inf, None
            for _ in range(repeat):
                t0 = time.perf_counter()
                length = fn(graph)[0]
                best = min(best, time.perf_counter() - t0)
            times[name] = (best, length)
        ln, lc = times["numpy"][1], times["core"][1]
        assert abs(ln - lc) <= 1e-9 * abs(ln), (n, k, ln, lc)
        print(f"{n:>4} {k:>4} {'closed' if closed else 'open':>6} {times['numpy'][0]:>8.4f} "
              f"{times['core1'][0]:>9.4f} {times['core'][0]:>7.4f} "
              f"{times['numpy'][0] / times['core1'][0]:>7.1f}x "
              f"{times['numpy'][0] / times['core'][0]:>6.1f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10,20,50")
    ap.add_argument("--headings", type=int, default=8)
    ap.add_argument("--budget", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--solvers", default=",".join(SOLVERS))
    ap.add_argument("--end-to-end", action="store_true")
    ap.add_argument("--spacings", default="1,2,4")
    ap.add_argument("--numpy-peer", action="store_true")
    ap.add_argument("--held-karp", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if args.held_karp:
        print(f"load average {os.getloadavg()[0]:.2f}")
        held_karp(args.repeat, args.seed)
        return
    if args.numpy_peer:
        import dubtour.order

        dubtour.order.exact_order = numpy_exact_order
    if args.end_to_end:
        print(f"load average {os.getloadavg()[0]:.2f}"
              + ("; Held-Karp: the NumPy peer" if args.numpy_peer else ""))
        end_to_end([int(v) for v in args.sizes.split(",")],
                   [float(v) for v in args.spacings.split(",")], args.seed)
        return
    print(f"load average {os.getloadavg()[0]:.2f}; headings {args.headings}; "
          f"budget {args.budget} s")
    print(f"{'n':>4} {'solver':>8} {'time s':>7} {'length':>10} {'vs best':>8}")
    for n in (int(v) for v in args.sizes.split(",")):
        start, targets = instance(n, args.seed)
        graph = build_graph(start, start, targets, 1.0, "all", args.headings)
        rows = []
        if n <= 12:
            t0 = time.perf_counter()
            length, _ = exact_order(graph)
            rows.append(("exact", time.perf_counter() - t0, length))
        budget = args.budget
        for name in args.solvers.split(","):
            t0 = time.perf_counter()
            order = SOLVERS[name](graph, budget, args.seed)
            dt = time.perf_counter() - t0
            if name == "lkh":  # LKH's limit leaves out its set-up: match its wall time
                budget = max(budget, dt)
            assert sorted(order) == list(range(n)), (name, order)
            rows.append((name, dt, order_cost(graph, order)[0]))
        best = min(r[2] for r in rows)
        for name, dt, length in rows:
            print(f"{n:>4} {name:>8} {dt:>7.2f} {length:>10.4f} "
                  f"{100 * (length / best - 1):>7.2f}%")


if __name__ == "__main__":
    main()
