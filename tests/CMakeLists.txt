add_subdirectory(unit)
add_subdirectory(codegen)
add_subdirectory(${PROJECT_SOURCE_DIR}/firmware ${PROJECT_BINARY_DIR}/firmware)

# roa, montecarlo and tune under Open MPI's mpirun: the same JSON from 2 ranks
# as from 1 (issue 15); skipped, saying why, when cpdip was built without MPI
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  add_test(NAME mpi.same_answer
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/same_answer.sh $<TARGET_FILE:cpdip_cli>
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_CURRENT_BINARY_DIR}/mpi)
else()
  add_test(NAME mpi.same_answer
           COMMAND ${CMAKE_COMMAND} -E echo "skipped: cpdip was built without MPI (libopenmpi-dev)")
  set_tests_properties(mpi.same_answer PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
endif()
set_tests_properties(mpi.same_answer PROPERTIES TIMEOUT 900 LABELS wallclock)

# the progress bar on a terminal (a pseudo-terminal from util-linux's script),
# none on a pipe or with --json, and Ctrl-C's partial answer (issue 15)
add_test(NAME cli.progress_and_stop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/progress_and_stop.sh $<TARGET_FILE:cpdip_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/progress)
set_tests_properties(cli.progress_and_stop PROPERTIES TIMEOUT 300 LABELS wallclock)

# Pinocchio's habit: build a small outside project against the installed
# package, which proves that find_package(cpdip) and cpdip::cpdip work.
if(CPDIP_PACKAGE_TEST)
  add_test(NAME package.find_package
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run.cmake)
  set_tests_properties(package.find_package PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
endif()

# The report page, the figures and the live view with real clients: Debian's
# chromium driven by playwright-core, pngjs, @foxglove/ws-protocol and ws,
# from web/node_modules (scripts/deps.sh runs `npm ci` there). Each runs
# alone (a browser's load would disturb the real-time tests' deadlines).
# web.live needs no browser, so it runs in the sanitizer build too: the live
# server under ASan and UBSan with a real Foxglove client.
option(CPDIP_BROWSER_TESTS "the report, plot and live page tests in headless Chromium" ON)
find_program(CPDIP_NODE node)
find_program(CPDIP_CHROMIUM chromium)
set(CPDIP_WEB_MODULES ${PROJECT_SOURCE_DIR}/web/node_modules)
set(cpdip_web_tests)
if(CPDIP_NODE AND EXISTS ${CPDIP_WEB_MODULES}/@foxglove/ws-protocol AND EXISTS ${CPDIP_WEB_MODULES}/ws)
  list(APPEND cpdip_web_tests live tuning)
else()
  message(WARNING "web.live and web.tuning left out: they need node and web/node_modules "
          "(scripts/deps.sh)")
endif()
if(CPDIP_BROWSER_TESTS)
  if(CPDIP_NODE AND CPDIP_CHROMIUM AND EXISTS ${CPDIP_WEB_MODULES}/playwright-core
     AND EXISTS ${CPDIP_WEB_MODULES}/pngjs)
    list(APPEND cpdip_web_tests report plot live_page live_swingup tuning_page)
  else()
    message(WARNING "browser tests left out: they need node, chromium and web/node_modules "
            "(scripts/deps.sh installs all three)")
  endif()
endif()
foreach(t IN LISTS cpdip_web_tests)
  add_test(NAME web.${t} COMMAND ${CPDIP_NODE} ${PROJECT_SOURCE_DIR}/web/test/${t}.test.mjs)
  # alone: a loaded machine would make their real-time runs and timed windows miss
  set_tests_properties(web.${t} PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE
    ENVIRONMENT "CPDIP_CLI=$<TARGET_FILE:cpdip_cli>;OUT=${CMAKE_CURRENT_BINARY_DIR}/web-${t};CHROMIUM=${CPDIP_CHROMIUM};CPDIP_SANITIZED=$<BOOL:${CPDIP_SANITIZE}>")
  # (the live view's and the pages' timed waits: scripts/stress.sh repeats them)
  if(NOT t STREQUAL "plot")
    set_tests_properties(web.${t} PROPERTIES LABELS wallclock)
  endif()
endforeach()

# the docs' links and named pages resolve, and they name no issue numbers
# (scripts/check_docs.py, tested on a made-up tree first)
find_package(Python3 COMPONENTS Interpreter)
add_test(NAME docs.links COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_check_docs.py)
