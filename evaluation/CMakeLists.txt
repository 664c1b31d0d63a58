# Frozen policies on fixed scenario sets and the run directories they came from: policies by
# name, held-out comparisons with paired intervals (evaluation.h), traffic sweeps (sweep.h), the
# paper's tables and figures from runs' logs (report.h), the robustness suite (stress.h), MVP tuned per
# traffic level and the safety-efficiency frontier (frontier.h). `eval`, `sweep`, `tune-mvp`,
# `stress`, `frontier`, `experiment` and `report` are its command lines.
skysep_library(NAME evaluation
  SRCS evaluation.cc policies.cc sweep.cc report.cc stress.cc frontier.cc tuned_mvp.cc
  DEPS skysep::common skysep::sim skysep::actor skysep::learner)
target_precompile_headers(skysep_evaluation REUSE_FROM skysep_nets)
set_source_files_properties(evaluation.cc sweep.cc report.cc stress.cc frontier.cc tuned_mvp.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
file(READ report_plots.py SKYSEP_REPORT_PLOTS_PY)
configure_file(report_plots_py.h.in ${PROJECT_BINARY_DIR}/evaluation/report_plots_py.h @ONLY)
file(READ sweep_plots.py SKYSEP_SWEEP_PLOTS_PY)
configure_file(sweep_plots_py.h.in ${PROJECT_BINARY_DIR}/evaluation/sweep_plots_py.h @ONLY)
file(READ stress_plots.py SKYSEP_STRESS_PLOTS_PY)
configure_file(stress_plots_py.h.in ${PROJECT_BINARY_DIR}/evaluation/stress_plots_py.h @ONLY)
file(READ frontier_plots.py SKYSEP_FRONTIER_PLOTS_PY)
configure_file(frontier_plots_py.h.in ${PROJECT_BINARY_DIR}/evaluation/frontier_plots_py.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS report_plots.py sweep_plots.py
  stress_plots.py frontier_plots.py)
