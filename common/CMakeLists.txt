# What several components share; knows nothing of any one of them.
file(READ ${PROJECT_SOURCE_DIR}/deploy/dds/loopback.xml SKYSEP_LOOPBACK_XML)
configure_file(dds_loopback_xml.h.in ${PROJECT_BINARY_DIR}/common/dds_loopback_xml.h @ONLY)

# The commit every build is made from (build_info.cmake rewrites the file only when it changes).
add_custom_target(skysep_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PROJECT_BINARY_DIR}/common/git_commit.cc
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/common/git_commit.cc
  COMMENT "skysep: the git commit of this build")

skysep_library(NAME common
  SRCS error.cc log.cc config.cc blas_env.cc checkpoint_file.cc tensor_pack.cc stats.cc stop.cc build_info.cc json.cc
       tfevents.cc bottleneck.cc run_lock.cc heap.cc script.cc
       ${PROJECT_BINARY_DIR}/common/git_commit.cc
  DEPS skysep::proto spdlog::spdlog ${CMAKE_DL_LIBS})
add_dependencies(skysep_common skysep_git_commit)

skysep_require(EXPAT "libexpat1-dev")
skysep_library(NAME dds
  SRCS dds.cc dds_xml.cc
  DEPS skysep::common skysep::envelope protobuf::libprotobuf EXPAT::EXPAT)

skysep_library(NAME torch_runtime
  SRCS torch_runtime.cc
  DEPS ${TORCH_LIBRARIES})
add_subdirectory(sim)
add_subdirectory(nets)

# The step record's layout (step_codec.h) and the checks of every message type on the bus (the
# limits come from a run's config).
skysep_library(NAME wire
  SRCS step_codec.cc wire_checks.cc
  DEPS skysep::sim skysep::proto)

# The heap every program runs on (see allocator.cc).
add_library(skysep_allocator OBJECT allocator.cc)
target_link_libraries(skysep_allocator INTERFACE ${SKYSEP_JEMALLOC})
