# The Python module `cpdip` (docs/python.md): pybind11 bindings over the
# library (the compiled part, cpdip._cpdip) and the pure-Python package around
# it (python/cpdip/). The build puts both into ${CMAKE_BINARY_DIR}/python, so
# that PYTHONPATH=build/python imports the module as built; `pip install .`
# (setup.py) builds this target with CMake and installs the same files.
pybind11_add_module(cpdip_python MODULE
  src/module.cpp
  src/bind_rig.cpp
  src/bind_model.cpp
  src/bind_design.cpp
  src/bind_sim.cpp
  src/bind_reach.cpp
  src/bind_env.cpp
  src/bind_run.cpp
)
set_target_properties(cpdip_python PROPERTIES
  OUTPUT_NAME _cpdip
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/cpdip)
if(CPDIP_UNITY)
  set_target_properties(cpdip_python PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
endif()
target_include_directories(cpdip_python PRIVATE ${PROJECT_SOURCE_DIR}/apps/cpdip
                           ${CMAKE_BINARY_DIR}/apps/cpdip/generated)
target_link_libraries(cpdip_python PRIVATE cpdip::cpdip cpdip_docs fmt::fmt cpdip_warnings)
add_dependencies(cpdip_python cpdip_version)
# roa, montecarlo and tune over MPI ranks under mpirun, as the program's
if(TARGET cpdip_mpi)
  target_link_libraries(cpdip_python PRIVATE cpdip_mpi)
endif()
target_compile_definitions(cpdip_python PRIVATE CPDIP_PYTHON_VERSION="${PROJECT_VERSION}")

# the pure-Python files beside the extension, copied whenever one changes
# (the module's target depends on them, so building it brings them along)
file(GLOB CPDIP_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpdip/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/cpdip/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/cpdip/py.typed)
set(cpdip_py_copies)
foreach(f IN LISTS CPDIP_PY_FILES)
  get_filename_component(name ${f} NAME)
  set(out ${CMAKE_BINARY_DIR}/python/cpdip/${name})
  add_custom_command(OUTPUT ${out} COMMAND ${CMAKE_COMMAND} -E copy ${f} ${out} DEPENDS ${f}
                     COMMENT "python/cpdip/${name}")
  list(APPEND cpdip_py_copies ${out})
endforeach()
add_custom_target(cpdip_python_files ALL DEPENDS ${cpdip_py_copies})
add_dependencies(cpdip_python cpdip_python_files)
install(TARGETS cpdip_python LIBRARY DESTINATION cpdip COMPONENT python EXCLUDE_FROM_ALL)
install(FILES ${CPDIP_PY_FILES} DESTINATION cpdip COMPONENT python EXCLUDE_FROM_ALL)

# pytest (Debian's python3-pytest) on the module as built, one CTest test per
# file so that they run beside the others; CPDIP_CLI is the program the
# tests compare the module's numbers with
if(CPDIP_BUILD_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy, scipy"
                  RESULT_VARIABLE cpdip_pytest_missing OUTPUT_QUIET ERROR_QUIET)
  file(GLOB cpdip_py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t IN LISTS cpdip_py_tests)
    get_filename_component(name ${t} NAME_WE)
    string(REGEX REPLACE "^test_" "" name ${name})
    if(cpdip_pytest_missing)
      add_test(NAME python.${name}
               COMMAND ${CMAKE_COMMAND} -E echo "skipped: ${Python_EXECUTABLE} lacks pytest, numpy or scipy")
      set_tests_properties(python.${name} PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
      continue()
    endif()
    add_test(NAME python.${name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider -o console_output_style=classic ${t}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python.${name} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CPDIP_CLI=$<TARGET_FILE:cpdip_cli>;CPDIP_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
  # the SIGINT test waits for its batch to start: a wall-clock test
  # the SIGINT tests wait for their work to start, the real-time run keeps
  # its deadlines: wall-clock tests (python.run alone, as the runtime's are)
  if(TEST python.interrupt)
    set_tests_properties(python.interrupt PROPERTIES LABELS wallclock)
  endif()
  if(TEST python.run)
    set_tests_properties(python.run PROPERTIES LABELS wallclock RESOURCE_LOCK realtime)
  endif()
endif()

# `pip install .` into a fresh virtual environment, then import from another
# folder (alone: it runs setup.py's `cmake --build` on this build directory)
if(CPDIP_BUILD_TESTS)
  add_test(NAME python.pip_install
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/pip_install.sh ${PROJECT_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR} ${Python_EXECUTABLE})
  set_tests_properties(python.pip_install PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
endif()
