#!/usr/bin/env bash
# One case on many ranks under Slurm (issue 35, item 6): submit with the ranks you want, e.g.
#   sbatch --ntasks=64 --cpus-per-task=1 tools/slurm/mpi_run.sbatch cases/column.json --out output/column_64
# Every argument after the script is grainflow run's. The ranks divide the grains among them
# (docs/notes/mpi-design.md says which cases can run on many ranks so far) and rank 0 writes
# the one output folder. mpirun inside the allocation starts one rank per task on the
# allocation's nodes (OpenMPI reads Slurm's allocation); each rank runs --cpus-per-task
# OpenMP threads. GRAINFLOW names the program (default: build/bin/grainflow in the folder the
# job was submitted from; sbatch runs a copy of this script from its spool).
#SBATCH --job-name=grainflow
#SBATCH --output=grainflow-%j.out
set -euo pipefail
program=${GRAINFLOW:-${SLURM_SUBMIT_DIR:-.}/build/bin/grainflow}
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
if [[ $(id -u) == 0 ]]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
echo "grainflow on ${SLURM_NTASKS:-1} ranks x ${OMP_NUM_THREADS} threads: $program run $*"
exec mpirun -np "${SLURM_NTASKS:-1}" --bind-to none "$program" run "$@"
