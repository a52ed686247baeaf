# Sourced by the tests that need Slurm (study_slurm.sh, mpi_slurm.sh): exits 77, ctest's
# skip, where no Slurm controller answers; tools/slurm/one_node.sh brings one up on a Debian
# machine (.ci/run does).
if ! command -v sbatch > /dev/null || ! sinfo -h > /dev/null 2>&1; then
  echo "skipped: no Slurm controller answers (tools/slurm/one_node.sh starts one)"
  exit 77
fi
