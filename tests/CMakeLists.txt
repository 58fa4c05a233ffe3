add_subdirectory(unit)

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

# The report page and the figures in a real browser: Debian's chromium driven
# by playwright-core, and pngjs, from web/node_modules (scripts/deps.sh runs
# `npm ci` there). One at a time beside the real-time tests (a browser's load
# would disturb their deadlines).
option(CPDIP_BROWSER_TESTS "the report and plot tests in headless Chromium" ON)
if(CPDIP_BROWSER_TESTS)
  find_program(CPDIP_NODE node)
  find_program(CPDIP_CHROMIUM chromium)
  set(CPDIP_WEB_MODULES ${PROJECT_SOURCE_DIR}/web/node_modules)
  if(NOT CPDIP_NODE OR NOT CPDIP_CHROMIUM OR NOT EXISTS ${CPDIP_WEB_MODULES}/playwright-core
     OR NOT EXISTS ${CPDIP_WEB_MODULES}/pngjs)
    message(WARNING "browser tests left out: they need node, chromium and web/node_modules "
            "(scripts/deps.sh installs all three)")
  else()
    foreach(t report plot)
      add_test(NAME web.${t} COMMAND ${CPDIP_NODE} ${PROJECT_SOURCE_DIR}/web/test/${t}.test.mjs)
      set_tests_properties(web.${t} PROPERTIES TIMEOUT 600 RESOURCE_LOCK realtime
        ENVIRONMENT "CPDIP_CLI=$<TARGET_FILE:cpdip_cli>;OUT=${CMAKE_CURRENT_BINARY_DIR}/web-${t};CHROMIUM=${CPDIP_CHROMIUM}")
    endforeach()
  endif()
endif()
