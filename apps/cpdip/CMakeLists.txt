# the version header, regenerated at every build (cheap: git describe)
set(CPDIP_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/cpdip_version.hpp)
add_custom_target(cpdip_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CPDIP_VERSION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CPDIP_VERSION_HEADER}
  COMMENT "cpdip_version.hpp from git describe")

add_executable(cpdip_cli
  main.cpp
  version.cpp
  cli_util.cpp
  cmd_model.cpp
  cmd_reproduce.cpp
  cmd_circuit.cpp
  circuit_report.cpp
  cmd_lqr.cpp
  lqr_report.cpp
  cmd_simulate.cpp
  simulate_report.cpp
  cmd_identify.cpp
  identify_report.cpp
  cmd_run.cpp
  cmd_log.cpp
)
add_dependencies(cpdip_cli cpdip_version)
set_target_properties(cpdip_cli PROPERTIES OUTPUT_NAME cpdip)
target_include_directories(cpdip_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(cpdip_cli PRIVATE cpdip::cpdip CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
                      cpdip_warnings)
install(TARGETS cpdip_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
