#!/usr/bin/python3
"""The cost of one grain step on many ranks, modelled from pieces measured on one node
(docs/performance.md, "One case on many nodes: the model"; issue 35, item 5).

    tools/scaling_model.py [--particles N] [--steps S]

A rank that owns N_r particles in a cube of side L = N_r^(1/3) spacings holds a halo of
H = (L + 2 w)^3 - L^3 copies of its neighbours' particles (w the halo's width in spacings).
One evaluation of the rates (one per leapfrog step) costs

    t = c N_r / (T e_T)                                    the pair passes, T threads
      + (r_kin + r_stress) H / beta + 2 n_nb alpha          the two halo refreshes
      + 3 P alpha_a2a / s_build                              a list build's collectives over all ranks
      + k alpha log2 P                                       the global minima and sums

The refreshes pass messages to the halo's partners only (Communicator::exchange_with); a
list build, every s_build steps, exchanges over all ranks three times (the halo's counts,
the migration's counts and rows).

The inputs (named below with where each comes from) are this machine's measurements where
one node can measure them (c, e_T at 2 threads, w, the record sizes) and a cluster's
published figures where it cannot (alpha, beta, the per-rank cost of MPI_Alltoallv). The
model leaves out the air (not divided yet), the snapshots and checkpoints (rank 0 still
gathers the checkpoints: at 10^8 particles 45 GB, which no rank holds) and the
neighbour-list rebuilds (every 20-50 steps, a few per cent).
"""

import argparse
import math

# Measured on this 2-core machine (docs/performance.md).
CORE_US_PER_PARTICLE_STEP = 0.48  # the leapfrog step of the 1,008,000-particle column on 2 threads, per core
HALO_WIDTH_SPACINGS = 2.5         # 2 h_max + skin: the column on 2 ranks holds 2 or 3 layers of 150 (summary.json "ranks")
RECORD_BYTES_KINEMATICS = 8 * (9 + 6)  # a pair record's x y z h u volume rho, a ReferencePoint (refresh_halo_records)
RECORD_BYTES_STRESS = 8 * (9 + 1)      # a pair record's volume rho c sigma, the viscosity switch
GLOBAL_REDUCTIONS_PER_STEP = 6    # the step's minimum, the lists' validity, h_max, health, census (SphSolver::step)
NEIGHBOUR_RANKS = 26              # a cube's faces, edges and corners
STEPS_PER_BUILD = 30              # the hopper's lists at the impact, rebuilt every 30 steps (the fewest)

# Assumed for a cluster (published figures, not measured here).
LATENCY_S = 1.5e-6                # one small MPI message between nodes (InfiniBand HDR, OSU latency benchmark)
BANDWIDTH_B_PER_S = 12e9          # one node's injection bandwidth (HDR100)
ALLTOALLV_S_PER_RANK = 0.3e-6     # MPI_Alltoallv's cost per rank of the communicator, even for empty messages


def step_cost(particles, ranks, threads, thread_efficiency):
    owned = particles / ranks
    side = owned ** (1 / 3)
    halo = (side + 2 * HALO_WIDTH_SPACINGS) ** 3 - side ** 3
    compute = CORE_US_PER_PARTICLE_STEP * 1e-6 * owned / (threads * thread_efficiency)
    # The halo's bytes leave the node only across the node's surface: with R ranks a node,
    # the node's block of R cubes has the surface of one cube of R times the particles.
    ranks_per_node = max(1, 64 // threads)
    node_side = (owned * ranks_per_node) ** (1 / 3)
    node_halo = (node_side + 2 * HALO_WIDTH_SPACINGS) ** 3 - node_side ** 3
    exchange = ((RECORD_BYTES_KINEMATICS + RECORD_BYTES_STRESS) * node_halo / BANDWIDTH_B_PER_S
                + 2 * NEIGHBOUR_RANKS * LATENCY_S)
    alltoall = 3 * ranks * ALLTOALLV_S_PER_RANK / STEPS_PER_BUILD
    reductions = GLOBAL_REDUCTIONS_PER_STEP * LATENCY_S * math.log2(max(ranks, 2))
    return {"owned": owned, "halo": halo, "compute": compute, "exchange": exchange, "alltoall": alltoall,
            "reductions": reductions, "total": compute + exchange + alltoall + reductions}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--particles", type=float, default=1e8)
    parser.add_argument("--steps", type=float, default=226_300,
                        help="grain steps per simulated second (the 1.667 mm hopper's, docs/performance.md)")
    args = parser.parse_args()
    print("| layout (nodes x ranks x threads) | particles a rank | halo a rank | pair passes [ms] | halo bytes [ms] "
          "| list builds' all-rank exchanges [ms] | reductions [ms] | a step [ms] | 1.0 s [h] |")
    print("|---|---|---|---|---|---|---|---|---|")
    # 64 nodes of 64 cores: one rank a node of 64 threads, 16 of 4, 64 of 1; and 1024 ranks.
    for nodes, ranks, threads, efficiency in ((64, 64, 64, 0.6), (64, 64, 64, 0.85), (64, 1024, 4, 0.85),
                                              (64, 4096, 1, 1.0), (16, 1024, 1, 1.0)):
        c = step_cost(args.particles, ranks, threads, efficiency)
        ms = lambda s: f"{1e3 * s:.2f}"
        print(f"| {nodes} x {ranks // nodes} x {threads} (e_T {efficiency:g}) | {c['owned']:,.0f} | {c['halo']:,.0f} "
              f"({c['halo'] / c['owned']:.0%}) | {ms(c['compute'])} | {ms(c['exchange'])} | {ms(c['alltoall'])} | "
              f"{ms(c['reductions'])} | {ms(c['total'])} | {c['total'] * args.steps / 3600:.2f} |")


if __name__ == "__main__":
    main()
