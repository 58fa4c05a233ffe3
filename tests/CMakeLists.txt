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
