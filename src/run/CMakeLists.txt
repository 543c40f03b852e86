# run: the step loop of `thicken run` as a Runner and its observers (time series, snapshots,
# progress, steady state, jam watch, stop signals, checkpoints), the run file behind RunOutput,
# the run log, exit statuses and the rank helpers of the drivers.
add_library(thicken_run STATIC
  checkpoint_policy.cpp
  jam_watch.cpp
  progress_reporter.cpp
  ranks.cpp
  run_log.cpp
  run_output.cpp
  runner.cpp
  snapshot_writer.cpp
  steady_state.cpp
  stop_signals.cpp
  timeseries_recorder.cpp)
target_include_directories(thicken_run PUBLIC ${PROJECT_SOURCE_DIR}/include/run)
target_link_libraries(thicken_run PUBLIC thicken_io)
