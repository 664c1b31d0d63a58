# The Python package `skysep` (PYTHONPATH=build/python): the extension skysep._core (pybind11)
# over the simulator, the reference policies and trained checkpoints, plus the PettingZoo and
# vector APIs written in Python (python/skysep/*.py, copied beside the extension).
set(SKYSEP_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/skysep)

# The engine and the reference policies (Torch-free), also linked by tests/python's C++ test.
skysep_library(NAME pyengine
  SRCS engine.cc policies.cc
  DEPS skysep::sim)
target_compile_options(skysep_pyengine PRIVATE -O3)

# NO_EXTRAS: no link-time optimisation (GCC 12 warns spuriously under it; the hot code is in
# the static libraries, compiled -O3 already).
pybind11_add_module(skysep_python MODULE NO_EXTRAS trained_policy.cc module.cc)
target_link_libraries(skysep_python PRIVATE skysep::pyengine skysep::actor skysep::learner
                      skysep::render)
set_target_properties(skysep_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${SKYSEP_PYTHON_DIR})

file(GLOB SKYSEP_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/skysep/*.py)
foreach(f ${SKYSEP_PY_FILES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${SKYSEP_PYTHON_DIR}/${name} COPYONLY)
endforeach()
