# libFuzzer targets (SKYSEP_FUZZ=ON with clang; tests/fuzz/run.sh builds and runs them). Every
# library of this build is compiled with coverage instrumentation and AddressSanitizer.
# The config checks without the components' LibTorch code (torch-free, so the fuzz build stays
# small): each component's config rules, compiled here on their own.
add_library(skysep_fuzz_validate STATIC ${PROJECT_SOURCE_DIR}/cli/validate.cc
            ${PROJECT_SOURCE_DIR}/actor/actor_config.cc ${PROJECT_SOURCE_DIR}/learner/learner_config.cc)
target_include_directories(skysep_fuzz_validate PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_link_libraries(skysep_fuzz_validate PUBLIC skysep::replay skysep::sim)

add_library(skysep_fuzz_episode_log STATIC ${PROJECT_SOURCE_DIR}/learner/episode_log.cc)
target_include_directories(skysep_fuzz_episode_log PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_link_libraries(skysep_fuzz_episode_log PUBLIC skysep::sim)

# The format-1 archive reader of `checkpoint upgrade` (torch-free, zlib for its code files).
add_library(skysep_fuzz_legacy STATIC ${PROJECT_SOURCE_DIR}/learner/legacy_archive.cc)
target_include_directories(skysep_fuzz_legacy PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_link_libraries(skysep_fuzz_legacy PUBLIC skysep::common ZLIB::ZLIB)

# tune-mvp's tuned.csv reader (torch-free).
add_library(skysep_fuzz_tuned STATIC ${PROJECT_SOURCE_DIR}/evaluation/tuned_mvp.cc)
target_include_directories(skysep_fuzz_tuned PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_link_libraries(skysep_fuzz_tuned PUBLIC skysep::sim)

foreach(t fuzz_wire fuzz_config fuzz_files)
  add_executable(${t} ${t}.cc)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer,address)
endforeach()
target_link_libraries(fuzz_wire PRIVATE skysep::replay skysep::wire skysep::monitor)
target_link_libraries(fuzz_config PRIVATE skysep_fuzz_validate)
target_link_libraries(fuzz_files PRIVATE skysep::replay skysep::bluesky skysep_fuzz_episode_log skysep_fuzz_legacy
  skysep_fuzz_tuned)

add_executable(make_seeds make_seeds.cc)
target_link_options(make_seeds PRIVATE -fsanitize=address)
target_link_libraries(make_seeds PRIVATE skysep::replay)
