# The fixture of the Python tests: a fresh output folder of a short run that writes every
# kind of output (settle.csv and settle.pvd, series.csv, VTU snapshots, VTI grids, periodic
# and final checkpoints, summary.json, run.json). Arguments: CLI, CASE, OUT.
file(REMOVE_RECURSE "${OUT}")
execute_process(
  COMMAND "${CLI}" run "${CASE}" --out "${OUT}" --until 0.0002
          --set run.settle.max_time_s=0.0001 --set run.settle.on_timeout=continue
          --set output.series_interval_s=0.00002 --set output.snapshot_interval_s=0.00005
          --set output.grid.enabled=true --set "output.grid.times_s=[0.0,0.0001]"
          --set output.checkpoint_interval_s=0.0001
  RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "grainflow run ${CASE} failed (exit code ${status}); see ${OUT}/grainflow.log")
endif()
