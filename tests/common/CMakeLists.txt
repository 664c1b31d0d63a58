skysep_test(NAME common_test
  SRCS config_test.cc blas_env_test.cc stats_test.cc checkpoint_file_test.cc tensor_pack_test.cc
       run_dir_test.cc
       tfevents_test.cc
       heap_test.cc script_test.cc seeds_test.cc
  DEPS skysep::common)

skysep_test(NAME wire_test
  SRCS wire_checks_test.cc transport_test.cc rebinding_transport_test.cc
  DEPS skysep::wire)

skysep_test(NAME sim_test
  SRCS sim/geometry_test.cc sim/scenario_test.cc sim/dynamics_test.cc sim/observation_test.cc
       sim/proximity_test.cc
       sim/metrics_test.cc sim/mvp_test.cc sim/mvp_bluesky_test.cc sim/shield_test.cc sim/env_test.cc sim/normalization_test.cc sim/render_test.cc
  DEPS skysep::sim skysep::render)
target_compile_definitions(common_test PRIVATE SKYSEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The event files' framing and protobuf decoded by an independent reader (no skysep code).
add_test(NAME tfevents_golden_independent
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tfevents_check.py --golden
                 ${PROJECT_SOURCE_DIR}/tests/data/golden.tfevents)
set_tests_properties(tfevents_golden_independent PROPERTIES LABELS unit TIMEOUT 60)

skysep_test(NAME dds_xml_test
  SRCS dds_xml_test.cc
  DEPS skysep::dds)
